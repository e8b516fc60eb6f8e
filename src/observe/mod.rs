//! Observers: what a run measures and writes, chosen by the case file
//! (`[observe.<name>]`, schema in [`crate::case::observe`]).
//!
//! The run loop (`crate::orchestrator`) knows nothing of what a case measures: after each
//! step it hands a [`StepView`] (the DEM engine, the fluid fields of the step, the time)
//! to every observer of the current stage. An observer writes its own files, may ask the
//! stage to stop ([`Verdict::Stop`], e.g. a quick condition), and puts its results into
//! `summary.json` at the end of its stage.
//!
//! * [`series`]: one CSV row of chosen quantities every N steps (`series.csv`,
//!   `settling.csv`, `top_particle.csv`, `settlement.csv`, ...);
//! * [`profile`]: a fluid field along a vertical line of cells, at given times or at the
//!   end of a stage (`pressure_profiles.csv`, `porosity_profile.csv`);
//! * [`quick`]: the quick condition (contacts lost or the base of the bed unloaded);
//! * [`trajectory`]: the height of every particle (`trajectory.csv`);
//! * [`contact_forces`]: the normal force of chosen contacts (`contacts.csv`);
//! * [`bounce`]: the events of a sphere bouncing on a wall (SPEC §4.1);
//! * [`discharge`]: the discharge through a plane of cell faces (a patch, a layer);
//! * [`cross_section`]: a fluid field along a line of cells parallel to any axis;
//! * [`bed`]: the bed of a coupled case: pressure drop, superficial velocity, height,
//!   porosity (the fluidization curve);
//! * [`exit_gradient`]: seepage under a structure, level by level of a head schedule:
//!   discharge, exit gradient, lift of the grains beside it (`flow_vs_exit_gradient.csv`);
//! * [`throat`]: whether an arch forms over an opening or the particles flow through;
//! * [`vtk`]: ParaView files of the particles, the fluid cells and the walls.
//!
//! To add an observer: its spec in `crate::case::observe`, a file here implementing
//! [`Observer`], and its arm in [`build`].

pub mod bed;
pub mod bounce;
pub mod contact_forces;
pub mod cross_section;
pub mod discharge;
pub mod exit_gradient;
pub mod line;
pub mod packing;
pub mod profile;
pub mod quick;
pub mod series;
pub mod throat;
pub mod trajectory;
pub mod vtk;

use nalgebra::Vector3;
use serde_json::{Map, Value};
use thiserror::Error;

use crate::backends::DemBackend;
use crate::case::head::HeadLevel;
use crate::case::observe::{ObserverSpec, StageName};
use crate::case::LoadedCase;
use crate::coupling::CellGrid;
use crate::output::RunDir;

/// Failure of an observer (its output could not be written).
#[derive(Debug, Error)]
pub enum ObserveError {
    #[error("observer `{observer}` cannot write {file}: {source}")]
    Io {
        observer: String,
        file: String,
        source: std::io::Error,
    },
    #[error("observer `{observer}`: its checkpointed state cannot be {what}: {reason}")]
    Checkpoint {
        observer: String,
        what: &'static str,
        reason: String,
    },
    #[error("observer `{observer}` cannot write its ParaView files: {source}")]
    Vtk {
        observer: String,
        source: crate::output::vtk::VtkError,
    },
}

impl ObserveError {
    pub(crate) fn io(observer: &str, file: &str, source: std::io::Error) -> Self {
        ObserveError::Io {
            observer: observer.to_string(),
            file: file.to_string(),
            source,
        }
    }
}

/// The checkpointed state of an observer: its own serialisation ([`pack`]).
pub type ObserverState = Vec<u8>;

/// Serialise an observer's state `state` (MessagePack: every f64 bit for bit, NaN and
/// infinities included) for a checkpoint.
pub fn pack<T: serde::Serialize>(observer: &str, state: &T) -> Result<ObserverState, ObserveError> {
    rmp_serde::to_vec(state).map_err(|e| ObserveError::Checkpoint {
        observer: observer.to_string(),
        what: "written",
        reason: e.to_string(),
    })
}

