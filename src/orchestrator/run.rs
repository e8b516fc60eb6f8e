//! A run: the stages of a case on a DEM engine (and, for a coupled case, a fluid engine
//! per stage), observed by the case's observers, with `summary.json` written when the run
//! starts (`status = "running"`) and when it ends (`completed`, `failed` with the error
//! and the steps done, or `interrupted` by SIGINT/SIGTERM at the end of a step).
//!
//! Stages (SPEC §3.9, §4.3):
//! 1. `settle` (always for a coupled case, and for a DEM-only case with `[settle]`): gravity
//!    and buoyancy, the inlet closed, until R = max|F_unbal|/max|F_contact| <
//!    `settle.tolerance` after `settle.min_time`, or an error at `settle.max_time`;
//! 2. `run`: a fresh fluid at rest with p = 0, the loads of the case (inlet, surcharge)
//!    switched on, the walls of `run.remove_walls` removed, time counted from here, for `run.duration` or until an observer stops
//!    it (a quick condition). With a head schedule (`[head]`) the stage holds its levels
//!    in turn instead, each with a fresh fluid engine at the level's pressure, until each
//!    is steady or at its maximum time ([`super::head`]); the observers see one stage and
//!    are told when each level ends ([`Observer::level_end`]).
//!
//! A step of a coupled stage is one [`CoupledStep`]; a DEM-only step is `output.interval`
//! DEM steps ([`DryStep`]). The loop knows nothing of what the case measures: that is the
//! observers' (`crate::observe`).

use std::time::Instant;

use serde_json::{json, Map, Value};

use super::checkpoint::{self, Checkpoint, Invocation, StagePosition};
use super::engines::CfdFactory;
use super::error::RunError;
use super::head::{HeadSchedule, LevelState};
use super::loads::StageLoads;
use super::progress::Progress;
use super::step::{CoupledStep, DryStep};
use crate::backends::placement::{Placement, Schedule};
use crate::backends::{CfdBackend, DemBackend};
use crate::case::coupled::AtMaxTime;
use crate::case::dem::Derived;
use crate::case::observe::StageName;
use crate::case::LoadedCase;
use crate::observe::{self, FluidView, Observer, RunInfo, StageInfo, StepView, Verdict};
use crate::output::run_dir::Reuse;
use crate::output::summary::Backends;
use crate::output::{RunDir, Summary};

/// Checkpoints and resume of a run.
#[derive(Debug, Default)]
pub struct RunOptions {
    /// Write checkpoints (engines that can): how the run was started, for `yadefoam
    /// resume`, and the cadence. A checkpoint is always written on SIGINT/SIGTERM.
    pub checkpoints: Option<Invocation>,
    /// Continue from this checkpoint (read by [`checkpoint::read`] and checked against the
    /// case); the run folder's files are rewound to it first.
    pub resume: Option<Checkpoint>,
    /// How the engines wait for one another instead of the case's `run.lock_step` (a
    /// parallel fluid solver's ranks take the cores the `spin` policy gives to pollers).
    pub lock_step: Option<crate::case::coupled::LockStep>,
}

/// Run `case` on `dem` (with the fluid engines of `cfds` for a coupled case) into `out`.
/// Returns the final summary (also written to `summary.json`).
pub fn run_case(
    case: &LoadedCase,
    dem: &mut dyn DemBackend,
    cfds: Option<&mut dyn CfdFactory>,
    out: &RunDir,
) -> Result<Summary, RunError> {
    run_case_with(case, dem, cfds, out, RunOptions::default())
}

