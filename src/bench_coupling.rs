//! `yadefoam bench coupling`: what the lock-step coupling costs on top of its engines, on the
//! 1D upward-seepage column (`reference/upward_seepage`, loading stage: inlet u* on, NDF
//! from the case, 1).
//!
//! Parts, each timed with a monotonic clock over N fluid steps (process start-up, blockMesh
//! and the first MESH/READY frames are outside the timed interval and reported apart), the
//! whole set [`REPEATS`] times ([`NATIVE_REPEATS`] for native/native) with fresh engines;
//! every figure is the fastest sample:
//!
//! * **coupled**: the loading-stage loop body of `orchestrator::coupled` (particles → cells
//!   with [`Exchange`], one fluid step, fluid → particle forces, NDF DEM steps with those
//!   forces held, the finite-state check, nᵒ ← n, contact statistics), without its CSV rows
//!   and progress bar. It
//!   starts from the case's initial column with a fluid at rest and the loading-stage
//!   boundary conditions; the settling stage is not run (its steps cost the same).
//! * **DEM alone**: a fresh engine from the same initial state doing the same N·NDF DEM
//!   steps with fixed external forces (the particle forces of the last coupled step),
//!   (i) in the same chunking, N calls of `advance(NDF)`, and (ii) as one `advance(N·NDF)`.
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
use nalgebra::Vector3;
use serde::Serialize;

