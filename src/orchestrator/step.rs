//! The coupled step (SPEC §3.9, the source's Fig. 6.2 data flow): the only copy of it,
//! used by every stage, every engine combination and `bench coupling`.
//!
//! One step, every NDF DEM steps (the first at k = 0):
//! particles → cells (porosity n, mean particle velocity Ū_p, β with the previous U) →
//! one fluid step of NDF·Δt → per-particle force f_D + f_B (+ the loads of the stage) →
//! NDF DEM steps with that force held → the finite-state check → nᵒ ← n.
//!
//! A DEM-only run has no fluid: its step is `output.interval` DEM steps with the loads'
//! forces held ([`DryStep`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::RunError;
use super::exchange::{Exchange, ExchangeState};
use crate::backends::{CfdBackend, DemBackend, FluidInput};
use crate::case::CoupledCase;
use crate::dem::setup::DemSetup;

/// Forces added to chosen particles during a stage (a surcharge), on top of the fluid's.
pub trait ParticleLoads {
    /// Add the stage's loads at stage time `t` to `forces` (one per particle, N).
    fn add(&self, t: f64, forces: &mut [Vector3<f64>]);
}

/// No loads.
pub struct NoLoads;

impl ParticleLoads for NoLoads {
    fn add(&self, _t: f64, _forces: &mut [Vector3<f64>]) {}
}

/// Diagnostics of a fluid step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FluidStepInfo {
    pub continuity_error: f64,
    pub max_courant: f64,
}

/// What a [`CoupledStep`] carries from one step to the next (a checkpoint).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoupledStepState {
    exchange: ExchangeState,
    forces: Vec<Vector3<f64>>,
    step: u64,
    info: FluidStepInfo,
}

/// The coupled step and its scratch: the exchange fields and the particle forces.
#[derive(Clone)]
pub struct CoupledStep {
    ex: Exchange,
    forces: Vec<Vector3<f64>>,
    ndf: u64,
    dt_f: f64,
    /// Fluid steps done in the current stage.
    step: u64,
    info: FluidStepInfo,
    /// Free particles (fixed ones carry no weight of the bed).
    free: Vec<bool>,
    /// Largest buoyant weight |m g (1 − ρ_f/ρ_p)| of a free particle [N].
    max_buoyant_weight: f64,
}

impl CoupledStep {
    /// Scratch for the particles of `setup` and the cells of the fluid engine `cfd`.
    pub fn new(cc: &CoupledCase, cfd: &dyn CfdBackend, setup: &DemSetup) -> Self {
        CoupledStep {
            ex: Exchange::new(cc, cfd.layout(), setup),
            forces: vec![Vector3::zeros(); setup.particles.len()],
            ndf: cc.coupling.ndf,
            dt_f: cc.coupling.ndf as f64 * setup.dt,
            step: 0,
            info: FluidStepInfo::default(),
            free: setup.particles.iter().map(|p| !p.fixed).collect(),
            max_buoyant_weight: (0..setup.particles.len())
                .filter(|&i| !setup.particles[i].fixed)
                .map(|i| {
                    let rho_p = setup.materials[setup.particles[i].material].density;
                    (setup.mass(i) * setup.gravity.norm() * (1.0 - cc.fluid.density / rho_p)).abs()
                })
                .fold(0.0, f64::max),
        }
    }

    /// Φ = max|f_D| / max W′ over the free particles: the fraction of the buoyant weight
    /// the flow still carries (0 in the hydrostatic state; settling criterion).
    pub fn fluid_force_ratio(&self) -> f64 {
        let f = self
            .ex
            .drag()
            .iter()
            .zip(&self.free)
            .filter(|(_, &free)| free)
            .map(|(d, _)| d.norm())
            .fold(0.0, f64::max);
        if self.max_buoyant_weight > 0.0 {
            f / self.max_buoyant_weight
        } else {
            0.0
        }
    }

    /// Start a stage: a fluid at rest with p = 0 (SPEC §3.9 "exact start of a coupled
    /// run"), the porosity of the current particles as nᵒ.
    pub fn begin_stage(&mut self, dem: &dyn DemBackend) {
        self.ex.reset_fluid();
        self.resync(dem);
        self.step = 0;
    }

    /// The porosity history restarts from the particles as they are (nᵒ = n), e.g. after
    /// the DEM moved on its own.
    pub fn resync(&mut self, dem: &dyn DemBackend) {
        self.ex.bin(dem.positions(), dem.velocities(), dem.radii());
        self.ex.roll();
    }

