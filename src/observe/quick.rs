//! `quick`: the quick condition of a bed under upward flow (SPEC §3.8, §4.3 (a)).
//!
//! Either the contacts are lost (the largest contact force falls below
//! `contacts_epsilon` × the mean buoyant weight of a particle, m(1 − ρ_f/ρ_s)|g|), or the
//! base of the bed is unloaded: the excess pressure at the bed base reaches
//! `pressure_fraction` of the buoyant weight of all solids per unit cross-section
//! (the cross-section normal to gravity of the fluid mesh; 847.2 Pa for Table 6.1), i.e. the
//! effective stress at the base vanishes. Once either has held for `hold_time`, the condition
//! is recorded at the time it started; with `stop = true` the stage ends there.

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::line::VerticalLine;
use super::{pack, unpack, ObserveError, Observer, ObserverState, RunInfo, StepView, Verdict};
use crate::case::observe::{LineSpec, QuickSpec, StageName};

/// The observer's name in errors (it is built without its table's name).
const KIND: &str = "quick";

/// What a checkpoint keeps of a [`Quick`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct QuickState {
    /// Stage time since which the condition holds [s].
    since: Option<f64>,
    /// Stage time at which the recorded condition started [s].
    time: Option<f64>,
}

/// The `quick` observer.
pub struct Quick {
    spec: QuickSpec,
    mean_buoyant_weight: f64,
    quick_pressure: f64,
    line_spec: LineSpec,
    line: Option<VerticalLine>,
    since: Option<f64>,
    time: Option<f64>,
    p_line: Vec<f64>,
}

impl Quick {
    pub fn new(spec: &QuickSpec, run: &RunInfo) -> Self {
        let setup = &run.case.dem;
        let n = setup.particles.len();
        let rho_f = run.case.coupled.as_ref().map_or(0.0, |c| c.fluid.density);
        let g = setup.gravity.norm();
        let mean_buoyant_weight = (0..n)
            .map(|i| {
                let m = setup.mass(i);
                let rho_s = setup.materials[setup.particles[i].material].density;
                m * (1.0 - rho_f / rho_s) * g
            })
            .sum::<f64>()
            / n.max(1) as f64;
        // Cross-section of the mesh normal to the vertical.
        let area = run.case.coupled.as_ref().map_or(f64::NAN, |c| {
            let l = &c.mesh.lengths;
            match run.vertical {
                0 => l[1] * l[2],
                1 => l[0] * l[2],
                _ => l[0] * l[1],
            }
        });
        Quick {
            spec: spec.clone(),
            mean_buoyant_weight,
            quick_pressure: mean_buoyant_weight * n as f64 / area,
            line_spec: spec.line.clone(),
            line: None,
            since: None,
            time: None,
            p_line: Vec::new(),
        }
    }
}

impl Observer for Quick {
    fn stage(&self) -> StageName {
        StageName::Run
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            self.line = Some(VerticalLine::new(
                f.grid,
                view.run.vertical,
                view.run.bed_base,
                &self.line_spec,
            ));
        }
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        let st = view.dem.stats();
        let p_bottom = match (&view.fluid, &self.line) {
            (Some(f), Some(line)) => {
                line.sample(f.pressure, &mut self.p_line);
                line.pressure_at(0.0, &self.p_line, f.ksl, f.porosity)
            }
            _ => f64::NAN,
        };
        let contacts_lost =
            st.max_contact_force < self.spec.contacts_epsilon * self.mean_buoyant_weight;
        let base_unloaded = p_bottom >= self.spec.pressure_fraction * self.quick_pressure;
        let t = view.t;
        if contacts_lost || base_unloaded {
            let since = *self.since.get_or_insert(t);
            if self.time.is_none() && t - since >= self.spec.hold_time {
                self.time = Some(since);
                if self.spec.stop {
                    return Ok(Verdict::Stop(format!(
                        "quick condition since t = {since:e} s ({})",
                        if contacts_lost {
                            "contacts lost"
                        } else {
                            "base of the bed unloaded"
                        }
                    )));
                }
            }
        } else {
            self.since = None;
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        let state = QuickState {
            since: self.since,
            time: self.time,
        };
        pack(KIND, &state)
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: QuickState = unpack(KIND, state)?;
        self.since = state.since;
        self.time = state.time;
        Ok(())
    }

    fn finish(
        &mut self,
        _view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        results.insert("quick_condition".into(), json!(self.time.is_some()));
        results.insert("quick_pressure_pa".into(), json!(self.quick_pressure));
        results.insert("quick_time_s".into(), json!(self.time));
        Ok(())
    }
}
