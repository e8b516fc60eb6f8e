//! Contact laws: the force of one contact from its geometry and relative motion.
//!
//! One file per law. [`ContactLaw`] holds the law of one contact together with the
//! constants resolved when the contact was created (stiffness rule, friction, dashpot),
//! and [`ContactLaw::force`] evaluates it with one match arm per law; the pipeline calls
//! nothing else, for particle–particle and particle–wall contacts alike.
//!
//! * [`linear_spring_dashpot`]: linear normal spring and dashpot, incremental
//!   Cundall–Strack shear spring with a Coulomb limit (SPEC §3.2–§3.4).
//!
//! To add a law (e.g. Hertz–Mindlin): a file with its constants and force function, a
//! variant here with its arms in [`ContactLaw::force`] and [`ContactLaw::undamped`], the
//! choice in `DemSetup` and the resolution of its constants where contacts are created
//! (`pipeline`), and its mapping (or refusal) in the YADE backend.

pub mod linear_spring_dashpot;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use linear_spring_dashpot::LinearSpringDashpot;

/// The law of one contact with its constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactLaw {
    /// The slot of a pair that does not touch: no law yet (never evaluated).
    Apart,
    LinearSpringDashpot(LinearSpringDashpot),
}

/// Result of a law for one contact: the force on body `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForceOnA {
    /// Total force on `a` [N].
    pub force: Vector3<f64>,
    /// New stored shear spring force on `a` [N].
    pub shear: Vector3<f64>,
    /// Signed normal force on `a` along n (negative = compression) [N].
    pub normal: f64,
}

impl ContactLaw {
    /// Force on `a`. `normal`: unit normal from `a` to `b`; `overlap` δ > 0 [m];
    /// `v_rel`: velocity of `b`'s contact point relative to `a`'s [m/s]; `shear_old`:
    /// stored shear force on `a` [N] (zero for a new contact); `dt` [s].
    #[inline(always)]
    pub fn force(
        &self,
        normal: &Vector3<f64>,
        overlap: f64,
        v_rel: &Vector3<f64>,
        shear_old: &Vector3<f64>,
        dt: f64,
    ) -> ContactForceOnA {
        match self {
            ContactLaw::LinearSpringDashpot(p) => p.force(normal, overlap, v_rel, shear_old, dt),
            ContactLaw::Apart => ContactForceOnA {
                force: Vector3::zeros(),
                shear: Vector3::zeros(),
                normal: 0.0,
            },
        }
    }

    /// A law of zero constants: how checkpoints write the law of a slot apart.
    pub fn none() -> Self {
        ContactLaw::LinearSpringDashpot(LinearSpringDashpot {
            kn: 0.0,
            ks: 0.0,
            friction: 0.0,
            cn: 0.0,
            cs: 0.0,
            clamp_tension: false,
        })
    }

    /// The same law without any dashpot (a PFC first step, SPEC §3.6).
    pub fn undamped(&self) -> Self {
        match *self {
            ContactLaw::Apart => ContactLaw::Apart,
            ContactLaw::LinearSpringDashpot(p) => {
                ContactLaw::LinearSpringDashpot(LinearSpringDashpot {
                    cn: 0.0,
                    cs: 0.0,
                    ..p
                })
            }
        }
    }
}
