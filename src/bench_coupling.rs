//! `yadefoam bench coupling`: what the lock-step coupling costs on top of its engines, on the
//! 1D upward-seepage column (`reference/upward_seepage`, loading stage: inlet u* on, NDF
//! from the case, 1).
//!
//! Parts, each timed with a monotonic clock over N fluid steps (process start-up, blockMesh
//! and the first MESH/READY frames are outside the timed interval and reported apart), the
//! whole set [`REPEATS`] times ([`NATIVE_REPEATS`] for native/native) with fresh engines;
//! every figure is the fastest sample. Every part runs under the case's waiting policy
//! (`run.lock_step`, `run.spin_wait`; `backends::placement`), reported with the CPUs used;
//! `--set run.lock_step=one_core` or `free` times the others.
//!
//! * **coupled**: the loading-stage loop body of `orchestrator::coupled` (particles → cells
//!   with [`Exchange`], one fluid step, fluid → particle forces, NDF DEM steps with those
//!   forces held, the finite-state check, nᵒ ← n, contact statistics), without its CSV rows
//!   and progress bar. It
//!   starts from the case's initial column with a fluid at rest and the loading-stage
//!   boundary conditions; the settling stage is not run (its steps cost the same).
//! * **DEM alone**: the same N·NDF DEM steps with fixed external forces, (i) in the same
//!   chunking, N calls of `advance(NDF)`, and (ii) as one `advance(N·NDF)`, on the *same*
//!   engine instance as the coupled part: the N steps are split into [`BLOCKS`] blocks, and
//!   each coupled block is followed by the DEM alone from where it stopped, with the forces
//!   of the block's last coupled step held (the next coupled block restarts the fluid's
//!   porosity history from there). A YADE worker's cost per step differs by up to ~20 %
//!   between two starts, more than the overhead being measured, so coupled and alone must
//!   share the instance (and the machine's load).
//! * **CFD alone**: the fluid solver doing N steps of the same Δt from rest with fixed fields
//!   n = nᵒ, Ksl, Ū_p of the first coupled step, so that it runs the same start-up transient
//!   (inlet switched on) as the coupled loop. OpenFOAM: a file-based `porousIcoFoam` run
//!   from controlDict (no FIFO), timed as wall(N steps) − wall(0 steps) of the process, so
//!   that start-up and mesh reading cancel; native: N calls of `step`.
//!
//! overhead = coupled / (DEM alone, same chunking + CFD alone) − 1, for YADE/OpenFOAM and for
//! native/native; `overhead_vs_single_advance` uses the one-call DEM time instead, so it
//! also counts the per-step round trips to the DEM engine.
//!
//! To time another case or engine pair, implement [`Engines`] and call [`run_pair`].

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::backends::native_cfd::NativeCfd;
use crate::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use crate::backends::openfoam::{prepare_case, OpenFoamBackend, OpenFoamPrograms};
use crate::backends::placement::{LockStep, Placement, Plan, Schedule};
use crate::backends::yade::{YadeDem, YadeOptions};
use crate::backends::{CfdBackend, DemBackend, FluidInput};
use crate::case::{CoupledCase, LoadedCase};
use crate::dem::NativeDem;
use crate::orchestrator::exchange::Exchange;
use crate::orchestrator::loads::StageLoads;
use crate::orchestrator::step::CoupledStep;

/// Repetitions of every part of the YADE/OpenFOAM pair; each figure is the fastest (least
/// disturbed by other load on the machine), all samples are reported.
pub const REPEATS: usize = 3;

/// Repetitions of the native pair (its parts take milliseconds, so one scheduler hiccup
/// would dominate a single sample).
pub const NATIVE_REPEATS: usize = 15;

/// Timing of one part.
#[derive(Debug, Clone, Serialize)]
pub struct PartTiming {
    /// Wall time of the timed interval [s], the minimum over the samples.
    pub wall_time_s: f64,
    /// Wall time of every repetition [s].
    pub samples_s: Vec<f64>,
    /// Fluid steps (N) covered.
    pub fluid_steps: u64,
    /// DEM steps covered (N·NDF, 0 for the fluid alone).
    pub dem_steps: u64,
    /// wall_time_s / N [ms].
    pub per_fluid_step_ms: f64,
    /// Untimed start-up (engine start, mesh, first frames) [s], where measured.
    pub startup_s: Option<f64>,
}

