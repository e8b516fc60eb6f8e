//! Sections of a coupled (fluid–particle) case: `[coupling]` (exchange models and
//! schedule), `[settle]` (preparation to the hydrostatic state), `[inlet]` (upward
//! seepage), `[surcharge]` (consolidation load), `[run]` (loading stage and outputs).
//!
//! The fluid itself is described by `[fluid]`, `[mesh]` and `[cfd]` (`case::fluid`).
//! To add a loading, add an optional section here and its handling in
//! `orchestrator::coupled`.

use serde::{Deserialize, Serialize};

use crate::coupling::{CouplingConfig, DragModel, PorosityModel};
use crate::error::{check, CaseError};

fn d_ndf() -> u64 {
    1
}
fn d_floor() -> f64 {
    0.05
}

/// `[coupling]` (SPEC §1.1, §1.4, §3.9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSection {
    /// DEM steps per fluid step (NDF = ntFoam), >= 1.
    #[serde(default = "d_ndf")]
    pub ndf: u64,
    /// Particle-to-cell porosity model: "centre" or "divided".
    #[serde(default)]
    pub porosity: PorosityModel,
    /// Drag law: "ergun_wen_yu".
    #[serde(default)]
    pub drag: DragModel,
    /// Lower clamp of the cell porosity (SPEC §1.1 guard).
    #[serde(default = "d_floor")]
    pub porosity_floor: f64,
}

impl Default for CouplingSection {
    fn default() -> Self {
        CouplingSection {
            ndf: 1,
            porosity: PorosityModel::default(),
            drag: DragModel::default(),
            porosity_floor: 0.05,
        }
    }
}

fn d_tol() -> f64 {
    1e-3
}
fn d_settle_max() -> f64 {
    1.0
}
fn d_settle_min() -> f64 {
    0.0
}
fn d_quick_eps() -> f64 {
    1e-6
}

/// `[settle]`: settling under gravity and buoyancy with the coupled drag active, until
/// the convergence ratio R = max|F_unbal|/max|F_contact| < `tolerance` (SPEC §3.8, §4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleSection {
    /// Convergence tolerance on R.
    #[serde(default = "d_tol")]
    pub tolerance: f64,
    /// Settle at least this long [s].
    #[serde(default = "d_settle_min")]
    pub min_time: f64,
    /// Give up after this long [s] (error: not converged).
    #[serde(default = "d_settle_max")]
    pub max_time: f64,
}

impl Default for SettleSection {
    fn default() -> Self {
        SettleSection {
            tolerance: 1e-3,
            min_time: 0.0,
            max_time: 1.0,
        }
    }
}

/// `[inlet]`: a fixed superficial velocity switched on at t = 0 of the loading stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletSection {
    /// Mesh side of the inlet: "zmin" etc.
    #[serde(default = "zmin")]
    pub patch: String,
    /// Superficial (Darcy) velocity into the domain u* [m/s], >= 0.
    pub superficial_velocity: f64,
}

fn zmin() -> String {
    "zmin".into()
}

/// `[surcharge]`: a constant force on the topmost particle from t = 0 of the loading
/// stage, F = pressure · area, along gravity (SPEC §4.3 (b)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurchargeSection {
    /// Surcharge P0 [Pa].
    pub pressure: f64,
    /// Loaded area [m²] (default: the mesh cross-section normal to z).
    pub area: Option<f64>,
}

