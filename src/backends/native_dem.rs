//! The native DEM ([`crate::dem::NativeDem`]) behind the [`DemBackend`] seam.

use nalgebra::Vector3;

use super::{BackendError, ContactForce, DemBackend, DemStats};
use crate::dem::NativeDem;

impl DemBackend for NativeDem {
    fn name(&self) -> &'static str {
        "native"
    }
    fn time(&self) -> f64 {
        self.state.time
    }
    fn steps_done(&self) -> u64 {
        self.state.step
    }
    fn advance(
        &mut self,
        steps: u64,
        external_forces: &[Vector3<f64>],
    ) -> Result<(), BackendError> {
        let n = self.state.particles.len();
        if !external_forces.is_empty() && external_forces.len() != n {
            return Err(BackendError::Other(format!(
                "{} external forces given for {n} particles",
                external_forces.len(),
            )));
        }
        // None given, or all zero: the state holds none (an empty list, no memory).
        let held = &mut self.state.particles.external_force;
        held.clear();
        if external_forces.iter().any(|f| *f != Vector3::zeros()) {
            held.extend_from_slice(external_forces);
        }
        for _ in 0..steps {
            NativeDem::step(self);
        }
        Ok(())
    }
    fn positions(&self) -> &[Vector3<f64>] {
        &self.state.particles.position
    }
    fn velocities(&self) -> &[Vector3<f64>] {
        &self.state.particles.velocity
    }
    fn angular_velocities(&self) -> &[Vector3<f64>] {
        &self.state.particles.angular_velocity
    }
    fn set_wall_enabled(&mut self, wall: usize, enabled: bool) -> Result<(), BackendError> {
        NativeDem::set_wall_enabled(self, wall, enabled).map_err(BackendError::Other)
    }
    fn radii(&self) -> &[f64] {
        &self.state.particles.radius
    }
    fn stats(&self) -> DemStats {
        NativeDem::stats(self)
    }
    fn contact_forces(&self) -> Vec<ContactForce> {
        NativeDem::contact_forces(self)
    }
    fn finish(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
    fn can_checkpoint(&self) -> bool {
        true
    }
    fn save_state(&self) -> Result<Vec<u8>, BackendError> {
        rmp_serde::to_vec(&self.state)
            .map_err(|e| BackendError::Other(format!("native DEM state: {e}")))
    }
    fn restore_state(&mut self, state: &[u8]) -> Result<(), BackendError> {
        let state: crate::dem::state::DemState = rmp_serde::from_slice(state)
            .map_err(|e| BackendError::Other(format!("native DEM state: {e}")))?;
        let (n, w) = (self.state.particles.len(), self.setup.walls.len());
        let held = state.particles.external_force.len();
        if state.particles.len() != n || state.wall_enabled.len() != w {
            return Err(BackendError::Other(format!(
                "the checkpointed DEM state has {} particles and {} walls; the scene has {n} \
                 and {w}",
                state.particles.len(),
                state.wall_enabled.len()
            )));
        }
        if held != 0 && held != n {
            return Err(BackendError::Other(format!(
                "the checkpointed DEM state holds {held} external forces for {n} particles \
                 (one per particle, or none)"
            )));
        }
        self.restore(state);
        Ok(())
    }
}
