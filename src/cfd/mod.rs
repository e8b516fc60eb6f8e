//! Native porous PISO solver for the volume-averaged Navier–Stokes equations (SPEC §1.2,
//! §1.3, §2): the Rust counterpart of the porous icoFoam variant.
//!
//! * [`BoxFace`] (from the leaf `crate::box_face`): the six faces of the mesh box;
//! * [`mesh`]: structured Cartesian mesh and its face addressing;
//! * [`fields`]: [`FlowState`], the serialisable solver state (U, p̃, φ, time, step);
//! * [`faces`]: which faces a patch part or a baffle selects (shared with the OpenFOAM
//!   backend);
//! * [`boundary`]: boundary conditions and baffles resolved per face;
//! * [`inlet_schedule`]: a superficial inlet following a time table u*(t) (a ramp);
//! * [`linear_solver`]: LDU matrices, PCG and PBiCGStab with OpenFOAM's residual;
//! * [`piso`]: [`PisoSolver::step`], one fluid step of SPEC §2.3.
//!
//! The coupling supplies per cell, at every fluid step, a [`FluidInput`]: the porosity now
//! and at the previous fluid call, Ksl = β/ρ_f and the mean particle velocity Ū_p. It reads
//! back the interstitial velocity (`FlowState::velocity`), the excess pressure in Pa
//! (`FlowState::pressure_pa`) and its cell gradient (`PisoSolver::pressure_gradient_pa`).
//! A new model term goes into `piso.rs` (see its module comment); a new boundary
//! condition into `boundary.rs`.

pub mod boundary;
pub mod config;
pub mod faces;
pub mod fields;
#[cfg(test)]
pub(crate) mod fixtures;
pub mod inlet_schedule;
pub mod linear_solver;
pub mod mesh;
pub mod piso;

use nalgebra::Vector3;

pub use crate::box_face::BoxFace;
pub use boundary::Boundary;
pub use fields::FlowState;
pub use linear_solver::SolverPerformance;
pub use mesh::{CellId, StructuredMesh};
pub use piso::{PisoSolver, StepReport};

use crate::error::CaseError;

/// Per-cell data the fluid step needs from the particles (all slices of length n_cells).
#[derive(Debug, Clone, Copy)]
pub struct FluidInput<'a> {
    /// Porosity n at the new time, in (0, 1] (SPEC §1.1).
    pub porosity: &'a [f64],
    /// Porosity nᵒ of the previous fluid call, in (0, 1] (SPEC §1.2).
    pub porosity_old: &'a [f64],
    /// Exchange coefficient Ksl = β/ρ_f in 1/s, >= 0 (SPEC §1.4, §1.6).
    pub ksl: &'a [f64],
    /// Volume-weighted mean particle velocity Ū_p in m/s (SPEC §1.1).
    pub particle_velocity: &'a [Vector3<f64>],
}

/// Errors of the fluid solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CfdError {
    /// The case sections are invalid.
    #[error("invalid case: {0}")]
    Case(#[from] CaseError),
    /// An input slice has the wrong length.
    #[error("fluid input `{field}` has {got} entries, the mesh has {expected} cells")]
    InputSize {
        /// Which input.
        field: &'static str,
        /// Number of cells.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// An input value is out of range.
    #[error("fluid input `{field}` is {value} in {cell}; allowed: {allowed}")]
    InvalidInput {
        /// Which input.
        field: &'static str,
        /// Where.
        cell: CellId,
        /// The value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// The time step is not a positive finite number.
    #[error("fluid time step {dt} s must be finite and > 0")]
    InvalidTimeStep {
        /// The value given (s).
        dt: f64,
    },
    /// The state vectors do not match the mesh.
    #[error("flow state does not fit the mesh ({cells} cells, {faces} faces)")]
    StateSize {
        /// Cells of the mesh.
        cells: usize,
        /// Faces of the mesh.
        faces: usize,
    },
    /// The solution blew up: a non-finite value or a velocity above `cfd.max_velocity`.
    #[error("fluid step {step} diverged: {field} = {value} in {cell}")]
    Diverged {
        /// The fluid step that failed (1-based count of steps).
        step: u64,
        /// The first offending cell.
        cell: CellId,
        /// "U" (velocity magnitude, m/s, or the non-finite component) or "p" (Pa).
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}