/// `[run]`: the loading stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Simulated time after the loading is applied [s].
    pub duration: f64,
    /// Times (from the loading) of the pressure-profile outputs [s]; those after
    /// `duration` are not reached.
    #[serde(default)]
    pub profile_times: Vec<f64>,
    /// Fluid steps between rows of the time series.
    #[serde(default = "d_ndf")]
    pub series_interval: u64,
    /// Quick condition (SPEC §3.8): max contact force below `quick_epsilon` × mean
    /// buoyant weight of a particle.
    #[serde(default = "d_quick_eps")]
    pub quick_epsilon: f64,
    /// Quick condition of a column on a base (SPEC §4.3 (a)): the bottom excess pressure
    /// reaches this fraction of the buoyant weight of the solids per unit cross-section,
    /// i.e. the effective stress at the base vanishes.
    #[serde(default = "d_quick_fraction")]
    pub quick_pressure_fraction: f64,
    /// A quick condition counts once it has held this long [s] (the impulsive start of an
    /// inlet gives a one-step pressure spike that is not a quick condition).
    #[serde(default = "d_quick_hold")]
    pub quick_hold_time: f64,
    /// Stop the run once a quick condition is detected (it has no steady state).
    #[serde(default = "yes")]
    pub stop_when_quick: bool,
    /// How the orchestrator and its external engines wait for one another (no effect on
    /// results; see `backends::placement`): "spin" (default: each external engine on a
    /// core of its own, waiters poll their pipe for up to `spin_wait` before blocking),
    /// "one_core" (all on one core, blocking waits) or "free" (blocking waits, no
    /// placement: for engines that compute in parallel themselves).
    #[serde(default)]
    pub lock_step: LockStep,
    /// How long a waiter polls before it blocks with `lock_step = "spin"` [s], 0 to 1.
    #[serde(default = "d_spin_wait")]
    pub spin_wait: f64,
}

fn d_spin_wait() -> f64 {
    DEFAULT_SPIN_WAIT
}

fn d_quick_hold() -> f64 {
    1e-3
}

fn d_quick_fraction() -> f64 {
    0.999
}

fn yes() -> bool {
    true
}

impl CouplingSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        if self.ndf == 0 {
            return Err(CaseError::invalid(
                "coupling.ndf",
                "must be >= 1 (DEM steps per fluid step)",
            ));
        }
        self.config().validate("coupling")
    }

    /// The coupling-model selection used by `crate::coupling`.
    pub fn config(&self) -> CouplingConfig {
        CouplingConfig {
            porosity: self.porosity,
            drag: self.drag,
            porosity_floor: self.porosity_floor,
        }
    }
}

impl SettleSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        check::positive("settle.tolerance", self.tolerance)?;
        check::non_negative("settle.min_time", self.min_time)?;
        check::positive("settle.max_time", self.max_time)?;
        if self.min_time > self.max_time {
            return Err(CaseError::invalid(
                "settle.min_time",
                "must not exceed settle.max_time",
            ));
        }
        Ok(())
    }
}

impl InletSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        const SIDES: [&str; 6] = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];
        if !SIDES.contains(&self.patch.as_str()) {
            return Err(CaseError::invalid(
                "inlet.patch",
                format!(
                    "`{}` is not a mesh side; allowed: {}",
                    self.patch,
                    SIDES.join(", ")
                ),
            ));
        }
        check::non_negative("inlet.superficial_velocity", self.superficial_velocity)
    }
}

impl SurchargeSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        check::finite("surcharge.pressure", self.pressure)?;
        if let Some(a) = self.area {
            check::positive("surcharge.area", a)?;
        }
        Ok(())
    }
}

impl RunSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        check::positive("run.duration", self.duration)?;
        for (i, t) in self.profile_times.iter().enumerate() {
            // Times past the end of a (shortened) run are simply not reached.
            check::non_negative(&format!("run.profile_times[{i}]"), *t)?;
        }
        if self.series_interval == 0 {
            return Err(CaseError::invalid("run.series_interval", "must be >= 1"));
        }
        check::non_negative("run.quick_epsilon", self.quick_epsilon)?;
        check::within(
            "run.quick_pressure_fraction",
            self.quick_pressure_fraction,
            0.5,
            1.0,
        )?;
        check::non_negative("run.quick_hold_time", self.quick_hold_time)?;
        check::within("run.spin_wait", self.spin_wait, 0.0, 1.0)
    }
}

/// `run.lock_step`: how the orchestrator and its external engines wait for one another.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LockStep {
    /// Each external engine on its own core; waiters poll before they block.
    #[default]
    Spin,
    /// Everything on one core; blocking waits.
    OneCore,
    /// No placement; blocking waits.
    Free,
}

/// Default of `run.spin_wait` [s]: longer than a fluid step or an NDF-step DEM advance of
/// the reference cases, so those waits never block.
pub const DEFAULT_SPIN_WAIT: f64 = 5e-3;
