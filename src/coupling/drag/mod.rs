//! Fluid–particle interaction coefficient β [kg m⁻³ s⁻¹] (SPEC §1.4).
//!
//! A drag law maps (cell porosity n, cell particle diameter d, cell slip speed |Ū_p − U|, fluid)
//! to β, the coefficient of the momentum exchange f_P = (β/ρ_f)(Ū_p − U) (Eq. 3.3), and to
//! β/(1−n), the per-particle drag coefficient of Eq. 3.9, evaluated directly so that dilute
//! cells (n → 1) do not produce 0/0.
//!
//! Laws are chosen by name in the case file through [`DragModel`]; to add one, write a file with
//! a type implementing [`DragLaw`], add a variant to [`DragModel`] and dispatch it below.

pub mod ergun_wen_yu;

use serde::{Deserialize, Serialize};

use super::Fluid;
pub use ergun_wen_yu::ErgunWenYu;

/// A drag correlation.
pub trait DragLaw {
    /// β [kg m⁻³ s⁻¹] for porosity `n`, diameter `d` [m] and slip speed `slip` = |Ū_p − U| [m/s].
    fn beta(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64;
    /// β/(1−n) [kg m⁻³ s⁻¹], evaluated without dividing by (1 − n).
    fn beta_over_solid_fraction(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64;
}

/// Drag law selected by name (`drag = "ergun_wen_yu"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragModel {
    /// Ergun (n ≤ 0.8) / Wen–Yu (n > 0.8) with Schiller–Naumann C_D, as in Tsuji et al. (1993).
    #[default]
    ErgunWenYu,
}

impl DragLaw for DragModel {
    fn beta(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64 {
        match self {
            DragModel::ErgunWenYu => ErgunWenYu.beta(n, d, slip, fluid),
        }
    }
    fn beta_over_solid_fraction(&self, n: f64, d: f64, slip: f64, fluid: &Fluid) -> f64 {
        match self {
            DragModel::ErgunWenYu => ErgunWenYu.beta_over_solid_fraction(n, d, slip, fluid),
        }
    }
}
