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
    /// The settling stage did not reach its criteria in time.
    #[error("settling did not converge after settle.max_time = {max_time} s{}: {}",
        if *max_time_derived { " (the default: max(1 s, 40 τ_s))" } else { "" },
        not_settled_reason(*ratio, *tolerance, *fluid_ratio, *fluid_tolerance, *settling_time_s, *kinetic_energy))]
    NotSettled {
        /// The convergence ratio R reached.
        ratio: f64,
        tolerance: f64,
        /// Φ = max|f_fluid|/max W′ reached (0 without fluid).
        fluid_ratio: f64,
        fluid_tolerance: f64,
        max_time: f64,
        max_time_derived: bool,
        /// τ_s of the bed [s] (0 without fluid).
        settling_time_s: f64,
        /// Kinetic energy of the particles [J].
        kinetic_energy: f64,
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
    /// SIGINT or SIGTERM arrived (`crate::signals`); the run stopped at the end of a step,
    /// after writing a checkpoint there when its engines can (`checkpoint`).
    #[error("interrupted by {signal} at t = {time:.4e} s of the {stage} stage{}",
        if *checkpoint { ", checkpoint written" } else { "" })]
    Interrupted {
        signal: nix::sys::signal::Signal,
        stage: StageName,
        time: f64,
        checkpoint: bool,
    },
    /// A checkpoint could not be written, or the one to resume from cannot be used.
    #[error(transparent)]
    Checkpoint(#[from] super::checkpoint::CheckpointError),
    /// The run cannot start as asked (e.g. a fluid engine for a DEM-only case).
    #[error("{0}")]
    Setup(String),
}

impl RunError {
    /// An engine's failure while a SIGINT/SIGTERM is pending is the interrupt (a wait for a
    /// child's frame gives up when one arrives, `crate::signals`).
    pub fn or_interrupted(self, stage: StageName, time: f64) -> Self {
        match crate::signals::requested() {
            Some(signal) => RunError::Interrupted {
                signal,
                stage,
                time,
                checkpoint: false,
            },
            None => self,
        }
    }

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

/// Why settling has not converged, and what to change.
fn not_settled_reason(
    ratio: f64,
    tolerance: f64,
    fluid_ratio: f64,
    fluid_tolerance: f64,
    tau_c: f64,
    kinetic_energy: f64,
) -> String {
    let mut parts = Vec::new();
    if fluid_ratio >= fluid_tolerance {
        parts.push(format!(
            "the flow still carries Φ = {fluid_ratio:.3e} of the largest buoyant weight \
             (settle.fluid_force_tolerance = {fluid_tolerance:.1e}): the bed is still \
             consolidating, the relaxation time of its slowest mode is τ_s = {tau_c:.3e} s; \
             raise settle.max_time or settle.fluid_force_tolerance"
        ));
    }
    if ratio >= tolerance {
        parts.push(format!(
            "the contact forces are not balanced, R = {ratio:.3e} >= settle.tolerance = \
             {tolerance:.1e}, with a kinetic energy of {kinetic_energy:.3e} J (the particles \
             still oscillate or move); raise settle.max_time, loosen settle.tolerance or add \
             damping (dem.damping)"
        ));
    }
    if parts.is_empty() {
        parts.push(format!(
            "R = {ratio:.3e}, Φ = {fluid_ratio:.3e} are within their tolerances only at the \
             very end"
        ));
    }
    parts.join("; and ")
}