impl PartTiming {
    fn new(wall: f64, fluid_steps: u64, dem_steps: u64, startup: Option<f64>) -> Self {
        PartTiming {
            wall_time_s: wall,
            samples_s: vec![wall],
            fluid_steps,
            dem_steps,
            per_fluid_step_ms: 1e3 * wall / fluid_steps.max(1) as f64,
            startup_s: startup,
        }
    }

    /// Adds the samples of `other` (same part, another repetition); keeps the minimum.
    fn merge(&mut self, other: &PartTiming) {
        self.samples_s.extend_from_slice(&other.samples_s);
        if other.wall_time_s < self.wall_time_s {
            self.wall_time_s = other.wall_time_s;
            self.startup_s = other.startup_s;
        }
        self.per_fluid_step_ms = 1e3 * self.wall_time_s / self.fluid_steps.max(1) as f64;
    }
}

/// The parts of one engine pair.
#[derive(Debug, Clone, Serialize)]
pub struct PairTiming {
    pub dem: String,
    pub cfd: String,
    /// The waiting policy of every part (the case's `run.lock_step`, resolved on this
    /// machine) and its poll time [s].
    pub lock_step: LockStep,
    pub spin_wait_s: f64,
    /// Who polled in the coupled part (`backends::placement::Plan`).
    pub plan: Plan,
    /// CPUs of the DEM engine, the fluid engine and the timing thread in the coupled part
    /// (`None`: not placed, e.g. two in-process engines).
    pub cpus: Option<[usize; 3]>,
    pub coupled: PartTiming,
    /// DEM alone, N calls of advance(NDF).
    pub dem_alone: PartTiming,
    /// DEM alone, one call of advance(N·NDF).
    pub dem_alone_single_advance: PartTiming,
    pub cfd_alone: PartTiming,
    /// Diagnostics: the fluid alone stepped through its backend as in the coupled loop (for
    /// OpenFOAM the FIFO frames), fixed fields.
    pub cfd_alone_through_backend: PartTiming,
    /// Diagnostics: the exchange alone (bin, forces, roll) on the last coupled state.
    pub exchange_alone: PartTiming,
    /// coupled / (dem_alone + cfd_alone) − 1.
    pub overhead: f64,
    /// coupled / (dem_alone_single_advance + cfd_alone) − 1.
    pub overhead_vs_single_advance: f64,
}

/// An engine pair that could not be timed.
#[derive(Debug, Clone, Serialize)]
pub struct Unavailable {
    pub dem: String,
    pub cfd: String,
    /// Why (engine missing, or the error that stopped it).
    pub not_timed: String,
}

/// Timings of a pair, or why there are none.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum PairOutcome {
    Timed(Box<PairTiming>),
    NotTimed(Unavailable),
}

/// Result of `yadefoam bench coupling`.
#[derive(Debug, Clone, Serialize)]
pub struct CouplingBench {
    pub case: String,
    pub particles: usize,
    pub cells: usize,
    pub ndf: u64,
    pub dem_dt_s: f64,
    pub fluid_steps: u64,
    /// YADE/OpenFOAM, or why it did not run.
    pub yade_openfoam: PairOutcome,
    pub native_native: PairTiming,
    /// Diagnostics: YADE with the native fluid solver, and the native DEM with OpenFOAM
    /// (which engine's neighbour makes the coupled loop slower than its parts).
    pub mixed: Vec<PairOutcome>,
    /// What each figure covers.
    pub method: Vec<String>,
}

