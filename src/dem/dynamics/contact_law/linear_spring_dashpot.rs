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
        let p = self;
        let vn = v_rel.dot(normal);
        let mut fn_a = -p.kn * overlap + p.cn * vn;
        if p.clamp_tension && fn_a > 0.0 {
            fn_a = 0.0;
        }
        let mut force = normal * fn_a;
        let mut shear = Vector3::zeros();
        if p.ks > 0.0 {
            // Rotate the stored force into the new tangent plane, keeping its magnitude.
            let old2 = shear_old.norm_squared();
            let mut s = shear_old - normal * shear_old.dot(normal);
            let m2 = s.norm_squared();
            if m2 > 0.0 {
                s *= (old2 / m2).sqrt();
            }
            let vt = v_rel - normal * vn;
            s += vt * (p.ks * dt);
            let limit = p.friction * p.kn * overlap;
            let mag2 = s.norm_squared();
            if mag2 > limit * limit {
                s *= if mag2 > 0.0 { limit / mag2.sqrt() } else { 0.0 };
            }
            shear = s;
            force += s + vt * p.cs;
        }
        ContactForceOnA {
            force,
            shear,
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
