//! Linear spring–dashpot in the normal direction and an incremental Cundall–Strack shear
//! spring with a Coulomb limit (SPEC §3.2–§3.4).
//!
//! Normal (SPEC §3.2 (c), §3.4, Eqs. 2.10–2.13): on body `a`, F_n = (−k_n δ + c_n v_n) n,
//! with n from `a` to `b`, v_n = (v_b − v_a)·n at the contact point and
//! c_n = β_v·2√(m_eq k_n). No tension clamp unless asked (SPEC §3.4).
//! Shear (SPEC §3.3, Cundall & Strack 1979): F_s ← R(F_s) + k_s v_t Δt on `a`, rotated
//! into the current tangent plane, limited to tan φ · k_n δ; an optional tangential
//! dashpot c_s v_t.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::ContactForceOnA;
use crate::dem::lanes::{Real, V3};

/// Constants of one linear contact, resolved at its creation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearSpringDashpot {
    /// Normal stiffness [N/m].
    pub kn: f64,
    /// Tangential stiffness [N/m].
    pub ks: f64,
    /// tan φ [-].
    pub friction: f64,
    /// Normal dashpot coefficient [N s/m].
    pub cn: f64,
    /// Tangential dashpot coefficient [N s/m].
    pub cs: f64,
    /// Clamp the total normal force at zero.
    pub clamp_tension: bool,
}

impl LinearSpringDashpot {
    /// Evaluate the law (see [`super::ContactLaw::force`]).
    #[inline(always)]
    pub fn force(
        &self,
        normal: &Vector3<f64>,
        overlap: f64,
        v_rel: &Vector3<f64>,
        shear_old: &Vector3<f64>,
        dt: f64,
    ) -> ContactForceOnA {
        let f = self.lanes().force(
            (*normal).into(),
            overlap,
            (*v_rel).into(),
            (*shear_old).into(),
            dt,
        );
        ContactForceOnA {
            force: f.force.into(),
            shear: f.shear.into(),
            normal: f.normal,
        }
    }

    /// The constants as the lane kernel takes them (one contact).
    #[inline(always)]
    pub fn lanes(&self) -> LinearLanes<f64> {
        LinearLanes {
            kn: self.kn,
            ks: self.ks,
            friction: self.friction,
            cn: self.cn,
            cs: self.cs,
            clamp_tension: self.clamp_tension,
        }
    }
}

/// The constants of one contact, or of four in lanes ([`crate::dem::lanes`]).
#[derive(Debug, Clone, Copy)]
pub struct LinearLanes<T: Real> {
    pub kn: T,
    pub ks: T,
    pub friction: T,
    pub cn: T,
    pub cs: T,
    pub clamp_tension: T::Mask,
}

/// The law's result for one contact or four: the force on `a`, the new shear force and
/// the signed normal force (as [`ContactForceOnA`]).
#[derive(Debug, Clone, Copy)]
pub struct LinearResult<T> {
    pub force: V3<T>,
    pub shear: V3<T>,
    pub normal: T,
}

impl<T: Real> LinearLanes<T> {
    /// The law, the one kernel of every contact (arguments as
    /// [`super::ContactLaw::force`]); each branch of the law a selection of its two
    /// results, so four contacts in lanes give the bits each gives alone.
    #[inline(always)]
    pub fn force(
        &self,
        normal: V3<T>,
        overlap: T,
        v_rel: V3<T>,
        shear_old: V3<T>,
        dt: T,
    ) -> LinearResult<T> {
        let p = self;
        let zero = T::splat(0.0);
        let vn = v_rel.dot(normal);
        let fn_a = p.kn.neg() * overlap + p.cn * vn;
        // The tension clamp: F_n ≤ 0.
        let fn_a = T::select(T::and(p.clamp_tension, fn_a.gt(zero)), zero, fn_a);
        let force = normal.scale(fn_a);
        // Rotate the stored force into the new tangent plane, keeping its magnitude.
        let old2 = shear_old.norm_squared();
        let s = shear_old - normal.scale(shear_old.dot(normal));
        let m2 = s.norm_squared();
        let s = V3::select(m2.gt(zero), s.scale((old2 / m2).sqrt()), s);
        let vt = v_rel - normal.scale(vn);
        let s = s + vt.scale(p.ks * dt);
        // The Coulomb limit tan φ · k_n δ.
        let limit = p.friction * p.kn * overlap;
        let mag2 = s.norm_squared();
        let factor = T::select(mag2.gt(zero), limit / mag2.sqrt(), zero);
        let s = V3::select(mag2.gt(limit * limit), s.scale(factor), s);
        // No shear spring (k_s = 0): no shear force and no tangential dashpot.
        let sheared = p.ks.gt(zero);
        LinearResult {
            force: V3::select(sheared, force + (s + vt.scale(p.cs)), force),
            shear: V3::select(sheared, s, V3::zeros()),
            normal: fn_a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_dashpot_and_coulomb_limit() {
        let law = LinearSpringDashpot {
            kn: 1000.0,
            ks: 500.0,
            friction: 0.5,
            cn: 2.0,
            cs: 0.0,
            clamp_tension: false,
        };
        let n = Vector3::new(0.0, 0.0, -1.0);
        // approaching at 0.1 m/s (b's point moves towards a along -n... v_n = v_rel·n)
        let v = Vector3::new(0.3, 0.0, 0.1);
        let f = law.force(&n, 0.01, &v, &Vector3::zeros(), 1e-3);
        assert!((f.normal - (-10.0 + 2.0 * -0.1)).abs() < 1e-12);
        // shear increment 500·0.3·1e-3 = 0.15 < limit 0.5·10 = 5
        assert!((f.shear.x - 0.15).abs() < 1e-12);
        let f = law.force(&n, 0.01, &v, &Vector3::new(100.0, 0.0, 0.0), 1e-3);
        assert!((f.shear.norm() - 5.0).abs() < 1e-12, "Coulomb limit");
    }
}