/// Engines of one pair, started on demand.
pub trait Engines {
    fn dem_name(&self) -> &'static str;
    fn cfd_name(&self) -> &'static str;
    /// A fresh DEM engine from the case's initial state; `label` names its work folder,
    /// `plan` says who polls.
    fn dem(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn DemBackend>>;
    /// A fresh fluid engine (loading stage, fluid at rest) for coupled stepping.
    fn cfd(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn CfdBackend>>;
    /// Time `steps` fluid steps of the fluid alone, from rest, with the fixed fields of
    /// `ex` (n = nᵒ, Ksl, Ū_p): (wall of the steps [s], untimed start-up [s]).
    /// `placement` applies to the fluid engine's process, as in the coupled loop.
    fn cfd_alone(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
        schedule: &Schedule,
    ) -> Result<(f64, Option<f64>)>;

    /// Like [`Engines::cfd_alone`], stepping the engine of [`Engines::cfd`].
    fn cfd_alone_through_backend(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
        schedule: &Schedule,
    ) -> Result<(f64, Option<f64>)> {
        let t = Instant::now();
        let mut cfd = self.cfd("cfd-alone-backend", &schedule.plan(false, true))?;
        let startup = t.elapsed().as_secs_f64();
        let _placed = Placement::place(schedule, &[], &cfd.processes());
        let wall = fixed_field_steps(cfd.as_mut(), ex, steps, dt)?;
        cfd.finish()?;
        Ok((wall, Some(startup)))
    }
}

/// `steps` fluid steps with the fixed fields of `ex` (n = nᵒ); wall time [s].
fn fixed_field_steps(cfd: &mut dyn CfdBackend, ex: &Exchange, steps: u64, dt: f64) -> Result<f64> {
    let start = Instant::now();
    for step in 1..=steps {
        let out = cfd.step(&FluidInput {
            step,
            time: step as f64 * dt,
            dt,
            porosity: ex.porosity(),
            porosity_old: ex.porosity(),
            ksl: ex.ksl(),
            particle_velocity: ex.particle_velocity(),
        })?;
        std::hint::black_box(out);
    }
    Ok(start.elapsed().as_secs_f64())
}

/// The loading stage's coupled step ([`CoupledStep`], the one the runs use), run in blocks
/// of fluid steps that continue one another, with the stage's loads and the series' read
/// of the contact statistics.
struct CoupledLoop {
    step: CoupledStep,
    loads: StageLoads,
    t0: f64,
}

impl CoupledLoop {
    fn new(case: &LoadedCase, dem: &dyn DemBackend, cfd: &dyn CfdBackend) -> Result<Self> {
        let cc = case
            .coupled
            .as_ref()
            .context("the benchmark case is not a coupled case")?;
        let mut step = CoupledStep::new(cc, cfd, &case.dem);
        step.begin_stage(dem);
        let info = crate::observe::RunInfo::new(case);
        let top = crate::orchestrator::run::top_particle(dem, info.vertical);
        let loads = match cc.surcharge_force() {
            Some(f) => StageLoads::surcharge(top, info.down(), f),
            None => StageLoads::none(),
        };
        Ok(CoupledLoop {
            step,
            loads,
            t0: dem.time(),
        })
    }

    /// `steps` more fluid steps; returns their wall time and leaves the last particle
    /// forces in `self.step.forces()`.
    fn block(
        &mut self,
        dem: &mut dyn DemBackend,
        cfd: &mut dyn CfdBackend,
        steps: u64,
    ) -> Result<f64> {
        let start = Instant::now();
        for _ in 0..steps {
            let t = dem.time() - self.t0;
            self.step.step(dem, cfd, t, &self.loads)?;
            std::hint::black_box(dem.stats());
        }
        Ok(start.elapsed().as_secs_f64())
    }

    /// After the DEM moved on its own: the next fluid step starts from the particles'
    /// current porosity (nᵒ = n), so the fluid sees no continuity source from the moves.
    fn resync(&mut self, dem: &dyn DemBackend) {
        self.step.resync(dem);
    }
}

/// Blocks the N timed steps are split into: the coupled loop and the DEM alone alternate
/// on the same engine instances, so that both see the same instance (a YADE worker's cost
/// per step differs by up to ~20 % from one start to the next) and the same machine load.
pub const BLOCKS: u64 = 5;

/// Fluid steps of block `b` of `steps` split into [`BLOCKS`].
fn block_len(steps: u64, b: u64) -> u64 {
    let blocks = BLOCKS.min(steps).max(1);
    if b >= blocks {
        return 0;
    }
    steps / blocks + u64::from(b < steps % blocks)
}

/// Times the coupled loop, the DEM alone (both chunkings) and the fluid alone for one pair,
/// `repeats` times (each time with fresh engines).
pub fn run_pair(
    case: &LoadedCase,
    engines: &mut dyn Engines,
    steps: u64,
    repeats: usize,
) -> Result<PairTiming> {
    let mut best = run_pair_once(case, engines, steps)?;
    for _ in 1..repeats {
        let next = run_pair_once(case, engines, steps)?;
        best.coupled.merge(&next.coupled);
        best.dem_alone.merge(&next.dem_alone);
        best.dem_alone_single_advance
            .merge(&next.dem_alone_single_advance);
        best.cfd_alone.merge(&next.cfd_alone);
        best.cfd_alone_through_backend
            .merge(&next.cfd_alone_through_backend);
        best.exchange_alone.merge(&next.exchange_alone);
    }
    let c = best.coupled.wall_time_s;
    best.overhead = c / (best.dem_alone.wall_time_s + best.cfd_alone.wall_time_s) - 1.0;
    best.overhead_vs_single_advance =
        c / (best.dem_alone_single_advance.wall_time_s + best.cfd_alone.wall_time_s) - 1.0;
    Ok(best)
}

fn run_pair_once(case: &LoadedCase, engines: &mut dyn Engines, steps: u64) -> Result<PairTiming> {
    let cc = case
        .coupled
        .as_ref()
        .context("the benchmark case is not a coupled case")?;
    let ndf = cc.coupling.ndf;
    let dt_f = ndf as f64 * case.dem.dt;
    // Resolved before anything is placed; every part runs under it.
    let schedule = Schedule::of_run(&case.case.run);

    // Coupled, alternating block by block with the DEM alone on the same engine.
    let t = Instant::now();
    let plan = schedule.plan(
        engines.dem_name() != "native",
        engines.cfd_name() != "native",
    );
    let mut dem = engines.dem("coupled-dem", &plan)?;
    let mut cfd = engines.cfd("coupled-cfd", &plan)?;
    let startup = t.elapsed().as_secs_f64();
    let placed = Placement::place(&schedule, &dem.processes(), &cfd.processes());
    let cpus = placed
        .as_ref()
        .map(|p| [p.dem_cpu, p.cfd_cpu, p.orchestrator_cpu]);
    let mut lp = CoupledLoop::new(case, dem.as_ref(), cfd.as_ref())?;
    // The inputs of the first coupled fluid step (initial column, fluid at rest): the fixed
    // fields of the fluid alone, which then runs the same start-up transient from rest.
    let ex0 = lp.step.exchange().clone();
    let (mut coupled_wall, mut chunked_wall, mut single_wall) = (0.0, 0.0, 0.0);
    for b in 0..BLOCKS {
        let k = block_len(steps, b);
        if k == 0 {
            break;
        }
        coupled_wall += lp.block(dem.as_mut(), cfd.as_mut(), k)?;
        // DEM alone: the same k·NDF steps with the last coupled forces held, in the same
        // chunking (k calls of advance(NDF)) and as one call.
        let forces = lp.step.forces().to_vec();
        let start = Instant::now();
        for _ in 0..k {
            dem.advance(ndf, &forces)?;
            std::hint::black_box(dem.stats());
        }
        chunked_wall += start.elapsed().as_secs_f64();
        let start = Instant::now();
        dem.advance(k * ndf, &forces)?;
        single_wall += start.elapsed().as_secs_f64();
        lp.resync(dem.as_ref());
    }
    cfd.finish()?;
    dem.finish()?;
    let coupled = PartTiming::new(coupled_wall, steps, steps * ndf, Some(startup));
    let dem_chunked = PartTiming::new(chunked_wall, steps, steps * ndf, None);
    let dem_single = PartTiming::new(single_wall, steps, steps * ndf, None);
    // The fixed inputs of the exchange alone: the last state.
    let positions = dem.positions().to_vec();
    let velocities = dem.velocities().to_vec();
    let radii = dem.radii().to_vec();
    let mut forces = lp.step.forces().to_vec();
    let mut ex = lp.step.exchange().clone();
    drop(dem);
    drop(cfd);
    drop(placed);

    // Fluid alone.
    let (wall, startup) = engines.cfd_alone(&ex0, steps, dt_f, &schedule)?;
    let cfd_alone = PartTiming::new(wall, steps, 0, startup);
    let (wall, startup) = engines.cfd_alone_through_backend(&ex0, steps, dt_f, &schedule)?;
    let cfd_backend = PartTiming::new(wall, steps, 0, startup);

    // Exchange alone, on the last state.
    let start = Instant::now();
    for _ in 0..steps {
        ex.bin(&positions, &velocities, &radii);
        ex.particle_forces(&positions, &velocities, &radii, &mut forces);
        ex.roll();
    }
    std::hint::black_box(&forces);
    let exchange_alone = PartTiming::new(start.elapsed().as_secs_f64(), steps, 0, None);

    let overhead = coupled.wall_time_s / (dem_chunked.wall_time_s + cfd_alone.wall_time_s) - 1.0;
    let overhead_single =
        coupled.wall_time_s / (dem_single.wall_time_s + cfd_alone.wall_time_s) - 1.0;
    Ok(PairTiming {
        dem: engines.dem_name().into(),
        cfd: engines.cfd_name().into(),
        lock_step: schedule.lock_step,
        spin_wait_s: schedule.spin_wait.as_secs_f64(),
        plan,
        cpus,
        coupled,
        dem_alone: dem_chunked,
        dem_alone_single_advance: dem_single,
        cfd_alone,
        cfd_alone_through_backend: cfd_backend,
        exchange_alone,
        overhead,
        overhead_vs_single_advance: overhead_single,
    })
}

/// The DEM engine of one pair with the fluid engine of another.
pub struct Mixed<'a> {
    pub dem_side: &'a mut dyn Engines,
    pub cfd_side: &'a mut dyn Engines,
}

impl Engines for Mixed<'_> {
    fn dem_name(&self) -> &'static str {
        self.dem_side.dem_name()
    }
    fn cfd_name(&self) -> &'static str {
        self.cfd_side.cfd_name()
    }
    fn dem(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn DemBackend>> {
        self.dem_side.dem(label, plan)
    }
    fn cfd(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn CfdBackend>> {
        self.cfd_side.cfd(label, plan)
    }
    fn cfd_alone(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
        schedule: &Schedule,
    ) -> Result<(f64, Option<f64>)> {
        self.cfd_side.cfd_alone(ex, steps, dt, schedule)
    }
}

/// The native DEM and the native fluid solver.
pub struct NativeEngines<'a> {
    pub case: &'a LoadedCase,
    pub coupled: &'a CoupledCase,
}

