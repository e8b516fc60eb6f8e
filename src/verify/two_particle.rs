//! Two stacked spheres pressed between two walls (SPEC §4.2, dissertation Ch. 2 case 2, App. 2.B).
//!
//! Sphere 1 (lower, mass m1) and sphere 2 (upper, mass m2), both of radius r0, sit between a
//! bottom wall at z = 0 and a top wall at z = z_w. All three contacts are linear springs of
//! stiffness k and stay closed for the whole run (SPEC §4.2):
//!
//! ```text
//! m1 z̈1 = −m1 g − F12 + F1w (+ damping),   m2 z̈2 = −m2 g + F12 − F2w (+ damping)
//! F1w = k (r0 − z1),  F12 = k (2 r0 − (z2 − z1)),  F2w = k (z2 + r0 − z_w)
//! ```
//!
//! Damping ([`Damping`], shared with the single-sphere case):
//! * viscous: three dashpots, c_1w = 2β√(k m1) on ż1, c_2w = 2β√(k m2) on ż2 and
//!   c_12 = 2β√(k m_eq) on ż2 − ż1 with m_eq = m1 m2 / (m1 + m2) (SPEC §3.4);
//! * local: each sphere gets −α |F_unbal,i| sgn(ż_i) (SPEC §3.5); integrated exactly piecewise
//!   with events at F_unbal,i = 0 and ż_i = 0.
//!
//! The reference is the Dormand–Prince integration of these exact equations (the dissertation
//! used Maple's RKF45). Units: m, kg, N/m, s.

use serde::{Deserialize, Serialize};

pub use super::free_fall::Damping;
use super::ode::{integrate_piecewise, Direction, OdeOptions, PiecewiseSystem, Transition};
use super::{require_positive, VerifyError};

/// Parameters of SPEC §4.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwoParticleParams {
    /// Radius of both spheres r0 [m].
    pub r0: f64,
    /// Mass of the lower sphere m1 [kg].
    pub m1: f64,
    /// Mass of the upper sphere m2 [kg].
    pub m2: f64,
    /// Stiffness of all three contacts k [N/m].
    pub k: f64,
    /// Gravity magnitude g [m/s²] (acting along −z).
    pub g: f64,
    /// Height of the top wall z_w [m] (bottom wall at 0).
    pub wall_top: f64,
    /// Initial centre heights [m], both at rest.
    pub z0: [f64; 2],
    /// Damping kind.
    pub damping: Damping,
}

impl TwoParticleParams {
    /// SPEC §4.2 setup: r0 = 0.1 m, walls at 0 and 0.36 m, z(0) = (0.09, 0.27) m, k = 2e5 N/m,
    /// g = 9.81 m/s², with the given lower/upper densities [kg/m³] (primary 5200/2600).
    pub fn spec_4_2(lower_density: f64, upper_density: f64, damping: Damping) -> Self {
        let r0 = 0.1;
        let v = 4.0 / 3.0 * std::f64::consts::PI * r0 * r0 * r0;
        let wall_top = 3.6 * r0;
        TwoParticleParams {
            r0,
            m1: lower_density * v,
            m2: upper_density * v,
            k: 2.0e5,
            g: 9.81,
            wall_top,
            z0: [0.25 * wall_top, 0.75 * wall_top],
            damping,
        }
    }
}

/// The two-sphere reference (SPEC §4.2).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoParticle {
    p: TwoParticleParams,
}

impl TwoParticle {
    /// Validate the parameters.
    pub fn new(p: TwoParticleParams) -> Result<Self, VerifyError> {
        require_positive("r0", p.r0)?;
        require_positive("m1", p.m1)?;
        require_positive("m2", p.m2)?;
        require_positive("k", p.k)?;
        require_positive("g", p.g)?;
        require_positive("wall_top", p.wall_top)?;
        match p.damping {
            Damping::None => {}
            Damping::Viscous { ratio } if ratio.is_finite() && ratio >= 0.0 => {}
            Damping::Local { alpha } if alpha.is_finite() && (0.0..1.0).contains(&alpha) => {}
            Damping::Viscous { ratio } => {
                return Err(VerifyError::InvalidParameter {
                    name: "damping.ratio",
                    value: ratio,
                    reason: "must be >= 0",
                })
            }
            Damping::Local { alpha } => {
                return Err(VerifyError::InvalidParameter {
                    name: "damping.alpha",
                    value: alpha,
                    reason: "must lie in [0, 1)",
                })
            }
        }
        Ok(TwoParticle { p })
    }

    /// The parameters.
    pub fn params(&self) -> &TwoParticleParams {
        &self.p
    }

    /// Spring forces (F1w, F12, F2w) [N] at positions z (positive = compression).
    pub fn contact_forces(&self, z: [f64; 2]) -> [f64; 3] {
        let p = &self.p;
        [
            p.k * (p.r0 - z[0]),
            p.k * (2.0 * p.r0 - (z[1] - z[0])),
            p.k * (z[1] + p.r0 - p.wall_top),
        ]
    }

    /// Unbalanced forces without damping [N] on spheres 1 and 2.
    fn spring_gravity_forces(&self, z: [f64; 2]) -> [f64; 2] {
        let [f1w, f12, f2w] = self.contact_forces(z);
        [
            -self.p.m1 * self.p.g - f12 + f1w,
            -self.p.m2 * self.p.g + f12 - f2w,
        ]
    }