/// [`run_case`] with checkpoints, or resumed from one.
pub fn run_case_with(
    case: &LoadedCase,
    dem: &mut dyn DemBackend,
    cfds: Option<&mut dyn CfdFactory>,
    out: &RunDir,
    options: RunOptions,
) -> Result<Summary, RunError> {
    let start = Instant::now();
    let setup = &case.dem;
    let parameters = serde_json::to_string(&case.case).unwrap_or_default();
    if let Some(cp) = &options.resume {
        if cp.parameters != parameters {
            let was: Value = serde_json::from_str(&cp.parameters).unwrap_or(Value::Null);
            let now: Value = serde_json::from_str(&parameters).unwrap_or(Value::Null);
            return Err(checkpoint::CheckpointError::OtherCase {
                path: out.file(checkpoint::FILE).display().to_string(),
                why: checkpoint::first_difference(&was, &now, "")
                    .unwrap_or_else(|| "its parameters differ".into()),
            }
            .into());
        }
        dem.restore_state(&cp.dem)?;
        checkpoint::rewind_files(&out.path, &cp.files)?;
    }
    let wall_before = options.resume.as_ref().map_or(0.0, |cp| cp.wall_time_s);
    if case.coupled.is_some() != cfds.is_some() {
        return Err(RunError::Setup(if cfds.is_some() {
            format!(
                "`{}` has no [fluid]: it runs without a fluid engine",
                case.case.name
            )
        } else {
            format!(
                "`{}` is a coupled case: it needs a fluid engine",
                case.case.name
            )
        }));
    }
    let mut summary = Summary {
        case: case.case.name.clone(),
        status: "running".into(),
        backends: Backends {
            dem: dem.name().into(),
            cfd: cfds.as_ref().map_or("none", |c| c.name()).into(),
        },
        parameters: serde_json::to_value(&case.case).unwrap_or(Value::Null),
        derived: {
            let mut d = serde_json::to_value(Derived::of(setup)).unwrap_or(Value::Null);
            if let (Some(l), Value::Object(m)) = (&case.limits, &mut d) {
                m.insert(
                    "coupled".into(),
                    serde_json::to_value(l).unwrap_or(Value::Null),
                );
            }
            d
        },
        results: Value::Null,
        wall_time_s: 0.0,
        dem_steps: 0,
        fluid_steps: 0,
        particles: setup.particles.len(),
        error: None,
    };
    summary.write(&out.file("summary.json"))?;
    let info = RunInfo::new(case);
    let checkpoints = options
        .checkpoints
        .filter(|_| dem.can_checkpoint())
        .map(|invocation| Checkpointing {
            clock: checkpoint::Clock::new(invocation.cadence, dem.time()),
            invocation,
            parameters,
            wall_before,
            start,
        });
    // A run that checkpoints lets the step under way finish on SIGINT/SIGTERM.
    crate::signals::finish_step_on_first_signal(checkpoints.is_some());
    let (results, fluid_steps) = match &options.resume {
        Some(cp) => (cp.results.clone(), cp.fluid_steps),
        None => (Map::new(), 0),
    };
    let mut sim = Simulation {
        case,
        info: &info,
        dem,
        cfds,
        observers: observe::build_all(&info, out),
        observer_names: case.observers.keys().cloned().collect(),
        out,
        checkpoints,
        resume: options.resume,
        run_t0: 0.0,
        results,
        fluid_steps,
        step: None,
        placed: None,
        schedule: options
            .lock_step
            .map(|l| Schedule::resolve(l, case.case.run.spin_wait)),
        progress: Progress::new(
            case.settle.as_ref().map_or(0.0, |s| s.max_time)
                + case
                    .coupled
                    .as_ref()
                    .and_then(|c| c.head.as_ref())
                    .map_or(case.case.run.duration, |h| {
                        h.max_time * h.pressures.len() as f64
                    }),
            &case.case.name,
        ),
    };
    let outcome = sim.run();
    sim.progress.finish();
    summary.dem_steps = sim.dem.steps_done();
    summary.fluid_steps = sim.fluid_steps;
    summary.wall_time_s = wall_before + start.elapsed().as_secs_f64();
    summary.results = Value::Object(std::mem::take(&mut sim.results));
    drop(sim);
    match outcome {
        Ok(()) => {
            summary.status = "completed".into();
            summary.write(&out.file("summary.json"))?;
            // A completed run has nothing to resume.
            for f in [checkpoint::FILE, checkpoint::TMP_FILE] {
                match std::fs::remove_file(out.file(f)) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
                    _ => {}
                }
            }
            Ok(summary)
        }
        Err(e) => {
            summary.status = match e {
                RunError::Interrupted { .. } => "interrupted",
                _ => "failed",
            }
            .into();
            summary.error = Some(e.to_string());
            summary.write(&out.file("summary.json"))?;
            Err(e)
        }
    }
}