impl Engines for NativeEngines<'_> {
    fn dem_name(&self) -> &'static str {
        "native"
    }
    fn cfd_name(&self) -> &'static str {
        "native"
    }
    fn dem(&mut self, _label: &str, _plan: &Plan) -> Result<Box<dyn DemBackend>> {
        Ok(Box::new(NativeDem::new(self.case.dem.clone())))
    }
    fn cfd(&mut self, _label: &str, _plan: &Plan) -> Result<Box<dyn CfdBackend>> {
        let cc = self.coupled;
        Ok(Box::new(NativeCfd::new(
            &cc.fluid,
            &cc.mesh,
            &cc.cfd_for_stage(true),
        )?))
    }
    fn cfd_alone(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
        _schedule: &Schedule,
    ) -> Result<(f64, Option<f64>)> {
        let mut cfd = self.cfd("cfd-alone", &Plan::default())?;
        Ok((fixed_field_steps(cfd.as_mut(), ex, steps, dt)?, None))
    }
}

/// YADE and porousIcoFoam, each engine in its own folder under `dir`.
pub struct ExternalEngines<'a> {
    pub case: &'a LoadedCase,
    pub coupled: &'a CoupledCase,
    pub programs: OpenFoamPrograms,
    pub dir: &'a Path,
    pub steps: u64,
}

