//! `bounce`: the events of a sphere falling onto a wall below it and bouncing off
//! (SPEC §4.1 / §5), measured on its recorded height and velocity: impact (time and
//! velocity when the centre comes down to `wall_height` + r0), lowest point, contact duration, exit
//! velocity, apex (refined by a parabola through the three highest rows), the return to
//! the start height.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{pack, unpack, ObserveError, Observer, ObserverState, RunInfo, StepView, Verdict};
use crate::case::observe::{BounceSpec, StageName};

/// The observer's name in errors (it is built without its table's name).
const KIND: &str = "bounce";

/// What a checkpoint keeps of a [`Bounce`]: the rows recorded so far, borrowed when
/// saved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct BounceState<'a> {
    /// Stage times [s].
    t: Cow<'a, [f64]>,
    /// Heights of the centre [m].
    z: Cow<'a, [f64]>,
    /// Vertical velocities [m/s].
    vz: Cow<'a, [f64]>,
}

/// The `bounce` observer.
pub struct Bounce {
    particle: usize,
    /// Height of the centre at touch (wall height + radius) [m].
    r0: f64,
    z0: f64,
    t: Vec<f64>,
    z: Vec<f64>,
    vz: Vec<f64>,
}

impl Bounce {
    pub fn new(spec: &BounceSpec, run: &RunInfo) -> Self {
        let p = &run.case.dem.particles[spec.particle];
        Bounce {
            particle: spec.particle,
            r0: spec.wall_height + p.radius,
            z0: p.position[run.vertical],
            t: Vec::new(),
            z: Vec::new(),
            vz: Vec::new(),
        }
    }

    fn record(&mut self, view: &StepView) {
        let i = self.particle;
        self.t.push(view.t);
        self.z.push(view.height(i));
        self.vz.push(view.dem.velocities()[i][view.run.vertical]);
    }
}

impl Observer for Bounce {
    fn stage(&self) -> StageName {
        StageName::Run
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        // A resumed stage's rows so far, its start's included, come with `restore`.
        if !view.stage.resumed {
            self.record(view);
        }
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        self.record(view);
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        let state = BounceState {
            t: Cow::Borrowed(&self.t),
            z: Cow::Borrowed(&self.z),
            vz: Cow::Borrowed(&self.vz),
        };
        pack(KIND, &state)
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: BounceState = unpack(KIND, state)?;
        self.t = state.t.into_owned();
        self.z = state.z.into_owned();
        self.vz = state.vz.into_owned();
        Ok(())
    }

    fn finish(
        &mut self,
        _view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if let Value::Object(m) = bounce_events(&self.t, &self.z, &self.vz, self.r0, self.z0) {
            results.extend(m);
        }
        Ok(())
    }
}

/// Linear interpolation of the crossing time of `level` between rows `i` and `i+1`.
fn crossing(t: &[f64], z: &[f64], i: usize, level: f64) -> f64 {
    let (z0, z1) = (z[i], z[i + 1]);
    if z1 == z0 {
        t[i]
    } else {
        t[i] + (level - z0) / (z1 - z0) * (t[i + 1] - t[i])
    }
}

/// Vertex (t, z) of the parabola through three equally spaced points, in coordinates
/// centred on the middle point (well conditioned).
fn parabola_peak(t: &[f64], z: &[f64]) -> (f64, f64) {
    let h = 0.5 * (t[2] - t[0]);
    let a = (z[0] - 2.0 * z[1] + z[2]) / (2.0 * h * h);
    let b = (z[2] - z[0]) / (2.0 * h);
    if a >= 0.0 || h <= 0.0 {
        return (t[1], z[1]);
    }
    (t[1] - b / (2.0 * a), z[1] - b * b / (4.0 * a))
}

/// Events of the single-sphere bounce (SPEC §4.1 / §5) measured on the recorded trajectory.
/// `r0` is the height of the centre at touch, `z0` the start height.
pub fn bounce_events(t: &[f64], z: &[f64], vz: &[f64], r0: f64, z0: f64) -> Value {
    let mut impact = None;
    let mut exit = None;
    for i in 0..z.len().saturating_sub(1) {
        if impact.is_none() && z[i] >= r0 && z[i + 1] < r0 {
            impact = Some(i);
        } else if impact.is_some() && z[i] < r0 && z[i + 1] >= r0 {
            exit = Some(i);
            break;
        }
    }
    let mut res = json!({});
    if let Some(i) = impact {
        let ti = crossing(t, z, i, r0);
        res["impact_time_s"] = json!(ti);
        res["impact_velocity_m_s"] = json!(vz[i + 1]);
        let end = exit.unwrap_or(z.len() - 1);
        let (imin, zmin) =
            z[i..=end]
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (k, &v)| if v < acc.1 { (k, v) } else { acc },
                );
        res["lowest_z_m"] = json!(zmin);
        res["lowest_z_time_s"] = json!(t[i + imin]);
        if let Some(e) = exit {
            let te = crossing(t, z, e, r0);
            res["contact_duration_s"] = json!(te - ti);
            res["exit_velocity_m_s"] = json!(vz[e + 1]);
            // Apex after rebound, refined by a parabola through the three highest rows.
            let mut apex = None;
            for k in e + 1..z.len().saturating_sub(1) {
                if z[k + 1] < z[k] {
                    apex = Some(k);
                    break;
                }
            }
            if let Some(k) = apex {
                let (ta, za) = parabola_peak(&t[k - 1..=k + 1], &z[k - 1..=k + 1]);
                res["apex_z_m"] = json!(za);
                res["apex_time_s"] = json!(ta);
                // Undamped, the apex is the return to the initial height (SPEC §4.1: apex
                // 1.0000 m at 0.88014 s); it is the bounce time whatever the damping.
                res["bounce_time_s"] = json!(ta);
            }
            // First upward crossing of the initial height, if the sphere gets back there.
            let mut back = Value::Null;
            for k in e + 1..z.len().saturating_sub(1) {
                if z[k] < z0 && z[k + 1] >= z0 {
                    back = json!(crossing(t, z, k, z0));
                    break;
                }
            }
            res["return_to_start_time_s"] = back;
        }
    }
    res
}