/// Checkpoints of a run being written.
struct Checkpointing {
    invocation: Invocation,
    clock: checkpoint::Clock,
    /// `case.case` as JSON (the checkpoint's `parameters`).
    parameters: String,
    /// Wall time of the run before this process [s].
    wall_before: f64,
    start: Instant,
}

/// The state of a run between its stages (scratch and bookkeeping; the evolving physical
/// state is the engines').
struct Simulation<'a, 'f> {
    case: &'a LoadedCase,
    info: &'a RunInfo<'a>,
    dem: &'a mut dyn DemBackend,
    cfds: Option<&'a mut (dyn CfdFactory + 'f)>,
    observers: Vec<Box<dyn Observer>>,
    /// The observers' names (`[observe.<name>]`), in the order of `observers`.
    observer_names: Vec<String>,
    out: &'a RunDir,
    checkpoints: Option<Checkpointing>,
    /// The checkpoint being resumed, until its stage starts.
    resume: Option<Checkpoint>,
    /// DEM time at the start of the run stage [s].
    run_t0: f64,
    results: Map<String, Value>,
    fluid_steps: u64,
    /// The coupled step (built with the first fluid engine).
    step: Option<CoupledStep>,
    placed: Option<Placement>,
    schedule: Option<Schedule>,
    progress: Progress,
}

/// How a stage ends.
enum StageEnd {
    /// The stage's own criterion (duration, or settled at this time).
    Done(f64),
    /// An observer stopped it.
    Stopped,
    /// Settling reached its maximum time unsettled.
    NotSettled,
    /// Settling reached its maximum time unsettled, and the case goes on
    /// (`settle.at_max_time = "continue"`).
    Unsettled(f64),
}

impl Simulation<'_, '_> {
    fn run(&mut self) -> Result<(), RunError> {
        let resuming_run = self
            .resume
            .as_ref()
            .is_some_and(|cp| cp.position.stage == StageName::Run);
        if let Some(settle) = self.case.settle.clone().filter(|_| !resuming_run) {
            let end = self.stage(StageName::Settle, settle.max_time)?;
            let ratio = self.dem.stats().ratio();
            let fluid_ratio = self.step.as_ref().map_or(0.0, |s| s.fluid_force_ratio());
            let (time, converged) = match end {
                StageEnd::Done(time) => (time, true),
                StageEnd::Unsettled(time) => (time, false),
                _ => {
                    return Err(RunError::NotSettled {
                        ratio,
                        tolerance: settle.tolerance,
                        fluid_ratio,
                        fluid_tolerance: settle.fluid_force_tolerance,
                        max_time: settle.max_time,
                        max_time_derived: settle.max_time_derived,
                        settling_time_s: settle.settling_time_s,
                        kinetic_energy: self.dem.stats().kinetic_energy,
                    })
                }
            };
            let top = top_particle(self.dem, self.info.vertical);
            let top_z = self.dem.positions()[top][self.info.vertical];
            self.results.insert(
                "settling".into(),
                json!({
                    "time_s": time,
                    "converged": converged,
                    "ratio": ratio,
                    "fluid_force_ratio": fluid_ratio,
                    "max_time_s": settle.max_time,
                    "settling_time_s": settle.settling_time_s,
                    "top_z_m": top_z,
                    "settlement_from_initial_m":
                        self.case.dem.particles[top].position[self.info.vertical] - top_z,
                }),
            );
            if let Some(step) = &self.step {
                self.results.insert(
                    "mean_porosity".into(),
                    json!(step.exchange().mean_porosity_of_occupied_cells()),
                );
            }
        }
        self.stage(StageName::Run, self.case.case.run.duration)?;
        self.results.insert(
            "loading_time_s".into(),
            json!(self.dem.time() - self.run_t0),
        );
        if let Some(step) = &self.step {
            self.results.insert("dt_fluid_s".into(), json!(step.dt()));
            self.results.insert("ndf".into(), json!(step.ndf()));
        }
        Ok(())
    }

