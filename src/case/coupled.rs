//! Sections of a coupled (fluid–particle) case: `[coupling]` (exchange models and
//! schedule), `[settle]` (preparation to the hydrostatic state), `[inlet]` (upward
//! seepage), `[surcharge]` (consolidation load), `[run]` (loading stage and outputs).
//!
//! The fluid itself is described by `[fluid]`, `[mesh]` and `[cfd]` (`case::fluid`).
//! To add a loading, add an optional section here and its handling in
//! `orchestrator::coupled`.

use serde::{Deserialize, Serialize};

use crate::cfd::inlet_schedule::InletSchedule;
use crate::cfd::BoxFace;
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
    /// Largest porosity jump V_p/V_cell of `porosity = "centre"` a run accepts (`case::limits`).
    #[serde(default = "d_jump")]
    pub porosity_jump_limit: f64,
    /// Refuse a case outside the limits of `case::limits` (default true); false reports
    /// them in `summary.json` and runs anyway (to reproduce a setting outside them, or to
    /// study a divergence).
    #[serde(default = "d_true")]
    pub check_limits: bool,
}

fn d_true() -> bool {
    true
}

fn d_jump() -> f64 {
    0.1
}

impl Default for CouplingSection {
    fn default() -> Self {
        CouplingSection {
            ndf: 1,
            porosity: PorosityModel::default(),
            drag: DragModel::default(),
            porosity_floor: 0.05,
            porosity_jump_limit: d_jump(),
            check_limits: true,
        }
    }
}

fn d_tol() -> f64 {
    1e-3
}
fn d_fluid_tol() -> f64 {
    1e-3
}
fn d_settle_min() -> f64 {
    0.0
}

/// `[settle]`: settling under gravity and buoyancy with the coupled drag active, until the
/// contact forces balance, R = max|F_unbal|/max|F_contact| < `tolerance` (SPEC §3.8,
/// §4.3), and the flow carries no weight any more, Φ = max|f_fluid|/max W′ <
/// `fluid_force_tolerance` (f_fluid the drag and excess-pressure force of Eq. 3.9, W′ the
/// buoyant weight of a particle; Φ = 0 in the hydrostatic state). R alone is not enough:
/// in a viscous fluid a consolidating bed creeps with balanced forces (R small) while the
/// flow still carries a fraction of its weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleSection {
    /// Convergence tolerance on R.
    #[serde(default = "d_tol")]
    pub tolerance: f64,
    /// Convergence tolerance on Φ (coupled cases).
    #[serde(default = "d_fluid_tol")]
    pub fluid_force_tolerance: f64,
    /// Settle at least this long [s].
    #[serde(default = "d_settle_min")]
    pub min_time: f64,
    /// Give up after this long [s] (error: not converged). Default: 1 s for a DEM-only
    /// case; max(1 s, 40 τ_s) for a coupled one, τ_s the settling time of the bed
    /// (`case::limits`).
    #[serde(default)]
    pub max_time: Option<f64>,
    /// What reaching `max_time` unsettled does: `fail` the run (default) or `continue` to
    /// the run stage (recorded as `results.settling.converged = false`).
    #[serde(default)]
    pub at_max_time: AtMaxTime,
}

/// `settle.at_max_time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AtMaxTime {
    /// The run fails with the criteria it missed.
    #[default]
    Fail,
    /// The run stage starts from the state reached (a few rattlers need not stop a trial).
    Continue,
}

impl Default for SettleSection {
    fn default() -> Self {
        SettleSection {
            tolerance: d_tol(),
            fluid_force_tolerance: d_fluid_tol(),
            min_time: 0.0,
            max_time: None,
            at_max_time: AtMaxTime::Fail,
        }
    }
}

/// The settling stage of a run, resolved: the criteria and the maximum time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settling {
    pub tolerance: f64,
    /// Tolerance on Φ (infinite for a DEM-only case: no fluid).
    pub fluid_force_tolerance: f64,
    pub min_time: f64,
    pub max_time: f64,
    /// Whether `max_time` is the derived default (not set in the case).
    pub max_time_derived: bool,
    /// Settling time τ_s of the bed [s] (0 for a DEM-only case).
    pub settling_time_s: f64,
    /// `settle.at_max_time`.
    pub at_max_time: AtMaxTime,
}

impl SettleSection {
    /// Resolve with the limits of a coupled case (None: DEM-only).
    pub fn resolve(&self, limits: Option<&crate::case::limits::CoupledLimits>) -> Settling {
        let derived = limits.map_or(1.0, |l| l.default_settle_time());
        Settling {
            tolerance: self.tolerance,
            fluid_force_tolerance: if limits.is_some() {
                self.fluid_force_tolerance
            } else {
                f64::INFINITY
            },
            min_time: self.min_time,
            max_time: self.max_time.unwrap_or(derived),
            max_time_derived: self.max_time.is_none(),
            settling_time_s: limits.map_or(0.0, |l| l.settling_time_s),
            at_max_time: self.at_max_time,
        }
    }
}