impl ExternalEngines<'_> {
    /// The loading-stage OpenFOAM case; one time folder at the end of N steps.
    fn foam_case(&self, dt: f64, end_time: f64, initial: FoamInitial) -> Result<FoamCase> {
        let cc = self.coupled;
        Ok(FoamCase::from_sections(
            &cc.fluid,
            &cc.mesh,
            &cc.cfd_for_stage(true),
            dt,
            end_time,
            WriteControl::TimeStep(self.steps.max(1)),
            initial,
        )?)
    }

    /// Wall time of a file-based `porousIcoFoam` run in `case_dir`.
    fn solver_wall(&self, case_dir: &Path, schedule: &Schedule) -> Result<f64> {
        solver_wall(&self.programs, case_dir, schedule)
    }
}

/// Wall time [s] of a file-based `porousIcoFoam` run (from its controlDict, no FIFO) in the
/// prepared case `case_dir`, its log in `log.porousIcoFoam` there.
pub fn solver_wall(
    programs: &OpenFoamPrograms,
    case_dir: &Path,
    schedule: &Schedule,
) -> Result<f64> {
    solver_wall_of(programs, Command::new(&programs.solver), case_dir, schedule)
}

/// [`solver_wall`] of the solver started by `command` (`openfoam::solver_command`: on
/// several MPI ranks, `mpirun` over it).
pub fn solver_wall_of(
    programs: &OpenFoamPrograms,
    mut command: Command,
    case_dir: &Path,
    schedule: &Schedule,
) -> Result<f64> {
    let log = std::fs::File::create(case_dir.join("log.porousIcoFoam"))?;
    let start = Instant::now();
    let mut child = command
        .arg("-case")
        .arg(case_dir)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .spawn()
        .with_context(|| format!("cannot start {}", programs.solver.display()))?;
    let placed = Placement::place(schedule, &[], &[child.id()]);
    let status = child.wait()?;
    let wall = start.elapsed().as_secs_f64();
    drop(placed);
    anyhow::ensure!(
        status.success(),
        "porousIcoFoam failed ({status}); see {}/log.porousIcoFoam",
        case_dir.display()
    );
    Ok(wall)
}