    /// The loads of `stage` on the particles.
    fn loads(&self, stage: StageName, top: usize) -> StageLoads {
        match (stage, &self.case.coupled) {
            (StageName::Run, Some(cc)) => match cc.surcharge_force() {
                Some(f) => StageLoads::surcharge(top, self.info.down(), f),
                None => StageLoads::none(),
            },
            _ => StageLoads::none(),
        }
    }

    /// Run one stage of at most `end` simulated seconds.
    fn stage(&mut self, stage: StageName, end: f64) -> Result<StageEnd, RunError> {
        // A resumed run continues its checkpoint's stage (the stages before it are done).
        let resume = self.resume.take();
        if let Some(cp) = &resume {
            debug_assert_eq!(cp.position.stage, stage);
        }
        let pos = resume.as_ref().map(|cp| &cp.position);
        let mut schedule = match (stage, &self.case.coupled) {
            (StageName::Run, Some(cc)) if self.cfds.is_some() => {
                cc.head.as_ref().map(HeadSchedule::new)
            }
            _ => None,
        };
        if let (Some(s), Some(p)) = (schedule.as_mut(), pos.and_then(|p| p.schedule.as_ref())) {
            s.restore(p).map_err(RunError::Setup)?;
        }
        let end = schedule.as_ref().map_or(end, |s| s.max_duration());
        let engine_end = schedule.as_ref().map_or(end, |s| s.level_max_time());
        let mut cfd = match self.cfds.as_mut() {
            Some(f) => Some(f.start(stage, schedule.as_ref().map(|s| s.level()), engine_end)?),
            None => None,
        };
        if let Some(c) = cfd.as_mut() {
            self.place(c.as_ref());
            let step = self.step.get_or_insert_with(|| {
                CoupledStep::new(
                    self.case.coupled.as_ref().expect("coupled"),
                    c.as_ref(),
                    &self.case.dem,
                )
            });
            match resume.as_ref() {
                Some(cp) => {
                    let (Some(fluid), Some(saved)) = (&cp.position.cfd, &cp.step) else {
                        return Err(RunError::Setup(
                            "the checkpoint of this coupled stage holds no fluid state".into(),
                        ));
                    };
                    c.restore_state(fluid)?;
                    step.restore(saved.clone()).map_err(RunError::Setup)?;
                }
                None => step.begin_stage(self.dem),
            }
        }
        let vertical = self.info.vertical;
        let chunk = self.case.case.output.interval;
        let mut info = match pos {
            Some(p) => StageInfo {
                stage,
                top_particle: p.top_particle,
                top_z0: p.top_z0,
                t0: p.t0,
                step_dt: p.step_dt,
                level: schedule.as_ref().map(|s| s.level()),
                level_t0: p.level_t0,
                resumed: true,
            },
            None => {
                let top = top_particle(self.dem, vertical);
                StageInfo {
                    stage,
                    top_particle: top,
                    top_z0: self.dem.positions()[top][vertical],
                    t0: self.dem.time(),
                    step_dt: match &self.step {
                        Some(s) if cfd.is_some() => s.dt(),
                        _ => chunk as f64 * self.case.dem.dt,
                    },
                    level: schedule.as_ref().map(|s| s.level()),
                    level_t0: 0.0,
                    resumed: false,
                }
            }
        };
        if stage == StageName::Run {
            self.run_t0 = info.t0;
            // `run.remove_walls` opens the gates (a resumed stage has them removed in its
            // checkpointed state already).
            if resume.is_none() {
                for name in &self.case.case.run.remove_walls {
                    let k = self
                        .case
                        .dem
                        .walls
                        .iter()
                        .position(|w| w.name.as_deref() == Some(name))
                        .expect("run.remove_walls names are checked when the case loads");
                    self.dem.set_wall_enabled(k, false)?;
                }
            }
        }
        let top = info.top_particle;
        let mut levels: Vec<Value> = pos.map_or_else(Vec::new, |p| p.levels.clone());
        let loads = self.loads(stage, top);
        let mut dry = DryStep::new(self.case.dem.particles.len(), chunk);
        let watching: Vec<usize> = (0..self.observers.len())
            .filter(|&i| self.observers[i].stage() == stage)
            .collect();
        let fluid = cfd.is_some();
        let (mut n, mut dem_steps_done) = pos.map_or((0, 0), |p| (p.n, p.dem_steps_done));
        {
            let t = pos.map_or(0.0, |_| self.dem.time() - info.t0);
            let view = make_view(
                self.info,
                &info,
                &*self.dem,
                self.step.as_ref().filter(|_| fluid),
                n,
                t,
            );
            for &i in &watching {
                self.observers[i].start(&view)?;
            }
            if let Some(cp) = &resume {
                for &i in &watching {
                    let name = &self.observer_names[i];
                    let state = cp
                        .position
                        .observers
                        .iter()
                        .find(|(k, _)| k == name)
                        .map(|(_, s)| s.as_slice())
                        .ok_or_else(|| {
                            RunError::Setup(format!(
                                "the checkpoint holds no state of observer `{name}`"
                            ))
                        })?;
                    self.observers[i].restore(&view, state)?;
                }
                checkpoint::verify_files(&self.out.path, &cp.files)?;
            }
            info.resumed = false;
        }
        let settle = self
            .case
            .settle
            .clone()
            .filter(|_| stage == StageName::Settle);
        let progress_base = match stage {
            StageName::Settle => 0.0,
            StageName::Run => self.case.settle.as_ref().map_or(0.0, |s| {
                self.results
                    .get("settling")
                    .and_then(|v| v["time_s"].as_f64())
                    .unwrap_or(0.0)
                    .min(s.max_time)
            }),
        };
        // DEM-only stages advance a whole number of DEM steps.
        let total_dem_steps = (end / self.case.dem.dt).round() as u64;
        let end_state = loop {
            let t = self.dem.time() - info.t0;
            // Between two steps: the checkpoint and interrupt point (every row of the last
            // step written, every verdict acted on).
            // Taken while the last checkpoint is written (an external engine is asked for its
            // state), put back before the run ends.
            let signal = crate::signals::take();
            let mut written = false;
            if self
                .checkpoints
                .as_ref()
                .is_some_and(|c| signal.is_some() || c.clock.due(self.dem.time()))
            {
                let mut checkpoint = || -> Result<(), RunError> {
                    let position = StagePosition {
                        stage,
                        n,
                        dem_steps_done,
                        top_particle: info.top_particle,
                        top_z0: info.top_z0,
                        t0: info.t0,
                        step_dt: info.step_dt,
                        level_t0: info.level_t0,
                        levels: levels.clone(),
                        schedule: schedule.as_ref().map(|s| s.position()),
                        cfd: match cfd.as_mut() {
                            Some(c) => Some(c.save_state()?),
                            None => None,
                        },
                        observers: watching
                            .iter()
                            .map(|&i| {
                                Ok((self.observer_names[i].clone(), self.observers[i].save()?))
                            })
                            .collect::<Result<_, RunError>>()?,
                    };
                    self.write_checkpoint(position)
                };
                let outcome = checkpoint();
                if let Some(s) = signal {
                    crate::signals::raise(s);
                }
                outcome?;
                written = true;
            }
            if let Some(signal) = signal {
                crate::signals::raise(signal);
                // The engines stop in the caller.
                return Err(RunError::Interrupted {
                    signal,
                    stage,
                    time: t,
                    checkpoint: written,
                });
            }
            if settle.is_none() && schedule.is_none() {
                let done = match &cfd {
                    Some(_) => t >= end - 1e-12 * end,
                    None => dem_steps_done >= total_dem_steps,
                };
                if done {
                    break StageEnd::Done(t);
                }
            }
            match (cfd.as_mut(), self.step.as_mut()) {
                (Some(c), Some(step)) => {
                    // A fluid engine counts time from its start (the level's, with a head
                    // schedule).
                    step.step(self.dem, c.as_mut(), t - info.level_t0, &loads)
                        .map_err(|e| e.in_stage(stage, t + step.dt()).or_interrupted(stage, t))?;
                    self.fluid_steps += 1;
                }
                _ => {
                    let k = match &settle {
                        Some(_) => dry.chunk(),
                        None => dry.chunk().min(total_dem_steps - dem_steps_done),
                    };
                    dry.step(self.dem, k, t, &loads)
                        .map_err(|e| e.or_interrupted(stage, t))?;
                    dem_steps_done += k;
                }
            }
            n += 1;
            let t = self.dem.time() - info.t0;
            let mut stop = None;
            {
                let view = make_view(
                    self.info,
                    &info,
                    &*self.dem,
                    self.step.as_ref().filter(|_| fluid),
                    n,
                    t,
                );
                for &i in &watching {
                    if let Verdict::Stop(why) = self.observers[i].observe(&view)? {
                        stop.get_or_insert(why);
                    }
                }
            }
            self.progress
                .set_fluid(progress_base + t, self.fluid_steps.max(n));
            if let Some(s) = &settle {
                let fluid_ratio = self.step.as_ref().map_or(0.0, |s| s.fluid_force_ratio());
                if t >= s.min_time
                    && self.dem.stats().ratio() < s.tolerance
                    && fluid_ratio < s.fluid_force_tolerance
                {
                    break StageEnd::Done(t);
                }
                if t >= s.max_time {
                    break match s.at_max_time {
                        AtMaxTime::Fail => StageEnd::NotSettled,
                        AtMaxTime::Continue => StageEnd::Unsettled(t),
                    };
                }
            }
            if stop.is_some() {
                break StageEnd::Stopped;
            }
            let (Some(sched), Some(cc)) = (schedule.as_mut(), self.case.coupled.as_ref()) else {
                continue;
            };
            let Some(fv) = self.step.as_ref().map(|s| fluid_view(s)) else {
                continue;
            };
            let LevelState::Ended { steady } =
                sched.observe(cc, &fv, self.dem.velocities(), self.dem.radii(), t)
            else {
                continue;
            };
            let level = sched.level();
            {
                let view = make_view(self.info, &info, &*self.dem, self.step.as_ref(), n, t);
                for &i in &watching {
                    self.observers[i].level_end(&view, level, steady)?;
                }
            }
            levels.push(json!({
                "level": level.index,
                "p_upstream_pa": level.pressure,
                "time_s": t - info.level_t0,
                "steady": steady,
            }));
            let Some(next) = sched.advance(t) else {
                break StageEnd::Done(t);
            };
            if let Some(mut c) = cfd.take() {
                c.finish()?;
            }
            let f = self.cfds.as_mut().expect("a schedule has a fluid engine");
            let c = f.start(stage, Some(next), sched.level_max_time())?;
            self.place(c.as_ref());
            if let Some(step) = self.step.as_mut() {
                step.begin_stage(self.dem);
            }
            cfd = Some(c);
            info.level = Some(next);
            info.level_t0 = t;
        };
        if let (StageEnd::Stopped, Some(s)) = (&end_state, schedule.as_ref()) {
            // The level an observer stopped (the sand lifted): listed, not steady.
            let level = s.level();
            levels.push(json!({
                "level": level.index,
                "p_upstream_pa": level.pressure,
                "time_s": self.dem.time() - info.t0 - info.level_t0,
                "steady": false,
                "stopped": true,
            }));
        }
        if !levels.is_empty() {
            self.results
                .insert("head_schedule".into(), Value::Array(levels));
        }
        if !matches!(end_state, StageEnd::NotSettled) {
            let t = self.dem.time() - info.t0;
            let view = make_view(
                self.info,
                &info,
                &*self.dem,
                self.step.as_ref().filter(|_| fluid),
                n,
                t,
            );
            let mut results = Map::new();
            for &i in &watching {
                self.observers[i].finish(&view, &mut results)?;
            }
            self.results.extend(results);
        }
        if let Some(mut c) = cfd.take() {
            c.finish()?;
        }
        Ok(end_state)
    }