use crate::backends::native_cfd::NativeCfd;
use crate::backends::openfoam::render::{CellValues, FoamCase, FoamInitial, WriteControl};
use crate::backends::openfoam::{prepare_case, OpenFoamBackend, OpenFoamPrograms};
use crate::backends::yade::YadeDem;
use crate::backends::{CfdBackend, DemBackend, FluidInput};
use crate::case::{CoupledCase, LoadedCase};
use crate::dem::NativeDem;
use crate::orchestrator::exchange::Exchange;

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
    /// A fresh DEM engine from the case's initial state; `label` names its work folder.
    fn dem(&mut self, label: &str) -> Result<Box<dyn DemBackend>>;
    /// A fresh fluid engine (loading stage, fluid at rest) for coupled stepping.
    fn cfd(&mut self, label: &str) -> Result<Box<dyn CfdBackend>>;
    /// Time `steps` fluid steps of the fluid alone, from rest, with the fixed fields of
    /// `ex` (n = nᵒ, Ksl, Ū_p): (wall of the steps [s], untimed start-up [s]).
    fn cfd_alone(&mut self, ex: &Exchange, steps: u64, dt: f64) -> Result<(f64, Option<f64>)>;

    /// Like [`Engines::cfd_alone`], stepping the engine of [`Engines::cfd`].
    fn cfd_alone_through_backend(
        &mut self,
        ex: &Exchange,
        steps: u64,
        dt: f64,
    ) -> Result<(f64, Option<f64>)> {
        let t = Instant::now();
        let mut cfd = self.cfd("cfd-alone-backend")?;
        let startup = t.elapsed().as_secs_f64();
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

/// The loading-stage loop body of `orchestrator::coupled` for `steps` fluid steps; returns
/// the wall time and leaves the last particle forces in `forces` and the fields in `ex`.
fn coupled_steps(
    cc: &CoupledCase,
    dem: &mut dyn DemBackend,
    cfd: &mut dyn CfdBackend,
    ex: &mut Exchange,
    forces: &mut [Vector3<f64>],
    steps: u64,
    dt_f: f64,
) -> Result<f64> {
    let ndf = cc.coupling.ndf;
    ex.reset_fluid();
    ex.bin(dem.positions(), dem.velocities(), dem.radii());
    ex.roll();
    let nz = cfd.layout().dims[2];
    let mut p_col = vec![0.0; nz];
    let t0 = dem.time();
    let start = Instant::now();
    for step in 1..=steps {
        let t = dem.time() - t0;
        ex.bin(dem.positions(), dem.velocities(), dem.radii());
        let out = cfd.step(&FluidInput {
            step,
            time: t + dt_f,
            dt: dt_f,
            porosity: ex.porosity(),
            porosity_old: ex.porosity_old(),
            ksl: ex.ksl(),
            particle_velocity: ex.particle_velocity(),
        })?;
        ex.store_fluid(out);
        ex.particle_forces(dem.positions(), dem.velocities(), dem.radii(), forces);
        dem.advance(ndf, forces)?;
        // The runner's divergence check of the particles after every advance.
        let finite = dem
            .positions()
            .iter()
            .zip(dem.velocities())
            .all(|(x, v)| x.iter().chain(v.iter()).all(|c| c.is_finite()));
        anyhow::ensure!(finite, "the DEM diverged after fluid step {step}");
        ex.roll();
        let st = dem.stats();
        for (k, p) in p_col.iter_mut().enumerate() {
            *p = ex.pressure()[ex.column_cell(k)];
        }
        std::hint::black_box((st, &p_col));
    }
    Ok(start.elapsed().as_secs_f64())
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
    let n = case.dem.particles.len();

    // Coupled.
    let t = Instant::now();
    let mut dem = engines.dem("coupled-dem")?;
    let mut cfd = engines.cfd("coupled-cfd")?;
    let startup = t.elapsed().as_secs_f64();
    let mut ex = Exchange::new(cc, cfd.layout(), &case.dem);
    // The inputs of the first coupled fluid step (initial column, fluid at rest): the fixed
    // fields of the fluid alone, which then runs the same start-up transient from rest.
    let mut ex0 = Exchange::new(cc, cfd.layout(), &case.dem);
    ex0.bin(dem.positions(), dem.velocities(), dem.radii());
    ex0.roll();
    let mut forces = vec![Vector3::zeros(); n];
    let wall = coupled_steps(
        cc,
        dem.as_mut(),
        cfd.as_mut(),
        &mut ex,
        &mut forces,
        steps,
        dt_f,
    )?;
    cfd.finish()?;
    dem.finish()?;
    let coupled = PartTiming::new(wall, steps, steps * ndf, Some(startup));
    // The fixed inputs of the parts alone: the state after the last coupled step.
    ex.bin(dem.positions(), dem.velocities(), dem.radii());
    let ex_state = (
        dem.positions().to_vec(),
        dem.velocities().to_vec(),
        dem.radii().to_vec(),
    );
    drop(dem);
    drop(cfd);

    // DEM alone, same chunking, then one call.
    let mut timings = Vec::new();
    for (label, chunked) in [("dem-chunked", true), ("dem-single", false)] {
        let t = Instant::now();
        let mut dem = engines.dem(label)?;
        let startup = t.elapsed().as_secs_f64();
        let start = Instant::now();
        if chunked {
            for _ in 0..steps {
                dem.advance(ndf, &forces)?;
                std::hint::black_box(dem.stats());
            }
        } else {
            dem.advance(steps * ndf, &forces)?;
        }
        let wall = start.elapsed().as_secs_f64();
        dem.finish()?;
        timings.push(PartTiming::new(wall, steps, steps * ndf, Some(startup)));
    }
    let dem_single = timings.pop().expect("two timings");
    let dem_chunked = timings.pop().expect("two timings");

    // Fluid alone.
    let (wall, startup) = engines.cfd_alone(&ex0, steps, dt_f)?;
    let cfd_alone = PartTiming::new(wall, steps, 0, startup);
    let (wall, startup) = engines.cfd_alone_through_backend(&ex0, steps, dt_f)?;
    let cfd_backend = PartTiming::new(wall, steps, 0, startup);

    // Exchange alone, on the last coupled state (particles at rest in time).
    let positions = ex_state.0;
    let velocities = ex_state.1;
    let radii = ex_state.2;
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
    fn dem(&mut self, label: &str) -> Result<Box<dyn DemBackend>> {
        self.dem_side.dem(label)
    }
    fn cfd(&mut self, label: &str) -> Result<Box<dyn CfdBackend>> {
        self.cfd_side.cfd(label)
    }
    fn cfd_alone(&mut self, ex: &Exchange, steps: u64, dt: f64) -> Result<(f64, Option<f64>)> {
        self.cfd_side.cfd_alone(ex, steps, dt)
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
    fn dem(&mut self, _label: &str) -> Result<Box<dyn DemBackend>> {
        Ok(Box::new(NativeDem::new(self.case.dem.clone())))
    }
    fn cfd(&mut self, _label: &str) -> Result<Box<dyn CfdBackend>> {
        let cc = self.coupled;
        Ok(Box::new(NativeCfd::new(
            &cc.fluid,
            &cc.mesh,
            &cc.cfd_for_stage(true),
        )?))
    }
    fn cfd_alone(&mut self, ex: &Exchange, steps: u64, dt: f64) -> Result<(f64, Option<f64>)> {
        let mut cfd = self.cfd("cfd-alone")?;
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
    fn solver_wall(&self, case_dir: &Path) -> Result<f64> {
        let log = std::fs::File::create(case_dir.join("log.porousIcoFoam"))?;
        let start = Instant::now();
        let status = Command::new(&self.programs.solver)
            .arg("-case")
            .arg(case_dir)
            .env("WM_PROJECT_DIR", &self.programs.wm_project_dir)
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            .status()
            .with_context(|| format!("cannot start {}", self.programs.solver.display()))?;
        let wall = start.elapsed().as_secs_f64();
        anyhow::ensure!(
            status.success(),
            "porousIcoFoam failed ({status}); see {}/log.porousIcoFoam",
            case_dir.display()
        );
        Ok(wall)
    }
}

impl Engines for ExternalEngines<'_> {
    fn dem_name(&self) -> &'static str {
        "yade"
    }
    fn cfd_name(&self) -> &'static str {
        "openfoam"
    }
    fn dem(&mut self, label: &str) -> Result<Box<dyn DemBackend>> {
        Ok(Box::new(YadeDem::start(
            &self.case.dem,
            &self.dir.join(label),
        )?))
    }
    fn cfd(&mut self, label: &str) -> Result<Box<dyn CfdBackend>> {
        let dt = self.coupled.coupling.ndf as f64 * self.case.dem.dt;
        let foam = self.foam_case(dt, (self.steps + 10) as f64 * dt, FoamInitial::default())?;
        Ok(Box::new(OpenFoamBackend::start(
            &self.programs,
            &foam,
            &self.dir.join(label),
        )?))
    }
    fn cfd_alone(&mut self, ex: &Exchange, steps: u64, dt: f64) -> Result<(f64, Option<f64>)> {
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
            walls.push(self.solver_wall(&dir)?);
        }
        Ok(((walls[0] - walls[1]).max(0.0), Some(walls[1])))
    }
}

/// Runs the benchmark on `reference/upward_seepage` for `steps` fluid steps; the engines'
/// folders go to a temporary folder that is removed afterwards.
pub fn coupling(steps: u64) -> Result<CouplingBench> {
    anyhow::ensure!(steps >= 1, "--steps must be at least 1");
    let case = crate::verify::cases::load_reference("upward_seepage", &[])?;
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
            "dem_alone: a fresh engine, the same N*NDF steps with the last coupled forces \
             held, N calls of advance(NDF); dem_alone_single_advance: one advance(N*NDF)"
                .into(),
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
                 wall_time_s is the fastest sample, samples_s lists all"
            ),
            "overhead = coupled / (dem_alone + cfd_alone) - 1".into(),
        ],
    })
}
