//! The head schedule of the run stage (`[head]`, `crate::case::head`): which level is
//! held, and when it is steady — the discharge Q out of the `outflow` part (Σ n·U·A over
//! the cells behind it, [`FacePlane`]) changes by at most `steady_fraction`·|Q| over the
//! last `steady_window`, after `min_time` at the level, and the grains are at rest: the
//! fastest particle would move at most `steady_fraction` of the smallest diameter over the
//! window (a heaving sand beside the pile can carry a steady seepage flow while it still
//! rises) — or has lasted `max_time`.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use nalgebra::Vector3;

use crate::case::head::{HeadLevel, HeadSection};
use crate::case::CoupledCase;
use crate::observe::discharge::FacePlane;
use crate::observe::FluidView;

/// How a level stands after a step.
/// Where a head schedule is (a checkpoint): the level held, the stage time it started at
/// [s], and the discharge history of the level (stage time [s], Q [m³/s]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SchedulePosition {
    pub level: usize,
    pub t0: f64,
    pub history: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LevelState {
    Holding,
    /// The level is over: steady, or at its maximum time.
    Ended {
        steady: bool,
    },
}

/// The schedule's progress through a run stage.
pub struct HeadSchedule {
    spec: HeadSection,
    levels: Vec<HeadLevel>,
    k: usize,
    /// Stage time at which the current level started [s].
    t0: f64,
    /// Plane of the outflow part, its normal and outward sign (built with the first view).
    plane: Option<(FacePlane, usize, f64)>,
    /// (level time, Q) of the current level over the last two windows.
    history: VecDeque<(f64, f64)>,
}

impl HeadSchedule {
    pub fn new(spec: &HeadSection) -> Self {
        HeadSchedule {
            levels: spec.levels(),
            spec: spec.clone(),
            k: 0,
            t0: 0.0,
            plane: None,
            history: VecDeque::new(),
        }
    }

    /// The level held now.
    /// Where the schedule is, for a checkpoint.
    pub fn position(&self) -> SchedulePosition {
        SchedulePosition {
            level: self.k,
            t0: self.t0,
            history: self.history.iter().copied().collect(),
        }
    }

    /// Continue from [`HeadSchedule::position`].
    pub fn restore(&mut self, p: &SchedulePosition) -> Result<(), String> {
        if p.level >= self.levels.len() {
            return Err(format!(
                "the checkpoint holds level {} of a head schedule of {} levels",
                p.level,
                self.levels.len()
            ));
        }
        self.k = p.level;
        self.t0 = p.t0;
        self.history = p.history.iter().copied().collect();
        Ok(())
    }

    pub fn level(&self) -> HeadLevel {
        self.levels[self.k]
    }

    /// Stage time at which the current level started [s].
    pub fn level_t0(&self) -> f64 {
        self.t0
    }

    /// The longest a level can last [s].
    pub fn level_max_time(&self) -> f64 {
        self.spec.max_time
    }

    /// The longest the whole schedule can last [s].
    pub fn max_duration(&self) -> f64 {
        self.spec.max_time * self.levels.len() as f64
    }

    /// Move to the next level at stage time `t`; `None` after the last.
    pub fn advance(&mut self, t: f64) -> Option<HeadLevel> {
        if self.k + 1 >= self.levels.len() {
            return None;
        }
        self.k += 1;
        self.t0 = t;
        self.history.clear();
        Some(self.level())
    }

    /// Outward discharge through the outflow part [m³/s].
    fn discharge(&mut self, cc: &CoupledCase, f: &FluidView) -> f64 {
        let (plane, axis, sign) = self.plane.get_or_insert_with(|| {
            let grid = f.grid;
            match cc.cfd.patches.part(&self.spec.outflow) {
                Some((face, part)) => {
                    let a = face.axis();
                    let plane = FacePlane::of_side(
                        grid,
                        a,
                        face.sign(),
                        [part.from[0], part.from[1], part.from[2]],
                        [part.to[0], part.to[1], part.to[2]],
                        None,
                    );
                    (plane, a, face.sign())
                }
                None => (
                    FacePlane {
                        faces: Vec::new(),
                        area: 0.0,
                        at: 0.0,
                        width: None,
                    },
                    0,
                    1.0,
                ),
            }
        });
        *sign * plane.discharge(f, *axis)
    }

    /// The state after the step ending at stage time `t`, from the fluid `f` and the
    /// particles' velocities [m/s] and radii [m].
    pub fn observe(
        &mut self,
        cc: &CoupledCase,
        f: &FluidView,
        velocities: &[Vector3<f64>],
        radii: &[f64],
        t: f64,
    ) -> LevelState {
        let q = self.discharge(cc, f);
        let tl = t - self.t0;
        let s = &self.spec;
        self.history.push_back((tl, q));
        while self
            .history
            .front()
            .is_some_and(|&(t0, _)| t0 < tl - 2.0 * s.steady_window)
        {
            self.history.pop_front();
        }
        if tl >= s.min_time && tl >= s.steady_window {
            // Q one window ago: the latest sample at or before tl − window.
            let before = self
                .history
                .iter()
                .rev()
                .find(|&&(t0, _)| t0 <= tl - s.steady_window + 1e-12 * s.steady_window);
            if let Some(&(_, q0)) = before {
                let v_max = velocities.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let d_min = 2.0 * radii.iter().copied().fold(f64::INFINITY, f64::min);
                let at_rest =
                    radii.is_empty() || v_max * s.steady_window <= s.steady_fraction * d_min;
                if (q - q0).abs() <= s.steady_fraction * q.abs() && at_rest {
                    return LevelState::Ended { steady: true };
                }
            }
        }
        if tl >= s.max_time - 1e-12 * s.max_time {
            return LevelState::Ended { steady: false };
        }
        LevelState::Holding
    }
}