    /// Write a checkpoint at `position` of the current stage.
    fn write_checkpoint(&mut self, position: StagePosition) -> Result<(), RunError> {
        let Some(ck) = self.checkpoints.as_mut() else {
            return Ok(());
        };
        let cp = Checkpoint {
            program: checkpoint::program(),
            parameters: ck.parameters.clone(),
            invocation: ck.invocation.clone(),
            wall_time_s: ck.wall_before + ck.start.elapsed().as_secs_f64(),
            dem_time_s: self.dem.time(),
            results: self.results.clone(),
            fluid_steps: self.fluid_steps,
            position,
            dem: self.dem.save_state()?,
            step: self.step.as_ref().map(|s| s.save()),
            files: checkpoint::record_files(&self.out.path)?,
        };
        checkpoint::write(&self.out.path, &cp)?;
        ck.clock.written(self.dem.time());
        Ok(())
    }

    /// Puts the external processes of the engines on their cores per the run's waiting
    /// policy (placing the calling thread too at the first stage); the placement lasts the
    /// run.
    fn place(&mut self, cfd: &dyn CfdBackend) {
        let schedule = *self
            .schedule
            .get_or_insert_with(|| Schedule::of_run(&self.case.case.run));
        match &mut self.placed {
            Some(p) => {
                self.dem
                    .processes()
                    .into_iter()
                    .for_each(|pid| p.add_dem(pid));
                cfd.processes().into_iter().for_each(|pid| p.add_cfd(pid));
            }
            None => {
                let plan = schedule.plan(
                    !self.dem.processes().is_empty(),
                    !cfd.processes().is_empty(),
                );
                self.placed = Placement::place(&schedule, &self.dem.processes(), &cfd.processes());
                self.results.insert(
                    "lock_step".into(),
                    json!({
                        "policy": schedule.lock_step,
                        "spin_wait_s": schedule.spin_wait.as_secs_f64(),
                        "polling_s": json!({
                            "dem": plan.dem.as_secs_f64(),
                            "cfd": plan.cfd.as_secs_f64(),
                            "orchestrator": plan.driver.as_secs_f64(),
                        }),
                        "cpus": self.placed.as_ref().map(|p: &Placement| json!({
                            "dem": p.dem_cpu, "cfd": p.cfd_cpu, "orchestrator": p.orchestrator_cpu
                        })),
                    }),
                );
            }
        }
    }
}