/// `[inlet]`: a superficial velocity switched on at t = 0 of the loading stage, fixed, or
/// following a ramp or a time table over the stage (`crate::cfd::inlet_schedule`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletSection {
    /// Mesh side of the inlet: "zmin" etc.
    #[serde(default = "zmin")]
    pub patch: String,
    /// Superficial (Darcy) velocity into the domain u* [m/s], >= 0 (the start of a ramp;
    /// 0 and best left out with a `table`).
    #[serde(default)]
    pub superficial_velocity: f64,
    /// Linear ramp from `superficial_velocity` at t = 0 to `to` [m/s] at t = `duration`
    /// [s], held after.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<InletRamp>,
    /// u*(t): (t [s], u* [m/s]) points, t strictly increasing, piecewise linear, held
    /// before the first and after the last point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<Vec<[f64; 2]>>,
}

/// `inlet.ramp`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletRamp {
    /// Final superficial velocity [m/s], >= 0.
    pub to: f64,
    /// Length of the ramp [s], > 0.
    pub duration: f64,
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

/// `[run]`: the main stage: the loading of a coupled case (inlet or surcharge on, time
/// counted from the loading), or the whole of a DEM-only case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Simulated time of the stage [s].
    pub duration: f64,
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
    /// Floor of the deadline of every wait for an external engine's reply [s], 1e-3 to 1e6
    /// (default 60): a reply is awaited max(`stall_timeout`, 50 × the engine's slowest
    /// step so far), a start-up frame at least this long; an engine that sends nothing
    /// before the deadline (stopped, looping) is reported with its state and killed
    /// (`backends::process`).
    #[serde(default = "d_stall_timeout")]
    pub stall_timeout: f64,
    /// Walls (by `name` in `[[dem.walls]]`) removed when the stage starts, with their
    /// contacts: a hopper's gate, a dumping bin's floor that opens after settling.
    #[serde(default)]
    pub remove_walls: Vec<String>,
}

fn d_spin_wait() -> f64 {
    DEFAULT_SPIN_WAIT
}

/// Default `run.stall_timeout` [s] (`backends::process::DEFAULT_STALL_TIMEOUT`).
pub const DEFAULT_STALL_TIMEOUT_S: u64 = 60;

fn d_stall_timeout() -> f64 {
    DEFAULT_STALL_TIMEOUT_S as f64
}

impl CouplingSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        if self.ndf == 0 {
            return Err(CaseError::invalid(
                "coupling.ndf",
                "must be >= 1 (DEM steps per fluid step)",
            ));
        }
        let j = self.porosity_jump_limit;
        if !(j > 0.0 && j <= 1.0) {
            return Err(CaseError::out_of_range(
                "coupling.porosity_jump_limit",
                j,
                "(0, 1]",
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
        check::positive("settle.fluid_force_tolerance", self.fluid_force_tolerance)?;
        check::non_negative("settle.min_time", self.min_time)?;
        if let Some(m) = self.max_time {
            check::positive("settle.max_time", m)?;
        }
        if self.max_time.is_some_and(|m| self.min_time > m) {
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
        BoxFace::parse("inlet.patch", &self.patch)?;
        check::non_negative("inlet.superficial_velocity", self.superficial_velocity)?;
        if let Some(r) = &self.ramp {
            check::non_negative("inlet.ramp.to", r.to)?;
            check::positive("inlet.ramp.duration", r.duration)?;
            if self.table.is_some() {
                return Err(CaseError::invalid(
                    "inlet.ramp",
                    "give either `inlet.ramp` or `inlet.table`, not both",
                ));
            }
        }
        if self.table.is_some() && self.superficial_velocity != 0.0 {
            return Err(CaseError::invalid(
                "inlet.superficial_velocity",
                "with `inlet.table` the table gives u* from t = 0: leave it out",
            ));
        }
        if let Some(s) = self.schedule() {
            s.validate("inlet.table")?;
        }
        Ok(())
    }

    /// The time table of u* of a ramp or a table (None for a fixed u*).
    pub fn schedule(&self) -> Option<InletSchedule> {
        let face = BoxFace::from_name(&self.patch)?;
        let points = match (&self.ramp, &self.table) {
            (Some(r), _) => vec![[0.0, self.superficial_velocity], [r.duration, r.to]],
            (None, Some(t)) => t.clone(),
            (None, None) => return None,
        };
        Some(InletSchedule { face, points })
    }

    /// u* at stage time `t` [m/s].
    pub fn velocity_at(&self, t: f64) -> f64 {
        self.schedule()
            .map_or(self.superficial_velocity, |s| s.at(t))
    }
}

impl SurchargeSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        // A surcharge presses on the bed; a negative one would pull the top sphere out of it.
        check::non_negative("surcharge.pressure", self.pressure)?;
        if let Some(a) = self.area {
            check::positive("surcharge.area", a)?;
        }
        Ok(())
    }
}

impl RunSection {
    pub fn validate(&self) -> Result<(), CaseError> {
        check::positive("run.duration", self.duration)?;
        check::within("run.spin_wait", self.spin_wait, 0.0, 1.0)?;
        check::within("run.stall_timeout", self.stall_timeout, 1e-3, 1e6)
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
