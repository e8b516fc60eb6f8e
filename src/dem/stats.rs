//! Statistics of a DEM state that every engine reports in the same form (SPEC §3.8):
//! contact-force extremes, the convergence ratio, kinetic energy, and the normal force of
//! each contact for contact-force outputs.

use serde::{Deserialize, Serialize};

/// Contact-force statistics of the current DEM state (SPEC §3.8).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DemStats {
    /// max over contacts of |F_contact| [N].
    pub max_contact_force: f64,
    /// max over free particles of |F_unbalanced| (all forces but damping) [N].
    pub max_unbalanced_force: f64,
    /// Number of particle–particle and particle–wall contacts.
    pub contacts: usize,
    /// Translational kinetic energy [J].
    pub kinetic_energy: f64,
}

impl DemStats {
    /// Convergence ratio R = max |F_unbal| / max |F_contact| (SPEC §3.8); infinite without contacts.
    pub fn ratio(&self) -> f64 {
        if self.max_contact_force > 0.0 {
            self.max_unbalanced_force / self.max_contact_force
        } else {
            f64::INFINITY
        }
    }
}

/// Normal force of one contact, for contact-force outputs (two-particle F1w, F12, F2w).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactForce {
    /// First particle.
    pub a: usize,
    /// Second body: a particle index, or `particles + wall index` for a wall.
    pub b: usize,
    /// Normal force magnitude (spring + dashpot) [N], positive in compression.
    pub normal_force: f64,
}
