//! The native DEM engine: a scene, its state and the step scratch. The `DemBackend`
//! seam is implemented in `crate::backends::native_dem`.

use super::pipeline::{contact_forces, DemPipeline};
use super::setup::{DemSetup, WallShape};
use super::state::DemState;
use super::stats::{ContactForce, DemStats};

/// Native engine: the scene, its state and the step scratch.
#[derive(Debug, Clone)]
pub struct NativeDem {
    /// The scene without its particle list: [`NativeDem::new`] moves the particles into
    /// `state` (radius, mass, material and the fixed flag live there), so that a scene of
    /// a million spheres is not held twice. `setup.particles` is empty.
    pub setup: DemSetup,
    pub state: DemState,
    pipeline: DemPipeline,
}

impl NativeDem {
    pub fn new(mut setup: DemSetup) -> Self {
        let state = DemState::new(&setup);
        setup.particles = Vec::new();
        let pipeline = DemPipeline::new(&setup, &state);
        NativeDem {
            setup,
            state,
            pipeline,
        }
    }

    /// Number of neighbour-list rebuilds so far.
    pub fn neighbour_list_builds(&self) -> u64 {
        self.pipeline.neighbour_list_builds()
    }

    /// Continue from `state` (a checkpoint of this scene): the step scratch starts afresh
    /// (the neighbour lists are rebuilt at the next step).
    pub fn restore(&mut self, state: DemState) {
        self.state = state;
        self.pipeline = DemPipeline::new(&self.setup, &self.state);
    }

    /// One step.
    pub fn step(&mut self) {
        self.pipeline.step(&self.setup, &mut self.state);
    }

    /// Statistics of the last step.
    pub fn stats(&self) -> DemStats {
        self.pipeline.stats()
    }

    /// Normal forces of the current contacts (walls numbered `particles + wall`).
    pub fn contact_forces(&self) -> Vec<ContactForce> {
        contact_forces(&self.state, self.pipeline.walls())
    }

    /// Let wall `wall` take part in contacts or not; disabling drops its persistent
    /// contacts at once. A wall of fixed spheres (`spheres`) is made of particles and
    /// cannot be disabled.
    pub fn set_wall_enabled(&mut self, wall: usize, enabled: bool) -> Result<(), String> {
        let Some(w) = self.setup.walls.get(wall) else {
            return Err(format!(
                "wall {wall} does not exist (the scene has {} walls)",
                self.setup.walls.len()
            ));
        };
        if let WallShape::Spheres { .. } = w.shape {
            return Err(format!(
                "wall {wall} is a wall of fixed spheres, made of particles; it cannot be \
                 disabled"
            ));
        }
        self.state.wall_enabled[wall] = enabled;
        if !enabled {
            let parts = self.pipeline.walls().parts_of(wall);
            for c in &mut self.state.wall_contacts {
                if parts.contains(&(c.b as usize)) {
                    *c = crate::dem::state::Contact::inactive(c.a, c.b);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::setup::*;
    use nalgebra::Vector3;

    fn falling(mode: FirstStepMode, local_alpha: f64) -> NativeDem {
        falling_with(mode, local_alpha, LocalDampingVelocity::Lagged)
    }

    fn falling_with(
        mode: FirstStepMode,
        local_alpha: f64,
        local_velocity: LocalDampingVelocity,
    ) -> NativeDem {
        NativeDem::new(DemSetup {
            dt: 2.0e-3,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            first_step: mode,
            blocked_dofs: String::new(),
            materials: vec![Material {
                name: "m".into(),
                density: 2600.0,
                young: 0.0,
                poisson: 0.0,
                kn: 0.0,
                ks: 0.0,
            }],
            particles: vec![ParticleInit {
                position: Vector3::new(0.0, 0.0, 1.0),
                velocity: Vector3::zeros(),
                radius: 0.1,
                material: 0,
                fixed: false,
                tag: 0,
            }],
            walls: vec![],
            stiffness: StiffnessRule::Direct {
                kn_pp: 2e5,
                ks_pp: 2e5,
                kn_pw: 2e5,
                ks_pw: 2e5,
            },
            friction_pp: 0.0,
            friction_pw: 0.0,
            damping: DampingSetup {
                local_alpha,
                local_velocity,
                ..Default::default()
            },
            generation: Vec::new(),
        })
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn first_step_values_of_spec_3_6() {
        // SPEC §3.6 table (App. 2.C), to 8 significant digits (the table's precision).
        let mut d = falling(FirstStepMode::Yade, 0.0);
        d.step();
        assert!(rel(d.state.particles.velocity[0].z, -9.81e-3) < 1e-8);
        assert!(rel(d.state.particles.position[0].z, 0.99998038) < 1e-8);
        let mut d = falling(FirstStepMode::Pfc, 0.3);
        d.step();
        assert!(rel(d.state.particles.velocity[0].z, -1.962e-2) < 1e-8);
        assert!(rel(d.state.particles.position[0].z, 0.99996076) < 1e-8);
        // YADE 2023 (plain leap-frog, damping from step 1, measured): -0.013734.
        let mut d = falling_with(
            FirstStepMode::Leapfrog,
            0.3,
            LocalDampingVelocity::Predicted,
        );
        d.step();
        assert!(rel(d.state.particles.velocity[0].z, -0.013734) < 1e-12);
    }
}
