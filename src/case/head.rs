//! `[head]`: a schedule of heads on a part of the fluid boundary for the run stage — the
//! upstream pressure of seepage under a sheet pile (SPEC §4.4 procedure, steps 3–4) raised
//! level by level from the baseline to beyond quick.
//!
//! ```toml
//! [head]
//! part = "kb"                      # a part of cfd.patches.<face>.parts with a fixed p
//! pressures = [200.0, 300.0, 400.0, 460.0, 500.0, 580.0]   # Pa, one level each
//! outflow = "hl"                   # where the steadiness of the discharge is judged
//! steady_fraction = 0.005          # |Q(t) − Q(t − steady_window)| <= fraction · |Q(t)|
//! steady_window = 2.0e-3           # s
//! min_time = 4.0e-3                # s held at least at every level
//! max_time = 0.05                  # s at most at a level (then flagged unsteady)
//! ```
//!
//! Each level is held with a fresh fluid engine at rest whose `part` carries the level's
//! pressure (the same in both fluid solvers: the pressure field of an incompressible flow
//! follows the boundary at once, and the velocity relaxes on n/K_sl, a few ms in sand).
//! A level ends when the discharge through `outflow` (Σ n·U·A over the cells behind it,
//! `observe::discharge`) is steady after `min_time`, or at `max_time`; the run stage ends
//! after the last level, or earlier when an observer stops it (the `exit_gradient`
//! observer, when the sand beside the pile is lifted).

use serde::{Deserialize, Serialize};

use super::fluid::{CfdSection, PressureBc};
use crate::error::{check, CaseError};

/// `[head]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadSection {
    /// The boundary part (`[[cfd.patches.<face>.parts]]` name) whose fixed pressure the
    /// levels set.
    pub part: String,
    /// Pressure of each level on `part` [Pa], in the order held.
    pub pressures: Vec<f64>,
    /// The boundary part through which the discharge is judged steady.
    pub outflow: String,
    /// Relative change of the discharge over `steady_window` below which a level is steady.
    #[serde(default = "d_fraction")]
    pub steady_fraction: f64,
    /// Window of the steadiness test [s].
    #[serde(default = "d_window")]
    pub steady_window: f64,
    /// Least time held at a level [s].
    #[serde(default = "d_min_time")]
    pub min_time: f64,
    /// Longest time held at a level [s]; a level that is not steady by then is recorded as
    /// unsteady and the next one starts.
    #[serde(default = "d_max_time")]
    pub max_time: f64,
}

fn d_fraction() -> f64 {
    0.005
}
fn d_window() -> f64 {
    2.0e-3
}
fn d_min_time() -> f64 {
    4.0e-3
}
fn d_max_time() -> f64 {
    0.05
}

/// One level of the schedule as the run sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadLevel {
    /// Index in `head.pressures` (0 = the first).
    pub index: usize,
    /// Its pressure on the part [Pa].
    pub pressure: f64,
}

impl HeadSection {
    /// Check the schedule against the fluid boundary `cfd`.
    pub fn validate(&self, cfd: &CfdSection) -> Result<(), CaseError> {
        if self.pressures.is_empty() {
            return Err(CaseError::invalid(
                "head.pressures",
                "needs at least one pressure [Pa]",
            ));
        }
        for (i, p) in self.pressures.iter().enumerate() {
            check::finite(&format!("head.pressures[{i}]"), *p)?;
        }
        check::within("head.steady_fraction", self.steady_fraction, 1e-9, 1.0)?;
        check::positive("head.steady_window", self.steady_window)?;
        check::non_negative("head.min_time", self.min_time)?;
        check::positive("head.max_time", self.max_time)?;
        if self.max_time < self.min_time.max(self.steady_window) {
            return Err(CaseError::out_of_range(
                "head.max_time",
                self.max_time,
                &format!(
                    ">= head.min_time and head.steady_window ({} s)",
                    self.min_time.max(self.steady_window)
                ),
            ));
        }
        let parts = cfd.patches.part_names();
        match cfd.patches.part(&self.part).map(|(_, p)| p) {
            None => {
                return Err(CaseError::invalid(
                    "head.part",
                    format!(
                        "`{}` is not a part of cfd.patches (parts: {})",
                        self.part,
                        parts.join(", ")
                    ),
                ))
            }
            Some(p) if !matches!(p.p, Some(PressureBc::FixedValue { .. })) => {
                return Err(CaseError::invalid(
                    "head.part",
                    format!(
                        "part `{}` must have a fixed pressure (p = {{ type = \"fixed_value\", value = ... }})",
                        self.part
                    ),
                ))
            }
            Some(_) => {}
        }
        if cfd.patches.part(&self.outflow).is_none() {
            return Err(CaseError::invalid(
                "head.outflow",
                format!(
                    "`{}` is not a part of cfd.patches (parts: {})",
                    self.outflow,
                    parts.join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// The levels in order.
    pub fn levels(&self) -> Vec<HeadLevel> {
        self.pressures
            .iter()
            .enumerate()
            .map(|(index, &pressure)| HeadLevel { index, pressure })
            .collect()
    }

    /// `cfd` with `part` at the pressure of `level`.
    pub fn apply(&self, cfd: &mut CfdSection, level: HeadLevel) {
        if let Some(p) = cfd.patches.part_mut(&self.part) {
            p.p = Some(PressureBc::FixedValue {
                value: level.pressure,
            });
        }
    }
}