/// Read back what [`pack`] wrote.
pub fn unpack<T: serde::de::DeserializeOwned>(
    observer: &str,
    bytes: &[u8],
) -> Result<T, ObserveError> {
    rmp_serde::from_slice(bytes).map_err(|e| ObserveError::Checkpoint {
        observer: observer.to_string(),
        what: "read",
        reason: e.to_string(),
    })
}

/// What an observer says after a step.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    Continue,
    /// End the stage now (not an error), with the reason.
    Stop(String),
}

/// Facts of the whole run, fixed before it starts.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo<'a> {
    pub case: &'a LoadedCase,
    /// The vertical axis (0, 1, 2): the dominant component of gravity (z without gravity).
    pub vertical: usize,
    /// Height of the base of the particle bed along the vertical [m] (the lowest sphere
    /// bottom of the initial scene): the origin of profile heights.
    pub bed_base: f64,
}

impl<'a> RunInfo<'a> {
    pub fn new(case: &'a LoadedCase) -> Self {
        let g = case.dem.gravity;
        let vertical = if g.norm() > 0.0 { g.iamax() } else { 2 };
        RunInfo {
            case,
            vertical,
            bed_base: case.bed_base,
        }
    }

    /// Unit vector of gravity (−z without gravity).
    pub fn down(&self) -> Vector3<f64> {
        let g = self.case.dem.gravity;
        if g.norm() > 0.0 {
            g.normalize()
        } else {
            -Vector3::z()
        }
    }
}

/// Facts of a stage, fixed when it starts.
#[derive(Debug, Clone, Copy)]
pub struct StageInfo {
    pub stage: StageName,
    /// The particle highest along the vertical at the start of the stage.
    pub top_particle: usize,
    /// Its height then [m].
    pub top_z0: f64,
    /// DEM time at the start of the stage [s].
    pub t0: f64,
    /// Simulated time of one step of the stage (a fluid step, or a DEM chunk) [s].
    pub step_dt: f64,
    /// The level of the head schedule being held (`[head]`, run stage only).
    pub level: Option<HeadLevel>,
    /// Stage time at which that level started [s] (0 without a schedule).
    pub level_t0: f64,
    /// The stage continues from a checkpoint (`yadefoam resume`): its files exist,
    /// truncated to their checkpointed length, and are opened for appending
    /// ([`SeriesWriter::start`](crate::output::SeriesWriter::start)); the observer's state
    /// follows in [`Observer::restore`].
    pub resumed: bool,
}

/// The fluid side of a step.
#[derive(Debug, Clone, Copy)]
pub struct FluidView<'a> {
    /// The fluid cells (index = i + nx·(j + ny·k)).
    pub grid: &'a CellGrid,
    /// Cell porosity n of the step [-].
    pub porosity: &'a [f64],
    /// Interstitial velocity U [m/s].
    pub velocity: &'a [Vector3<f64>],
    /// Excess pore pressure p [Pa].
    pub pressure: &'a [f64],
    /// K_sl = β/ρ_f [1/s].
    pub ksl: &'a [f64],
    /// Fluid force on each particle (drag, pressure gradient and buoyancy) held over the
    /// DEM steps of the step [N].
    pub particle_forces: &'a [Vector3<f64>],
    pub continuity_error: f64,
    pub max_courant: f64,
}

/// What an observer sees after a step (or at the start or end of a stage).
#[derive(Clone, Copy)]
pub struct StepView<'a> {
    pub run: &'a RunInfo<'a>,
    pub stage: &'a StageInfo,
    /// Steps done in the stage (0 at its start).
    pub step: u64,
    /// Time since the start of the stage [s].
    pub t: f64,
    pub dem: &'a dyn DemBackend,
    /// The fluid, in a coupled run.
    pub fluid: Option<FluidView<'a>>,
}

