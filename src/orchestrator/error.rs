//! Why a run failed: the engines, the run's own checks, its outputs.

use thiserror::Error;

use crate::backends::BackendError;
use crate::case::observe::StageName;
use crate::observe::ObserveError;

/// Failure of a run. The run folder keeps every row written before it, and `summary.json`
/// records `status = "failed"`, the message and the steps done.
#[derive(Debug, Error)]
pub enum RunError {
    /// An engine failed (a child process died, a protocol error, a divergent fluid step).
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// An output file could not be written.
    #[error("cannot write run output: {0}")]
    Io(#[from] std::io::Error),
    /// An observer could not write its output.
    #[error(transparent)]
    Observe(#[from] ObserveError),
    /// The settling stage did not reach its criterion in time.
    #[error(
        "settling did not converge: R = {ratio:.3e} >= settle.tolerance = {tolerance:.1e} after \
         settle.max_time = {max_time} s (a very viscous fluid settles slowly: raise \
         settle.max_time or loosen settle.tolerance)"
    )]
    NotSettled {
        /// The convergence ratio reached.
        ratio: f64,
        tolerance: f64,
        max_time: f64,
    },
    /// A particle state turned non-finite.
    #[error(
        "the DEM diverged after {when}: particle {particle} has position {position:?} and \
         velocity {velocity:?}"
    )]
    DemDiverged {
        /// "fluid step N" or "DEM step N".
        when: String,
        particle: usize,
        position: [f64; 3],
        velocity: [f64; 3],
    },
    /// The run cannot start as asked (e.g. a fluid engine for a DEM-only case).
    #[error("{0}")]
    Setup(String),
}

impl RunError {
    /// The stage label of errors that happened in `stage`, for the message.
    pub fn in_stage(self, stage: StageName, t: f64) -> Self {
        match self {
            // Step numbers restart with each stage: say which one.
            RunError::Backend(BackendError::Diverged { step, detail }) => {
                RunError::Backend(BackendError::Diverged {
                    step,
                    detail: format!("{detail} ({stage} stage, t = {t:e} s)"),
                })
            }
            other => other,
        }
    }
}