/// The view of the current state for the observers (`step`: the coupled step, when the
/// stage has a fluid).
fn make_view<'v>(
    run: &'v RunInfo<'v>,
    stage: &'v StageInfo,
    dem: &'v dyn DemBackend,
    step: Option<&'v CoupledStep>,
    n: u64,
    t: f64,
) -> StepView<'v> {
    StepView {
        run,
        stage,
        step: n,
        t,
        dem,
        fluid: step.map(fluid_view),
    }
}

/// The fluid fields of the coupled step `s`.
fn fluid_view(s: &CoupledStep) -> FluidView<'_> {
    let ex = s.exchange();
    let info = s.info();
    FluidView {
        grid: ex.grid(),
        porosity: ex.porosity(),
        velocity: ex.velocity(),
        pressure: ex.pressure(),
        ksl: ex.ksl(),
        particle_forces: s.forces(),
        continuity_error: info.continuity_error,
        max_courant: info.max_courant,
    }
}

/// Index of the particle highest along `vertical` (the last of equals).
pub fn top_particle(dem: &dyn DemBackend, vertical: usize) -> usize {
    dem.positions()
        .iter()
        .enumerate()
        .max_by(|a, b| a.1[vertical].total_cmp(&b.1[vertical]))
        .map(|(i, _)| i)
        .unwrap_or(0)
}

/// Run `case` with the native DEM (and the native fluid solver, for a coupled case) into
/// the run folder `dir`.
pub fn run_native(case: &LoadedCase, dir: &std::path::Path) -> Result<Summary, RunError> {
    let run = RunDir::create(Some(dir), &case.case.name, Reuse::Replace)
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let mut dem = crate::dem::NativeDem::new(case.dem.clone());
    match &case.coupled {
        Some(cc) => {
            let mut cfds = super::engines::NativeCfdFactory { case: cc };
            run_case(case, &mut dem, Some(&mut cfds), &run)
        }
        None => run_case(case, &mut dem, None, &run),
    }
}