impl StepView<'_> {
    /// Height of particle `i` along the vertical [m].
    pub fn height(&self, i: usize) -> f64 {
        self.dem.positions()[i][self.run.vertical]
    }
}

/// One observer of a run.
pub trait Observer {
    /// The stage it watches.
    fn stage(&self) -> StageName;
    /// The stage starts (create files here: a stage that never starts leaves none).
    fn start(&mut self, view: &StepView) -> Result<(), ObserveError>;
    /// After each step of the stage.
    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError>;
    /// A level of the head schedule ended (`steady`: by the steadiness test, else at its
    /// maximum time), before the next one starts or the stage finishes.
    fn level_end(
        &mut self,
        _view: &StepView,
        _level: HeadLevel,
        _steady: bool,
    ) -> Result<(), ObserveError> {
        Ok(())
    }
    /// The stage ended (normally or stopped by an observer): close files, add results.
    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError>;
    /// A checkpoint between two steps of its stage: everything the observer needs to go on
    /// as if never stopped — what `start` took from the particles or fluid of the stage's
    /// start, and what `observe` and `level_end` have gathered — packed with [`pack`]. Its
    /// files are complete on disk when it returns (rows are flushed as written). What
    /// `start` derives from the case alone (cell lines, planes) need not be saved. An
    /// observer without such state keeps this default.
    fn save(&self) -> Result<ObserverState, ObserveError> {
        Ok(Vec::new())
    }
    /// Resume: called right after `start` on a resumed stage (`view.stage.resumed`, the
    /// view of the checkpointed step) with what [`Observer::save`] returned; after it the
    /// observer must write exactly what it would have written without the interruption,
    /// byte for byte. Files it rewrites whole (a `.pvd`) are rewritten here.
    fn restore(&mut self, _view: &StepView, _state: &[u8]) -> Result<(), ObserveError> {
        Ok(())
    }
}

/// The file an observer writes: `file`, or `<name>.csv`.
pub(crate) fn file_name(name: &str, file: &Option<String>) -> String {
    file.clone().unwrap_or_else(|| format!("{name}.csv"))
}

/// Build the observer `name` of `spec` writing into `out`.
pub fn build(name: &str, spec: &ObserverSpec, run: &RunInfo, out: &RunDir) -> Box<dyn Observer> {
    match spec {
        ObserverSpec::Series(s) => Box::new(series::Series::new(name, s, run, out)),
        ObserverSpec::Profile(s) => Box::new(profile::Profile::new(name, s, out)),
        ObserverSpec::Quick(s) => Box::new(quick::Quick::new(s, run)),
        ObserverSpec::Trajectory(s) => Box::new(trajectory::TrajectoryObserver::new(name, s, out)),
        ObserverSpec::ContactForces(s) => {
            Box::new(contact_forces::ContactForces::new(name, s, run, out))
        }
        ObserverSpec::Bounce(s) => Box::new(bounce::Bounce::new(s, run)),
        ObserverSpec::Vtk(s) => Box::new(vtk::VtkObserver::new(name, s, run, out)),
        ObserverSpec::Discharge(s) => Box::new(discharge::Discharge::new(name, s, out)),
        ObserverSpec::CrossSection(s) => Box::new(cross_section::CrossSection::new(name, s, out)),
        ObserverSpec::Bed(s) => Box::new(bed::Bed::new(name, s, out)),
        ObserverSpec::ExitGradient(s) => {
            Box::new(exit_gradient::ExitGradient::new(name, s, run, out))
        }
        ObserverSpec::Throat(s) => Box::new(throat::Throat::new(s, run)),
        ObserverSpec::Packing(s) => Box::new(packing::Packing::new(name, s, out)),
    }
}

/// Build every observer of the case.
pub fn build_all(run: &RunInfo, out: &RunDir) -> Vec<Box<dyn Observer>> {
    run.case
        .observers
        .iter()
        .map(|(name, spec)| build(name, spec, run, out))
        .collect()
}
