//! Command-line interface: argument definitions and one thin function per command.
//! The work itself is library code (`orchestrator`, `verify`, `compare`).

pub mod commands;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::backends::{CfdKind, DemKind};

/// Coupled CFD–DEM for saturated granular media (YADE/OpenFOAM and native engines).
#[derive(Debug, Parser)]
#[command(name = "yadefoam", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a case file.
    Run(RunArgs),
    /// Independent runs of a case over the values of a case key, each repeated with its own
    /// seed, in parallel: DIR/runs.csv (index, value, repeat, seed, status, wall time,
    /// outcome) and DIR/summary.json (with --fit: the logistic regression of a 0/1 result
    /// against the key, its x50 and x95 with 95 % intervals). Started again on the same DIR,
    /// finished runs are skipped and checkpointed ones resumed.
    Sweep(SweepArgs),
    /// Continue a run from its last checkpoint (RUN_DIR/checkpoint.bin), with the case,
    /// engines and checkpoint cadence it was started with; its files are rewound to the
    /// checkpoint first. Exit codes as `run`.
    Resume {
        /// The run folder.
        run_dir: PathBuf,
        /// Threads of the engines, as for `run` (the native engines give the same bits on
        /// any number, so a resumed run need not use the number it started with).
        #[arg(long, visible_alias = "dem-threads", default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        threads: u16,
        /// MPI ranks of each porousIcoFoam, as for `run` (default: the number the run was
        /// started with; another number continues the same state, to the solver tolerance).
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
        cfd_procs: Option<u16>,
    },
    /// Run reference cases and compare them with their analytical or published results.
    Verify {
        /// Reference case names (default: all).
        cases: Vec<String>,
        /// Run the full-length versions.
        #[arg(long)]
        full: bool,
        /// Folder for the verification runs and plots (default runs/verify-<timestamp>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key in every verification run (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Compare two completed run folders quantity by quantity (every CSV column and the
    /// numbers of summary.json `results`). Exit code 0: all agree; 1: some differ, or are
    /// missing or truncated in one run; 2: an error (a run not completed, unreadable files,
    /// bad tolerances).
    Compare {
        /// Folder of the first run (A).
        run_a: PathBuf,
        /// Folder of the second run (B), the reference of relative differences.
        run_b: PathBuf,
        /// Relative tolerance applied to every quantity (finite, >= 0).
        #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
        rtol: f64,
        /// Absolute tolerance applied to every quantity (finite, >= 0).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        atol: f64,
        /// Per-quantity relative tolerance (finite, >= 0) of a compared quantity, e.g.
        /// --tol trajectory.csv:z=1e-3 or --tol summary.json:results.KEY=1e-3 (repeatable).
        #[arg(long = "tol", value_name = "FILE:COLUMN=RTOL")]
        tols: Vec<String>,
    },
    /// Benchmarks.
    Bench(BenchArgs),
}

/// The arguments of `yadefoam run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Path to case.toml, or the name of a folder under reference/.
    pub case: String,
    /// DEM engine.
    #[arg(long, value_enum, default_value = "native")]
    pub dem: DemKind,
    /// Fluid engine.
    #[arg(long, value_enum, default_value = "native")]
    pub cfd: CfdKind,
    /// Override a case key, e.g. --set dem.dt=1e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Run folder (default runs/<case>-<timestamp>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the run already in the --out folder (never a run in progress, never a
    /// folder that is not a run folder).
    #[arg(long)]
    pub force: bool,
    /// Write a checkpoint (RUN_DIR/checkpoint.bin) every DURATION of wall-clock time
    /// (`30s`, `10m`, `2h`) or of simulated time (`0.05s-sim`); both may be given.
    /// Needs the native DEM (either fluid engine), which also writes one when
    /// SIGINT/SIGTERM stops a run. Continue with `yadefoam resume RUN_DIR`.
    #[arg(
        long = "checkpoint-every",
        value_name = "DURATION",
        allow_hyphen_values = true
    )]
    pub checkpoint_every: Vec<String>,
    /// Threads of the native engines (a rayon pool: the DEM's contact and integration
    /// loops, the fluid solver's matrix products and sweeps; the same bits on any
    /// number) and of YADE's OpenMP (whose force sums then depend on the thread count).
    #[arg(long, visible_alias = "dem-threads", default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub threads: u16,
    /// MPI ranks of each porousIcoFoam (`--cfd openfoam`): its case is decomposed into P
    /// slabs along the mesh axis with the most cells (decomposePar) and run with
    /// `mpirun -np P porousIcoFoam -parallel`; the exchange fields are gathered and
    /// scattered by the solver's master rank, so the run sees one global field. 1 to 64,
    /// at most the cells along that axis.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub cfd_procs: u16,
}

