//! The run loop, generic over the engines: the stages of a case, the one coupled step,
//! and the hand-over of every step to the case's observers.
//!
//! * [`run`]: a run's stages and `summary.json` ([`run::run_case`]);
//! * [`checkpoint`]: checkpoints of a run and what `yadefoam resume` reads back;
//! * [`step`]: the coupled step ([`step::CoupledStep`]) and the DEM-only step;
//! * [`exchange`]: the per-step exchange fields on top of `crate::coupling`;
//! * [`loads`]: the loads of a stage on particles (surcharge);
//! * [`engines`]: the fluid engine of each stage (native or OpenFOAM);
//! * [`error`]: why a run failed;
//! * [`progress`]: the progress bar.
//!
//! The loop never knows which engine it drives (it only sees the `DemBackend` /
//! `CfdBackend` traits) nor what the case measures (the observers of `crate::observe`), so
//! every engine combination runs the same code and a new geometry needs a case file only.

pub mod checkpoint;
pub mod engines;
pub mod error;
pub mod exchange;
pub mod head;
pub mod loads;
pub mod progress;
pub mod run;
pub mod step;

pub use error::RunError;
pub use run::{run_case, run_case_with, RunOptions};
