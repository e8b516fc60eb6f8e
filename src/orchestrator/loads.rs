//! The loads of the run stage that act on particles (the inlet of upward seepage acts on
//! the fluid: it is a boundary condition of the stage, `CoupledCase::cfd_for_stage`).
//!
//! * `[surcharge]` (SPEC §4.3 (b)): F = P0·A along gravity on the particle that is highest
//!   at the start of the stage.

use nalgebra::Vector3;

use super::step::ParticleLoads;

/// The particle loads of a stage.
#[derive(Debug, Clone, Default)]
pub struct StageLoads {
    /// (particle, force [N]) held for the whole stage.
    pub point_forces: Vec<(usize, Vector3<f64>)>,
}

impl StageLoads {
    /// No loads (settling).
    pub fn none() -> Self {
        StageLoads::default()
    }

    /// A surcharge of magnitude `force` [N] along the unit vector `down` on `particle`.
    pub fn surcharge(particle: usize, down: Vector3<f64>, force: f64) -> Self {
        StageLoads {
            point_forces: vec![(particle, down * force)],
        }
    }
}

impl ParticleLoads for StageLoads {
    fn add(&self, _t: f64, forces: &mut [Vector3<f64>]) {
        for (i, f) in &self.point_forces {
            forces[*i] += f;
        }
    }
}