impl Engines for ExternalEngines<'_> {
    fn dem_name(&self) -> &'static str {
        "yade"
    }
    fn cfd_name(&self) -> &'static str {
        "openfoam"
    }
    fn dem(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn DemBackend>> {
        let opts = YadeOptions {
            spin_wait: plan.dem,
            ..Default::default()
        };
        Ok(Box::new(YadeDem::start_with(
            &self.case.dem,
            &self.dir.join(label),
            &opts,
        )?))
    }
    fn cfd(&mut self, label: &str, plan: &Plan) -> Result<Box<dyn CfdBackend>> {
        let dt = self.coupled.coupling.ndf as f64 * self.case.dem.dt;
        let foam = FoamCase {
            spin_wait: plan.cfd.as_secs_f64(),
            ..self.foam_case(dt, (self.steps + 10) as f64 * dt, FoamInitial::default())?
        };
        let mut engine = OpenFoamBackend::start(&self.programs, &foam, &self.dir.join(label))?;
        engine.set_driver_spin(plan.driver);
        Ok(Box::new(engine))
    }
    fn cfd_alone(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
        schedule: &Schedule,
    ) -> Result<(f64, Option<f64>)> {
        let initial = FoamInitial {
            porosity: CellValues::PerCell(ex.porosity().to_vec()),
            porosity_old: CellValues::PerCell(ex.porosity().to_vec()),
            ksl: CellValues::PerCell(ex.ksl().to_vec()),
            particle_velocity: CellValues::PerCell(ex.particle_velocity().to_vec()),
            ..FoamInitial::default()
        };
        // The same case twice: N steps, and 0 steps (start-up, mesh and field reading only).
        let mut walls = Vec::new();
        for (label, n) in [("cfd-alone", steps), ("cfd-startup", 0)] {
            let dir = self.dir.join(label);
            let foam = self.foam_case(dt, n as f64 * dt, initial.clone())?;
            prepare_case(&self.programs, &foam, &dir)?;
            walls.push(self.solver_wall(&dir, schedule)?);
        }
        Ok(((walls[0] - walls[1]).max(0.0), Some(walls[1])))
    }
}

