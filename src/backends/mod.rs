//! Backends: the engines behind the coupled loop.
//!
//! The orchestrator talks to a DEM engine through [`DemBackend`] and to a fluid engine
//! through [`CfdBackend`]. The coupling physics (porosity, drag, forces) is *not* here: it
//! lives once in `crate::coupling` and every backend combination uses it. A backend only
//! integrates its own equations. To add an engine, implement the trait in a new folder
//! and add its name to [`DemKind`] / [`CfdKind`].

pub mod native_cfd;
pub mod native_dem;
pub mod openfoam;
pub mod placement;
pub mod process;
pub mod yade;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use crate::dem::stats::{ContactForce, DemStats};

/// Which DEM engine to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum DemKind {
    Native,
    Yade,
}

/// Which fluid engine to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum CfdKind {
    Native,
    Openfoam,
}

/// Failure of an engine. External engines report their last output lines.
#[derive(Debug, Error)]
pub enum BackendError {
    #[error("{program} is not available: {reason}")]
    Unavailable { program: String, reason: String },
    #[error("{program} failed: {reason}\n--- last output of {program} ---\n{last_lines}")]
    ChildFailed {
        program: String,
        reason: String,
        last_lines: String,
    },
    #[error("protocol error with {program}: {reason}")]
    Protocol { program: String, reason: String },
    /// A child sent a frame that breaks the protocol (a wrong magic, count or step): it is
    /// killed at once, its output quoted.
    #[error(
        "protocol error with {program}: {reason}; killed\n--- last output of {program} ---\n{last_lines}"
    )]
    Corrupt {
        program: String,
        reason: String,
        last_lines: String,
    },
    #[error("the fluid solution diverged at fluid step {step}: {detail}")]
    Diverged { step: u64, detail: String },
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Other(String),
}

/// A DEM engine.
pub trait DemBackend {
    /// Short name for reports ("native", "yade").
    fn name(&self) -> &'static str;
    /// Current DEM time [s].
    fn time(&self) -> f64;
    /// DEM steps done so far.
    fn steps_done(&self) -> u64;
    /// Advance `steps` DEM steps with `external_forces` (one per particle, N) held
    /// constant over them; gravity is applied by the engine every step.
    fn advance(&mut self, steps: u64, external_forces: &[Vector3<f64>])
        -> Result<(), BackendError>;
    /// Particle centres [m] after the last advance.
    fn positions(&self) -> &[Vector3<f64>];
    /// Particle velocities [m/s] (the engine's current, half-step-lagged value).
    fn velocities(&self) -> &[Vector3<f64>];
    /// Particle angular velocities [rad/s] (half-step-lagged like the velocities). An
    /// external engine fetches them on the first call after an advance (and from then on
    /// with every exchange), so runs that never ask do not pay for them.
    fn angular_velocities(&self) -> &[Vector3<f64>];
    /// Particle radii [m].
    fn radii(&self) -> &[f64];
    /// Contact statistics after the last advance.
    fn stats(&self) -> DemStats;
    /// Normal forces of the current contacts.
    fn contact_forces(&self) -> Vec<ContactForce>;
    /// Let wall `wall` (index into `DemSetup::walls`) take part in contacts or not, from
    /// the next step on (a run stage removing the temporary middle wall of a hopper, or
    /// opening a bin). A disabled wall makes no contacts and its persistent contacts are
    /// dropped at once; enabled again, it starts with fresh contacts. A wall of fixed
    /// spheres (made of particles) cannot be disabled.
    fn set_wall_enabled(&mut self, wall: usize, enabled: bool) -> Result<(), BackendError>;
    /// Stop the engine (ends and reaps external processes).
    fn finish(&mut self) -> Result<(), BackendError>;
    /// Process ids of the engine's external processes (none for an in-process engine),
    /// for their CPU placement ([`placement`]).
    fn processes(&self) -> Vec<u32> {
        Vec::new()
    }
    /// Whether [`DemBackend::save_state`] works (checkpoints and `yadefoam resume`).
    fn can_checkpoint(&self) -> bool {
        false
    }
    /// The engine's complete evolving state (particles, contacts with their history, time,
    /// steps), serialised for a checkpoint.
    fn save_state(&self) -> Result<Vec<u8>, BackendError> {
        Err(not_checkpointable(self.name()))
    }
    /// Put back what [`DemBackend::save_state`] returned; the next advance continues as if
    /// the engine had never stopped.
    fn restore_state(&mut self, _state: &[u8]) -> Result<(), BackendError> {
        Err(not_checkpointable(self.name()))
    }
}

/// The error of an engine that cannot save or restore its state.
pub fn not_checkpointable(engine: &str) -> BackendError {
    BackendError::Other(format!(
        "the {engine} engine cannot be checkpointed (checkpoints and resume need the native \
         DEM: --dem native, with --cfd native or openfoam)"
    ))
}

/// Structured Cartesian cell layout shared by every fluid backend
/// (index = i + nx*(j + ny*k)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellLayout {
    pub origin: Vector3<f64>,
    pub spacing: Vector3<f64>,
    pub dims: [usize; 3],
}

/// Per-cell input of one fluid step (SPEC §2.2 step 1).
#[derive(Debug, Clone, Copy)]
pub struct FluidInput<'a> {
    /// Fluid step number (1-based).
    pub step: u64,
    /// Time at the end of this step [s].
    pub time: f64,
    /// Fluid step length [s].
    pub dt: f64,
    /// Porosity from the current particles n [-].
    pub porosity: &'a [f64],
    /// Porosity at the previous fluid step nᵒ [-].
    pub porosity_old: &'a [f64],
    /// Momentum exchange coefficient per unit fluid mass Ksl = β/ρ_f [1/s].
    pub ksl: &'a [f64],
    /// Cell mean particle velocity Ū_p [m/s].
    pub particle_velocity: &'a [Vector3<f64>],
}

/// Per-cell output of one fluid step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FluidOutput {
    /// Interstitial velocity U [m/s].
    pub velocity: Vec<Vector3<f64>>,
    /// Excess pore pressure p [Pa].
    pub pressure: Vec<f64>,
    /// Cell-centred ∇p [Pa/m].
    pub pressure_gradient: Vec<Vector3<f64>>,
    /// Continuity error of the step (OpenFOAM "sum local").
    pub continuity_error: f64,
    /// Largest Courant number of the step.
    pub max_courant: f64,
}

/// A fluid engine.
pub trait CfdBackend {
    /// Short name for reports ("native", "openfoam").
    fn name(&self) -> &'static str;
    /// The cell layout.
    fn layout(&self) -> &CellLayout;
    /// Run one fluid step; the output is valid until the next call.
    fn step(&mut self, input: &FluidInput<'_>) -> Result<&FluidOutput, BackendError>;
    /// Stop the engine (ends and reaps external processes, writes final fields).
    fn finish(&mut self) -> Result<(), BackendError>;
    /// Process ids of the engine's external processes (none for an in-process engine),
    /// for their CPU placement ([`placement`]).
    fn processes(&self) -> Vec<u32> {
        Vec::new()
    }
    /// The engine's evolving state (the flow fields and whatever a step carries to the
    /// next), serialised for a checkpoint (an external engine is asked for it, hence
    /// `&mut`).
    fn save_state(&mut self) -> Result<Vec<u8>, BackendError> {
        Err(not_checkpointable(self.name()))
    }
    /// Put back what [`CfdBackend::save_state`] returned.
    fn restore_state(&mut self, _state: &[u8]) -> Result<(), BackendError> {
        Err(not_checkpointable(self.name()))
    }
}
