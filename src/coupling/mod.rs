//! Fluid–particle coupling physics shared by every backend combination (SPEC §1.1, §1.4–§1.6,
//! §3.9).
//!
//! This module owns what both sides of a coupled run must agree on, independently of which DEM
//! (native or YADE) and which fluid solver (native or OpenFOAM) is used:
//!
//! * [`grid`]: the structured fluid cell grid and the particle → cell lookup;
//! * [`porosity`]: cell porosity, mean particle velocity and mean diameter (centre binning or
//!   exact volume division);
//! * [`drag`]: the interaction coefficient β (Ergun / Wen–Yu);
//! * [`forces`]: per-cell exchange fields and per-particle fluid forces, and the momentum source
//!   on the fluid;
//! * [`schedule`]: when the exchange happens (NDF DEM steps per fluid step).
//!
//! Models are chosen by name in the case file (`porosity = "centre" | "divided"`,
//! `drag = "ergun_wen_yu"`). To add a model, add a variant to the corresponding enum
//! ([`porosity::PorosityModel`] or [`drag::DragModel`]) and its implementation file; the hot-path
//! functions write into caller-provided buffers and never allocate.

pub mod drag;
pub mod forces;
pub mod grid;
pub mod porosity;
pub mod schedule;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::check;
use crate::error::CaseError;

pub use drag::{DragLaw, DragModel};
pub use forces::ExchangeFields;
pub use grid::CellGrid;
pub use porosity::{CellFields, ParticleView, PorosityModel};
pub use schedule::ExchangeSchedule;

/// Fluid properties used by the coupling laws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fluid {
    /// Density ρ_f [kg/m³].
    pub density: f64,
    /// Dynamic viscosity μ [Pa s].
    pub viscosity: f64,
}

impl Fluid {
    /// Water of the 1D column (Table 6.1): ρ = 1000 kg/m³, μ = 0.984e-3 Pa s.
    pub fn water_table_6_1() -> Self {
        Fluid {
            density: 1000.0,
            viscosity: 0.984e-3,
        }
    }

    /// Validate (both > 0); `key` is the case-file path of this table.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check::positive(&format!("{key}.density"), self.density)?;
        check::positive(&format!("{key}.viscosity"), self.viscosity)
    }
}

/// Default porosity floor n_floor (SPEC §1.1 [U]).
pub const DEFAULT_POROSITY_FLOOR: f64 = 0.05;

fn default_floor() -> f64 {
    DEFAULT_POROSITY_FLOOR
}

/// Coupling model selection, as read from the case file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// Porosity model (`"centre"` or `"divided"`).
    #[serde(default)]
    pub porosity: PorosityModel,
    /// Drag law (`"ergun_wen_yu"`).
    #[serde(default)]
    pub drag: DragModel,
    /// Lower clamp of the cell porosity (default 0.05).
    #[serde(default = "default_floor")]
    pub porosity_floor: f64,
}

impl Default for CouplingConfig {
    fn default() -> Self {
        CouplingConfig {
            porosity: PorosityModel::default(),
            drag: DragModel::ErgunWenYu,
            porosity_floor: DEFAULT_POROSITY_FLOOR,
        }
    }
}

impl CouplingConfig {
    /// Validate; `key` is the case-file path of this table (e.g. `coupling`).
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        let k = format!("{key}.porosity_floor");
        if !(self.porosity_floor > 0.0 && self.porosity_floor < 1.0) {
            return Err(CaseError::out_of_range(k, self.porosity_floor, "(0, 1)"));
        }
        Ok(())
    }
}

/// Errors of the coupling hot path (mismatched buffers; never raised for valid set-ups).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CouplingError {
    /// A slice or buffer has the wrong length.
    #[error("{what}: length {got}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}

pub(crate) fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), CouplingError> {
    if got == expected {
        Ok(())
    } else {
        Err(CouplingError::Length {
            what,
            expected,
            got,
        })
    }
}