/// The arguments of `yadefoam bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// What to time: "dem" (native DEM packing against YADE), "cfd" (the native PISO solver
    /// against porousIcoFoam on a porous box), "coupling" (the coupled loop on the
    /// upward-seepage column against its engines alone, YADE/OpenFOAM and native) or "sweep"
    /// (60 runs of reference/sinkhole_3d one at a time and on every core).
    pub what: String,
    /// Number of spheres for the DEM packing (1 to 1,000,000).
    #[arg(long, default_value_t = 10_000)]
    pub particles: usize,
    /// Cells per edge of the porous box for "cfd" (N³ cells, 2 to 100).
    #[arg(long, default_value_t = 40)]
    pub cells: usize,
    /// Timed steps (DEM steps for "dem", fluid steps for "coupling" and "cfd"; default 200,
    /// 10 for "cfd").
    #[arg(long)]
    pub steps: Option<u64>,
    /// The DEM packing: a cubic lattice or a random packing poured in a box.
    #[arg(long, value_enum, default_value_t = crate::bench::Packing::Lattice)]
    pub packing: crate::bench::Packing,
    /// Threads of the native DEM and of YADE's OpenMP ("dem"), of the native fluid solver
    /// ("cfd").
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Time the native DEM only ("dem").
    #[arg(long)]
    pub no_yade: bool,
    /// Time the native fluid solver only ("cfd").
    #[arg(long)]
    pub no_openfoam: bool,
    /// MPI ranks of porousIcoFoam ("cfd"; 1: serial), at most the cells per edge.
    #[arg(long, default_value_t = 1)]
    pub cfd_procs: usize,
    /// Print one line of JSON with the headline figures ("dem", "cfd").
    #[arg(long)]
    pub json: bool,
    /// Override a key of the benchmark's case ("coupling": reference/upward_seepage,
    /// "sweep": reference/sinkhole_3d),
    /// e.g. --set run.lock_step=one_core (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// The arguments of `yadefoam sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Path to case.toml, or the name of a folder under reference/.
    #[arg(required_unless_present = "collect")]
    pub case: Option<String>,
    /// The swept key and its values: KEY=START:STOP:STEP (STOP included).
    #[arg(
        long,
        value_name = "KEY=START:STOP:STEP",
        required_unless_present = "collect"
    )]
    pub param: Option<String>,
    /// Runs per value (default 1; 6 with --search).
    #[arg(long)]
    pub repeats: Option<usize>,
    /// The case key that takes each run's seed (1, 2, …: every run its own), e.g.
    /// dem.particles.random.0.seed.
    #[arg(long, value_name = "KEY")]
    pub seed_key: Option<String>,
    /// Runs at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// The sweep folder.
    #[arg(long, required_unless_present = "collect")]
    pub out: Option<PathBuf>,
    /// Override a case key in every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// DEM engine of the runs.
    #[arg(long, value_enum, default_value = "native")]
    pub dem: DemKind,
    /// Fluid engine of the runs.
    #[arg(long, value_enum, default_value = "native")]
    pub cfd: CfdKind,
    /// A result of the runs' summary.json (a path under `results`, true/false or 0/1)
    /// to fit against the key by logistic regression.
    #[arg(long, value_name = "RESULT")]
    pub fit: Option<String>,
    /// Name of the fitted quantity in summary.json `results` (default x): d gives d50 and
    /// d95.
    #[arg(long, value_name = "SYMBOL", requires = "fit")]
    pub fit_as: Option<String>,
    /// Give the fit's x50 and x95 relative to NAME=VALUE in `results`, e.g. throat=1.0:
    /// d50_over_throat, d95_over_throat (with --fit-as d) and their 95 % intervals.
    #[arg(long, value_name = "NAME=VALUE", requires = "fit")]
    pub fit_over: Option<String>,
    /// Binary search instead of the grid: from START (outcome 0) and STOP (outcome 1)
    /// bisect until the bracket is STEP wide; a value with at least --search-rule
    /// outcomes 1 of its repeats becomes the upper bound (the source's 5 of 6).
    #[arg(long)]
    pub search: bool,
    /// Outcomes 1 a value needs to become the upper bound of --search (default: 5/6
    /// of the repeats, rounded up).
    #[arg(long, value_name = "K")]
    pub search_rule: Option<usize>,
    /// Run nothing: write DIR/sweep.slurm, a Slurm job-array script with one task per
    /// run (DIR/tasks.txt: the same command lines as a local sweep), for `sbatch`.
    #[arg(long, conflicts_with = "search")]
    pub slurm: bool,
    /// Run nothing: gather the runs of the sweep folder DIR (run by a Slurm array or by
    /// hand) into DIR/runs.csv and DIR/summary.json, with the fit.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["case", "param", "out", "slurm", "search", "fit", "sets"]
    )]
    pub collect: Option<PathBuf>,
}