    /// Static equilibrium (z1, z2) [m]: the linear system −2k z1 + k z2 = m1 g + k r0,
    /// k z1 − 2k z2 = m2 g − k r0 − k z_w.
    pub fn equilibrium(&self) -> [f64; 2] {
        let p = &self.p;
        let (b1, b2) = (
            p.m1 * p.g + p.k * p.r0,
            p.m2 * p.g - p.k * p.r0 - p.k * p.wall_top,
        );
        // [[-2k, k], [k, -2k]] z = b, determinant 3k².
        let det = 3.0 * p.k * p.k;
        [
            (-2.0 * p.k * b1 - p.k * b2) / det,
            (-p.k * b1 - 2.0 * p.k * b2) / det,
        ]
    }

    /// Undamped modal angular frequencies [rad/s], ascending: eigenvalues of M⁻¹K with
    /// K = k [[2, −1], [−1, 2]], M = diag(m1, m2).
    pub fn modal_frequencies(&self) -> [f64; 2] {
        let p = &self.p;
        let (m1, m2, k) = (p.m1, p.m2, p.k);
        // m1 m2 λ² − 2k (m1 + m2) λ + 3k² = 0.
        let b = 2.0 * k * (m1 + m2);
        let disc = (b * b - 12.0 * k * k * m1 * m2).sqrt();
        let l_hi = (b + disc) / (2.0 * m1 * m2);
        let l_lo = 3.0 * k * k / (m1 * m2 * l_hi);
        [l_lo.sqrt(), l_hi.sqrt()]
    }

    /// Positions (z1, z2) [m] at each time (any order; times ≥ 0) with default tolerances.
    pub fn trajectory(&self, times: &[f64]) -> Result<Vec<[f64; 2]>, VerifyError> {
        Ok(self
            .trajectory_with_velocity(times, &OdeOptions::default())?
            .into_iter()
            .map(|s| [s[0], s[1]])
            .collect())
    }

    /// State (z1, z2, ż1, ż2) at each time (any order; times ≥ 0).
    pub fn trajectory_with_velocity(
        &self,
        times: &[f64],
        opts: &OdeOptions,
    ) -> Result<Vec<[f64; 4]>, VerifyError> {
        if let Some(&t) = times.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
            return Err(VerifyError::InvalidParameter {
                name: "times",
                value: t,
                reason: "output times must be finite and >= 0",
            });
        }
        let mut order: Vec<usize> = (0..times.len()).collect();
        order.sort_by(|&a, &b| times[a].total_cmp(&times[b]));
        let sorted: Vec<f64> = order.iter().map(|&i| times[i]).collect();
        let f0 = self.spring_gravity_forces(self.p.z0);
        // From rest the velocity develops along the force: start with sgn(v) = sgn(F).
        let s = |x: f64| if x >= 0.0 { 1i8 } else { -1i8 };
        let mode0 = [s(f0[0]), s(f0[0]), s(f0[1]), s(f0[1])];
        let y0 = [self.p.z0[0], self.p.z0[1], 0.0, 0.0];
        let t_end = sorted.last().copied().unwrap_or(0.0);
        let sol = integrate_piecewise(self, mode0, 0.0, &y0, t_end, &sorted, opts)?;
        let mut out = vec![[0.0; 4]; times.len()];
        for (k, &i) in order.iter().enumerate() {
            let y = &sol.states[k];
            out[i] = [y[0], y[1], y[2], y[3]];
        }
        Ok(out)
    }
}

/// Mode of the piecewise integration: signs of (F_unbal,1, ż1, F_unbal,2, ż2). Only local
/// damping depends on it; the other kinds never switch.
impl PiecewiseSystem for TwoParticle {
    type Mode = [i8; 4];
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, mode: [i8; 4], _t: f64, y: &[f64], d: &mut [f64]) {
        let p = &self.p;
        let f = self.spring_gravity_forces([y[0], y[1]]);
        let (mut f1, mut f2) = (f[0], f[1]);
        match p.damping {
            Damping::None => {}
            Damping::Viscous { ratio } => {
                let meq = p.m1 * p.m2 / (p.m1 + p.m2);
                let c1w = 2.0 * ratio * (p.k * p.m1).sqrt();
                let c2w = 2.0 * ratio * (p.k * p.m2).sqrt();
                let c12 = 2.0 * ratio * (p.k * meq).sqrt();
                let f12d = -c12 * (y[3] - y[2]); // added to the 1–2 repulsion
                f1 += -c1w * y[2] - f12d;
                f2 += -c2w * y[3] + f12d;
            }
            Damping::Local { alpha } => {
                // F − α|F| sgn(v) = F (1 − α sgn(F) sgn(v)).
                f1 *= 1.0 - alpha * f64::from(mode[0] * mode[1]);
                f2 *= 1.0 - alpha * f64::from(mode[2] * mode[3]);
            }
        }
        d[0] = y[2];
        d[1] = y[3];
        d[2] = f1 / p.m1;
        d[3] = f2 / p.m2;
    }
    fn event_count(&self, _mode: [i8; 4]) -> usize {
        if matches!(self.p.damping, Damping::Local { .. }) {
            4
        } else {
            0
        }
    }
    fn event_direction(&self, mode: [i8; 4], i: usize) -> Direction {
        if mode[i] > 0 {
            Direction::Falling
        } else {
            Direction::Rising
        }
    }
    fn event(&self, _mode: [i8; 4], i: usize, _t: f64, y: &[f64]) -> f64 {
        match i {
            0 => self.spring_gravity_forces([y[0], y[1]])[0],
            1 => y[2],
            2 => self.spring_gravity_forces([y[0], y[1]])[1],
            _ => y[3],
        }
    }
    fn transition(&self, mode: [i8; 4], i: usize, _t: f64, _y: &mut [f64]) -> Transition<[i8; 4]> {
        let mut m = mode;
        m[i] = -m[i];
        Transition::Switch(m)
    }
}
