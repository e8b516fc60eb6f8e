//! Analytical and high-accuracy reference solutions for the verification cases (SPEC §4, §5).
//!
//! This module owns everything a run is compared against; it never depends on a solver
//! backend. Each file holds one case family:
//!
//! * [`ode`]: adaptive Dormand–Prince RK5(4) with dense output and event location, used for the
//!   piecewise-smooth DEM reference problems.
//! * [`free_fall`]: one sphere falling onto a wall (SPEC §4.1), closed-form stages and an ODE
//!   reference.
//! * [`two_particle`]: two stacked spheres between two walls (SPEC §4.2).
//! * [`soil`]: Ergun, Kozeny–Carman, quick condition, Terzaghi consolidation and the seepage
//!   transient of the 1D column (SPEC §4.3), plus a Crank–Nicolson solver of the same PDE.
//! * [`column`]: the 1D column runs (upward seepage, consolidation) against [`soil`], read from
//!   the files of a coupled run folder.
//! * [`fluidized_bed`]: the fluidization curve of a bed (Ergun, the bed weight, U_mf).
//! * [`sheet_pile`]: seepage under a sheet pile (SPEC §4.4): exit gradient and discharge
//!   against the flow net, Kozeny–Carman and the critical gradient, and the field plots.
//! * [`report`]: the verification table printed and saved by every check.
//! * [`plot_lines`]: the PNG plots of computed against reference curves.
//! * [`reference_files`]: the reference data and acceptance criteria of each case, read
//!   from `reference/<case>/reference.csv` and `reference.toml` (never repeated in code).
//!
//! To add a reference: create a file with a parameter struct (validated in a `new` returning
//! [`VerifyError`]), pure functions documented with the SPEC equation they implement, and
//! tests in `tests/verify_*.rs` that reproduce the SPEC numbers to the printed digits.

pub mod cases;
pub mod chromatography;
pub mod column;
pub mod cross;
pub mod fluidized_bed;
pub mod free_fall;
pub mod ode;
pub mod plot_lines;
pub mod reference_files;
pub mod report;
pub mod sheet_pile;
pub mod sinkhole;
pub mod soil;
pub mod two_particle;

use thiserror::Error;

/// Errors of the reference solutions.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VerifyError {
    /// A parameter is outside its physical range.
    #[error("parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The sphere does not leave the wall after its first impact, so rebound events do not
    /// exist for these parameters.
    #[error("the sphere stays in contact after the first impact (no rebound)")]
    NoRebound,
    /// The ODE integrator failed.
    #[error("ODE integration failed: {0}")]
    Ode(#[from] ode::OdeError),
}

/// Check that `value` is finite and > 0.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<(), VerifyError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(VerifyError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}
