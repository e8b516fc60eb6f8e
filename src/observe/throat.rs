//! `throat`: the outcome of a granular flow through an opening (SPEC §4.6, the sinkhole
//! repair): does an arch form over the throat, or do the particles flow through?
//!
//! A particle passes when its centre crosses the throat plane (the vertical coordinate of
//! `center`) downwards within `radius` of the throat's axis (a particle falling beside the
//! funnel is not counted). The outcome, decided after a step:
//!
//! * **stable** (an arch holds): no particle has passed for `hold_time` and the
//!   convergence ratio R = max|F_unbal|/max|F_contact| of the step is below
//!   `ratio_tolerance` (the particles above the throat are at rest on each other), with at
//!   least one particle still above the throat. With `rest_speed`, "at rest" is instead
//!   every particle left above the throat within the catchment slower than it (the
//!   scene's R also counts the particles that fell through and still bounce below);
//! * **unstable**: every particle that started above the throat within the catchment
//!   (`catchment_radius` of the axis, default twice the opening's) has passed, or the
//!   stage ends first (`run.duration` is the hard time limit; `decided_by = "time
//!   limit"`).
//!
//! Results: `stable`, `particles_passed`, `decision_time_s` (stage time of the decision),
//! `decided_by` (`arch`, `all passed`, `time limit`) and `throat_rule` (the rule, in words,
//! with its numbers). With `stop = true` the stage ends at a decision.

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{pack, unpack, ObserveError, Observer, ObserverState, RunInfo, StepView, Verdict};
use crate::case::observe::{StageName, ThroatSpec};

const KIND: &str = "throat";

/// What a checkpoint keeps of a [`Throat`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ThroatState {
    above: Vec<bool>,
    candidates: usize,
    passed: usize,
    last_pass: f64,
    decision: Option<(bool, f64, String)>,
}

/// The `throat` observer.
pub struct Throat {
    spec: ThroatSpec,
    vertical: usize,
    /// Each particle is above the throat plane (at the stage's start or since it rose).
    above: Vec<bool>,
    /// Particles above the throat within its column at the stage's start.
    candidates: usize,
    passed: usize,
    /// Stage time of the last pass [s] (0 before any).
    last_pass: f64,
    /// (stable, stage time, decided by).
    decision: Option<(bool, f64, String)>,
}

impl Throat {
    pub fn new(spec: &ThroatSpec, run: &RunInfo) -> Self {
        Throat {
            spec: spec.clone(),
            vertical: run.vertical,
            above: Vec::new(),
            candidates: 0,
            passed: 0,
            last_pass: 0.0,
            decision: None,
        }
    }

    /// Horizontal distance of `x` from the throat's axis [m].
    fn off_axis(&self, x: &nalgebra::Vector3<f64>) -> f64 {
        (0..3)
            .filter(|&a| a != self.vertical)
            .map(|a| (x[a] - self.spec.center[a]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Radius of the column above the throat whose particles are still to pass [m].
    fn catchment(&self) -> f64 {
        self.spec.catchment_radius.unwrap_or(2.0 * self.spec.radius)
    }

    fn rule(&self) -> String {
        let rest = match self.spec.rest_speed {
            Some(v) => format!("every particle left above it slower than {v} m/s"),
            None => format!("R < {}", self.spec.ratio_tolerance),
        };
        format!(
            "stable: no particle through the throat (radius {} m at height {} m) for {} s and \
             {rest}; unstable: every particle above it within {} m of its axis passed, or the \
             stage's end",
            self.spec.radius,
            self.spec.center[self.vertical],
            self.spec.hold_time,
            self.catchment()
        )
    }
}

impl Observer for Throat {
    fn stage(&self) -> StageName {
        StageName::Run
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let h = self.spec.center[self.vertical];
        let pos = view.dem.positions();
        self.above = pos.iter().map(|x| x[self.vertical] >= h).collect();
        self.candidates = pos
            .iter()
            .filter(|x| x[self.vertical] >= h && self.off_axis(x) <= self.catchment())
            .count();
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if self.decision.is_some() {
            return Ok(Verdict::Continue);
        }
        let h = self.spec.center[self.vertical];
        for (i, x) in view.dem.positions().iter().enumerate() {
            let now = x[self.vertical] >= h;
            if self.above[i] && !now && self.off_axis(x) <= self.spec.radius {
                self.passed += 1;
                self.last_pass = view.t;
            }
            self.above[i] = now;
        }
        let catchment = self.catchment();
        let mut left = 0;
        let mut fastest = 0.0f64;
        for ((&a, x), v) in self
            .above
            .iter()
            .zip(view.dem.positions())
            .zip(view.dem.velocities())
        {
            if a && self.off_axis(x) <= catchment {
                left += 1;
                fastest = fastest.max(v.norm());
            }
        }
        let at_rest = match self.spec.rest_speed {
            Some(v) => fastest < v,
            None => view.dem.stats().ratio() < self.spec.ratio_tolerance,
        };
        let decision = if self.candidates > 0 && left == 0 {
            Some((false, "all passed"))
        } else if view.t - self.last_pass >= self.spec.hold_time && at_rest && left > 0 {
            Some((true, "arch"))
        } else {
            None
        };
        let Some((stable, by)) = decision else {
            return Ok(Verdict::Continue);
        };
        self.decision = Some((stable, view.t, by.to_string()));
        Ok(if self.spec.stop {
            Verdict::Stop(format!(
                "{} at t = {:.4} s ({} particles passed)",
                if stable {
                    "an arch holds"
                } else {
                    "the particles flowed through"
                },
                view.t,
                self.passed
            ))
        } else {
            Verdict::Continue
        })
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        let (stable, time, by) =
            self.decision
                .clone()
                .unwrap_or((false, view.t, "time limit".into()));
        results.insert("stable".into(), json!(stable));
        results.insert("particles_passed".into(), json!(self.passed));
        results.insert("decision_time_s".into(), json!(time));
        results.insert("decided_by".into(), json!(by));
        results.insert("throat_rule".into(), json!(self.rule()));
        Ok(())
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(
            KIND,
            &ThroatState {
                above: self.above.clone(),
                candidates: self.candidates,
                passed: self.passed,
                last_pass: self.last_pass,
                decision: self.decision.clone(),
            },
        )
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let s: ThroatState = unpack(KIND, state)?;
        self.above = s.above;
        self.candidates = s.candidates;
        self.passed = s.passed;
        self.last_pass = s.last_pass;
        self.decision = s.decision;
        Ok(())
    }
}