    /// The state between two steps, for a checkpoint.
    pub fn save(&self) -> CoupledStepState {
        CoupledStepState {
            exchange: self.ex.save(),
            forces: self.forces.clone(),
            step: self.step,
            info: self.info,
        }
    }

    /// Continue from what [`CoupledStep::save`] returned (instead of
    /// [`CoupledStep::begin_stage`] on a resumed stage).
    pub fn restore(&mut self, s: CoupledStepState) -> Result<(), String> {
        if s.forces.len() != self.forces.len() {
            return Err(format!(
                "the checkpoint holds {} particle forces for {} particles",
                s.forces.len(),
                self.forces.len()
            ));
        }
        self.ex.restore(s.exchange)?;
        self.forces = s.forces;
        self.step = s.step;
        self.info = s.info;
        Ok(())
    }

    /// One coupled step at stage time `t` (the start of the step), with `loads` added to the
    /// fluid forces.
    pub fn step(
        &mut self,
        dem: &mut dyn DemBackend,
        cfd: &mut dyn CfdBackend,
        t: f64,
        loads: &dyn ParticleLoads,
    ) -> Result<FluidStepInfo, RunError> {
        let step = self.step + 1;
        let ex = &mut self.ex;
        ex.bin(dem.positions(), dem.velocities(), dem.radii());
        let out = cfd.step(&FluidInput {
            step,
            time: t + self.dt_f,
            dt: self.dt_f,
            porosity: ex.porosity(),
            porosity_old: ex.porosity_old(),
            ksl: ex.ksl(),
            particle_velocity: ex.particle_velocity(),
        })?;
        self.info = FluidStepInfo {
            continuity_error: out.continuity_error,
            max_courant: out.max_courant,
        };
        ex.store_fluid(out);
        self.step = step;
        ex.particle_forces(
            dem.positions(),
            dem.velocities(),
            dem.radii(),
            &mut self.forces,
        );
        loads.add(t, &mut self.forces);
        dem.advance(self.ndf, &self.forces)?;
        check_particles(dem, || format!("fluid step {step}"))?;
        self.ex.roll();
        Ok(self.info)
    }

    /// The exchange fields (porosity, Ksl, Ū_p, and the fluid of the last step).
    pub fn exchange(&self) -> &Exchange {
        &self.ex
    }

    /// The fluid and loads' forces of the last step, one per particle [N].
    pub fn forces(&self) -> &[Vector3<f64>] {
        &self.forces
    }

    /// Diagnostics of the last fluid step.
    pub fn info(&self) -> FluidStepInfo {
        self.info
    }

    /// Fluid steps done in the current stage.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// NDF.
    pub fn ndf(&self) -> u64 {
        self.ndf
    }

    /// Δt_f = NDF·Δt [s].
    pub fn dt(&self) -> f64 {
        self.dt_f
    }
}

/// The step of a run without fluid: `chunk` DEM steps with the loads' forces held.
pub struct DryStep {
    forces: Vec<Vector3<f64>>,
    chunk: u64,
    dem_steps: u64,
}

impl DryStep {
    pub fn new(particles: usize, chunk: u64) -> Self {
        DryStep {
            forces: vec![Vector3::zeros(); particles],
            chunk: chunk.max(1),
            dem_steps: 0,
        }
    }

    /// DEM steps per step.
    pub fn chunk(&self) -> u64 {
        self.chunk
    }

    /// Advance `steps` (at most a chunk) DEM steps at stage time `t`.
    pub fn step(
        &mut self,
        dem: &mut dyn DemBackend,
        steps: u64,
        t: f64,
        loads: &dyn ParticleLoads,
    ) -> Result<(), RunError> {
        self.forces.fill(Vector3::zeros());
        loads.add(t, &mut self.forces);
        dem.advance(steps, &self.forces)?;
        self.dem_steps += steps;
        let done = dem.steps_done();
        check_particles(dem, || format!("DEM step {done}"))
    }

    /// The loads' forces of the last step [N].
    pub fn forces(&self) -> &[Vector3<f64>] {
        &self.forces
    }
}

/// A particle with a non-finite position or velocity ends the run (never written out).
fn check_particles(dem: &dyn DemBackend, when: impl FnOnce() -> String) -> Result<(), RunError> {
    let bad = dem
        .positions()
        .iter()
        .zip(dem.velocities())
        .position(|(x, v)| !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())));
    match bad {
        None => Ok(()),
        Some(i) => {
            let (x, v) = (dem.positions()[i], dem.velocities()[i]);
            Err(RunError::DemDiverged {
                when: when(),
                particle: i,
                position: [x.x, x.y, x.z],
                velocity: [v.x, v.y, v.z],
            })
        }
    }
}