/// Runs the benchmark on `reference/upward_seepage` for `steps` fluid steps; the engines'
/// folders go to a temporary folder that is removed afterwards.
pub fn coupling(steps: u64, sets: &[String]) -> Result<CouplingBench> {
    anyhow::ensure!(steps >= 1, "--steps must be at least 1");
    let case = crate::reference::load("upward_seepage", sets)?;
    let cc = case
        .coupled
        .as_ref()
        .context("upward_seepage is not a coupled case")?;
    let tmp = tempfile::Builder::new()
        .prefix("yadefoam-bench-coupling-")
        .tempdir()?;
    let native_native = run_pair(
        &case,
        &mut NativeEngines {
            case: &case,
            coupled: cc,
        },
        steps,
        NATIVE_REPEATS,
    )?;
    let unavailable = |reason: String| Unavailable {
        dem: "yade".into(),
        cfd: "openfoam".into(),
        not_timed: reason,
    };
    let outcome = |r: Result<PairTiming>, dem: &str, cfd: &str| match r {
        Ok(t) => PairOutcome::Timed(Box::new(t)),
        Err(e) => PairOutcome::NotTimed(Unavailable {
            dem: dem.into(),
            cfd: cfd.into(),
            not_timed: format!("{e:#}"),
        }),
    };
    let mut native = NativeEngines {
        case: &case,
        coupled: cc,
    };
    let (yade_openfoam, mixed) = match OpenFoamPrograms::locate() {
        Err(e) => (
            PairOutcome::NotTimed(unavailable(e.to_string())),
            Vec::new(),
        ),
        Ok(programs) => {
            let mut external = ExternalEngines {
                case: &case,
                coupled: cc,
                programs,
                dir: tmp.path(),
                steps,
            };
            let both = outcome(
                run_pair(&case, &mut external, steps, REPEATS),
                "yade",
                "openfoam",
            );
            let mut mixed = Vec::new();
            if matches!(both, PairOutcome::Timed(_)) {
                let mut yade_native = Mixed {
                    dem_side: &mut external,
                    cfd_side: &mut native,
                };
                mixed.push(outcome(
                    run_pair(&case, &mut yade_native, steps, REPEATS),
                    "yade",
                    "native",
                ));
                let mut native_openfoam = Mixed {
                    dem_side: &mut native,
                    cfd_side: &mut external,
                };
                mixed.push(outcome(
                    run_pair(&case, &mut native_openfoam, steps, REPEATS),
                    "native",
                    "openfoam",
                ));
            }
            (both, mixed)
        }
    };
    let cells = cc.mesh.cells.iter().product();
    Ok(CouplingBench {
        case: case.case.name.clone(),
        particles: case.dem.particles.len(),
        cells,
        ndf: cc.coupling.ndf,
        dem_dt_s: case.dem.dt,
        fluid_steps: steps,
        yade_openfoam,
        native_native,
        mixed,
        method: vec![
            "coupled: the loading-stage loop body of the coupled runner (bin, fluid step, \
             forces, advance(NDF), roll, stats) without CSV output, from the initial column \
             with the inlet on; engine start-up excluded (startup_s)"
                .into(),
            format!(
                "dem_alone: the same engine instance as coupled, in {BLOCKS} blocks alternating \
                 with the coupled ones, each block's N*NDF/{BLOCKS} steps with the forces of \
                 the last coupled step held, as calls of advance(NDF); \
                 dem_alone_single_advance: one advance per block"
            ),
            "cfd_alone: N steps from rest with the fields of the first coupled step held; \
             OpenFOAM as a file-based \
             porousIcoFoam run (controlDict, no FIFO), wall(N steps) - wall(0 steps); \
             native: N calls of step"
                .into(),
            "cfd_alone_through_backend: the same through the coupled-mode backend (OpenFOAM: \
             FIFO frames); exchange_alone: bin + forces + roll on the last coupled state; \
             both diagnostics, not in the overhead"
                .into(),
            format!(
                "every part {REPEATS} times (native: {NATIVE_REPEATS}) with fresh engines; \
                 wall_time_s is the fastest sample, samples_s lists all; all parts under the \
                 case's run.lock_step / run.spin_wait (lock_step, spin_wait_s, cpus = DEM, \
                 fluid, timing thread)"
            ),
            "overhead = coupled / (dem_alone + cfd_alone) - 1".into(),
        ],
    })
}
