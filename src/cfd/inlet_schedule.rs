//! A superficial inlet whose velocity follows a time table during a stage (the velocity
//! ramp of a fluidization test): u*(t), piecewise linear between the points of the table,
//! held at the first value before the first point and at the last after the last
//! (OpenFOAM's `table` with its default `outOfBounds clamp`, so both fluid engines impose
//! the same u*(t)).
//!
//! t is the stage time (0 at the start of the stage, as the fluid engines count it) at the
//! *end* of the fluid step being solved: the native solver evaluates u*(t + Δt_f) for the
//! step from t, as OpenFOAM evaluates `uniformFixedValue` at the new time of the step.
//! The direction is the inward normal of the inlet face; the face flux is u*·A (SPEC §2.6
//! superficial inlet).

use serde::{Deserialize, Serialize};

use crate::box_face::BoxFace;
use crate::error::CaseError;

/// u*(t) of the superficial inlet on `face`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InletSchedule {
    /// The mesh face of the inlet.
    pub face: BoxFace,
    /// (t [s], u* [m/s]) with t strictly increasing, u* >= 0, at least one point.
    pub points: Vec<[f64; 2]>,
}

impl InletSchedule {
    /// Check the table; errors name `key` and the offending point.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        if self.points.is_empty() {
            return Err(CaseError::invalid(key, "needs at least one (t, u*) point"));
        }
        let mut last = f64::NEG_INFINITY;
        for (i, [t, u]) in self.points.iter().copied().enumerate() {
            crate::error::check::non_negative(&format!("{key}[{i}] t"), t)?;
            crate::error::check::non_negative(&format!("{key}[{i}] u*"), u)?;
            if t <= last {
                return Err(CaseError::out_of_range(
                    format!("{key}[{i}] t"),
                    t,
                    &format!("> {last} (times strictly increasing)"),
                ));
            }
            last = t;
        }
        Ok(())
    }

    /// u* at stage time `t` [m/s] (piecewise linear, clamped at both ends).
    pub fn at(&self, t: f64) -> f64 {
        let p = &self.points;
        match p.iter().position(|q| q[0] > t) {
            None => p.last().map_or(0.0, |q| q[1]),
            Some(0) => p[0][1],
            Some(i) => {
                let ([t0, u0], [t1, u1]) = (p[i - 1], p[i]);
                u0 + (u1 - u0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// The velocity vector at `t` along the inward normal of the face [m/s].
    pub fn vector_at(&self, t: f64) -> [f64; 3] {
        let mut v = [0.0; 3];
        v[self.face.axis()] = -self.face.sign() * self.at(t);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piecewise_linear_and_clamped() {
        let s = InletSchedule {
            face: BoxFace::Zmin,
            points: vec![[0.5, 0.01], [1.5, 0.03], [2.0, 0.0]],
        };
        s.validate("inlet.table").unwrap();
        assert_eq!(s.at(0.0), 0.01);
        assert!((s.at(1.0) - 0.02).abs() < 1e-15);
        assert!((s.at(1.75) - 0.015).abs() < 1e-15);
        assert_eq!(s.at(3.0), 0.0);
        assert_eq!(s.vector_at(1.0)[2], s.at(1.0));
        let top = InletSchedule {
            face: BoxFace::Zmax,
            ..s.clone()
        };
        assert_eq!(top.vector_at(1.0)[2], -s.at(1.0));
        let bad = InletSchedule {
            face: BoxFace::Zmin,
            points: vec![[0.0, 0.0], [0.0, 1.0]],
        };
        let e = bad.validate("inlet.table").unwrap_err().to_string();
        assert!(e.contains("inlet.table[1] t"), "{e}");
    }
}
