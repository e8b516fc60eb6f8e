//! One function per command; each returns the process exit code.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::backends::placement::{Plan, Schedule};
use crate::backends::{CfdKind, DemBackend, DemKind};
use crate::case::coupled::LockStep;
use crate::case::{Case, CoupledCase};
use crate::cli::SweepArgs;
use crate::dem::NativeDem;
use crate::orchestrator::checkpoint::{self, Cadence, Invocation};
use crate::orchestrator::engines::{cfd_factory, CfdFactory};
use crate::orchestrator::{run_case_with, RunOptions};
use crate::output::run_dir::Reuse;
use crate::output::RunDir;

/// `CASE` may be a path to a case file, a folder holding `case.toml`, or the name of a
/// folder under `reference/`.
pub fn resolve_case_path(case: &str) -> Result<PathBuf> {
    let p = Path::new(case);
    if p.is_file() {
        return Ok(p.to_path_buf());
    }
    if p.is_dir() && p.join("case.toml").is_file() {
        return Ok(p.join("case.toml"));
    }
    if let Ok(dir) = crate::reference::case_dir(case) {
        return Ok(dir.join("case.toml"));
    }
    bail!(
        "case `{case}` not found: no such file, no folder with a case.toml, and no reference/{case}/case.toml \
         (run from the project root, or give the path to the case file)"
    )
}

/// Start the DEM engine chosen on the command line; `plan` says who polls (`Plan::default()`
/// outside a coupled run).
pub fn start_dem(
    kind: DemKind,
    loaded: &crate::case::LoadedCase,
    run: &RunDir,
    plan: &Plan,
    threads: usize,
) -> Result<Box<dyn DemBackend>> {
    // Every wait for an external engine's reply has at least this deadline; recorded for
    // the fluid engines too, whose factory sees only the coupled part of the case.
    let stall_timeout = std::time::Duration::from_secs_f64(loaded.case.run.stall_timeout);
    match kind {
        DemKind::Native => Ok(Box::new(NativeDem::new(loaded.dem.clone()))),
        DemKind::Yade => {
            // The worker and the driver's reads of its state both poll in a spin plan.
            let opts = crate::backends::yade::YadeOptions {
                spin_wait: plan.dem,
                stall_timeout,
                threads,
                ..Default::default()
            };
            Ok(Box::new(crate::backends::yade::YadeDem::start_with(
                &loaded.dem,
                &run.path,
                &opts,
            )?))
        }
    }
}

/// The fluid-engine factory chosen on the command line.
pub fn start_cfd<'a>(
    kind: CfdKind,
    cc: &'a CoupledCase,
    dem_dt: f64,
    run: &RunDir,
    plan: &Plan,
    stall_timeout: std::time::Duration,
    cfd_procs: usize,
) -> Result<Box<dyn CfdFactory + 'a>> {
    Ok(cfd_factory(
        kind,
        cc,
        dem_dt,
        &run.path,
        plan,
        stall_timeout,
        cfd_procs,
    )?)
}

/// How a run spreads over the cores: threads of the native engines and of YADE
/// (`--threads`), MPI ranks of each porousIcoFoam (`--cfd-procs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parallel {
    pub threads: usize,
    pub cfd_procs: usize,
}

impl Parallel {
    /// One thread, a serial fluid solver.
    pub const SERIAL: Parallel = Parallel {
        threads: 1,
        cfd_procs: 1,
    };

    /// Refuses, before anything starts, ranks that the run cannot use: a native fluid
    /// engine, a case without fluid, more ranks than cells along the mesh's longest axis.
    pub fn check(&self, cfd: CfdKind, loaded: &crate::case::LoadedCase) -> Result<()> {
        let p = self.cfd_procs;
        if p <= 1 {
            return Ok(());
        }
        if cfd != CfdKind::Openfoam {
            bail!(
                "--cfd-procs {p} needs --cfd openfoam: the native fluid solver runs on the \
                 run's --threads"
            );
        }
        let Some(cc) = &loaded.coupled else {
            bail!(
                "--cfd-procs {p}: the case {} has no fluid",
                loaded.path.display()
            );
        };
        let most = cc.mesh.cells.iter().copied().max().unwrap_or(1);
        if p > most {
            bail!(
                "--cfd-procs {p}: {} has mesh.cells = {:?}; the solver's ranks take slabs \
                 of at least one cell along the axis with the most cells, so at most {most} \
                 ranks",
                loaded.path.display(),
                cc.mesh.cells
            );
        }
        Ok(())
    }

    /// The waiting policy for a parallel solver, instead of the case's: `run.lock_step =
    /// "spin"` (the default) gives each external engine a core of its own, which P ≥ 2
    /// ranks do not have, and its pollers then take cores from the ranks (on 2 cores the
    /// coupled 3D bed of 48 × 48 × 16 cells took 67 s under `spin` against 52 s with
    /// blocking waits). Such a run waits as under `free` (blocking, no placement), which
    /// `summary.json` records under `results.lock_step`; `one_core` and `free` stay.
    pub fn lock_step(&self, run: &crate::case::coupled::RunSection) -> Option<LockStep> {
        (self.cfd_procs > 1 && run.lock_step == LockStep::Spin).then(|| {
            eprintln!(
                "--cfd-procs {}: the solver's ranks share the cores with the other engines, \
                 so the engines wait for one another without polling (run.lock_step = \
                 \"free\" instead of \"spin\")",
                self.cfd_procs
            );
            LockStep::Free
        })
    }
}

/// `yadefoam run`.
pub fn run(args: &crate::cli::RunArgs) -> Result<i32> {
    let (case, dem, cfd, sets) = (&args.case, args.dem, args.cfd, &args.sets[..]);
    let (out, force, checkpoint_every) = (args.out.as_deref(), args.force, &args.checkpoint_every);
    let par = Parallel {
        threads: usize::from(args.threads),
        cfd_procs: usize::from(args.cfd_procs),
    };
    let cadence = Cadence::parse_all(checkpoint_every).map_err(anyhow::Error::msg)?;
    let path = resolve_case_path(case)?;
    let loaded = Case::load(&path, sets)?;
    par.check(cfd, &loaded)?;
    let reuse = if force { Reuse::Replace } else { Reuse::Refuse };
    // SIGINT/SIGTERM end the run at the end of a step, not the process in the middle of one.
    crate::signals::install().context("cannot install the SIGINT/SIGTERM handlers")?;
    let run_dir = RunDir::create(out, &loaded.case.name, reuse)?;
    let invocation = Invocation {
        case_path: std::fs::canonicalize(&path).unwrap_or(path),
        sets: sets.to_vec(),
        dem,
        cfd,
        cadence,
        cfd_procs: par.cfd_procs,
    };
    let options = RunOptions {
        checkpoints: Some(invocation),
        resume: None,
        lock_step: par.lock_step(&loaded.case.run),
    };
    execute_on(par, &loaded, dem, cfd, &run_dir, options)
}

/// `yadefoam resume`: the run of `dir` from its checkpoint, with the case file, `--set`s,
/// engines and cadence it was started with, on `threads` and on `cfd_procs` solver ranks
/// (default: those it was started with; the fluid state of a checkpoint is that of the
/// whole mesh, so any number of ranks may take it up).
pub fn resume(dir: &Path, threads: usize, cfd_procs: Option<usize>) -> Result<i32> {
    if !dir.is_dir() {
        bail!(
            "run folder {} does not exist or is not a folder",
            dir.display()
        );
    }
    crate::signals::install().context("cannot install the SIGINT/SIGTERM handlers")?;
    // Locked before the checkpoint is read: no other run or resume can change the folder.
    let run_dir = RunDir::create(Some(dir), "", Reuse::Resume)?;
    let status = std::fs::read_to_string(run_dir.file("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["status"].as_str().map(str::to_string));
    if status.as_deref() == Some("completed") {
        bail!(
            "run folder {} holds a completed run: there is nothing to resume",
            run_dir.path.display()
        );
    }
    let cp = checkpoint::read(&run_dir.path)?;
    let inv = cp.invocation.clone();
    let loaded = Case::load(&inv.case_path, &inv.sets).with_context(|| {
        format!(
            "the case of the checkpoint {} cannot be loaded",
            run_dir.file(checkpoint::FILE).display()
        )
    })?;
    let par = Parallel {
        threads,
        cfd_procs: cfd_procs.unwrap_or(inv.cfd_procs),
    };
    par.check(inv.cfd, &loaded)?;
    eprintln!(
        "resuming {} from its checkpoint ({} stage, t = {:.6e} s of the stage, {} fluid steps)",
        run_dir.path.display(),
        cp.position.stage,
        cp.dem_time_s - cp.position.t0,
        cp.fluid_steps
    );
    let options = RunOptions {
        checkpoints: Some(Invocation {
            cfd_procs: par.cfd_procs,
            ..inv.clone()
        }),
        resume: Some(cp),
        lock_step: par.lock_step(&loaded.case.run),
    };
    execute_on(par, &loaded, inv.dem, inv.cfd, &run_dir, options)
}

/// [`execute`] with `threads` threads: YADE's OpenMP threads, and a rayon pool in which
/// the whole run (its engines created there, never crossing threads) executes, so that
/// the native engines' parallel loops take its threads.
fn execute_on(
    par: Parallel,
    loaded: &crate::case::LoadedCase,
    dem: DemKind,
    cfd: CfdKind,
    run_dir: &RunDir,
    options: RunOptions,
) -> Result<i32> {
    if par.threads <= 1 {
        return execute(loaded, dem, cfd, run_dir, options, par);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(par.threads)
        .build()
        .context("cannot start the engines' threads")?;
    pool.install(|| execute(loaded, dem, cfd, run_dir, options, par))
}

/// Run `loaded` on the engines `dem`, `cfd` into `run_dir` and report the outcome (exit
/// code 0, or 128 + the signal of an interrupt).
fn execute(
    loaded: &crate::case::LoadedCase,
    dem: DemKind,
    cfd: CfdKind,
    run_dir: &RunDir,
    options: RunOptions,
    par: Parallel,
) -> Result<i32> {
    // Who polls, decided before any engine starts (backends::placement).
    let plan = loaded.coupled.as_ref().map_or(Plan::default(), |_| {
        let run = &loaded.case.run;
        options
            .lock_step
            .map_or_else(
                || Schedule::of_run(run),
                |l| Schedule::resolve(l, run.spin_wait),
            )
            .plan(dem == DemKind::Yade, cfd == CfdKind::Openfoam)
    });
    // A run that checkpoints lets the first SIGINT/SIGTERM finish what is under way, the
    // engines' start-up included: the run then stops at its first step with a checkpoint
    // (`run_case_with` keeps the same setting for the steps).
    crate::signals::finish_step_on_first_signal(options.checkpoints.is_some());
    let mut engine = start_dem(dem, loaded, run_dir, &plan, par.threads)?;
    let result = match &loaded.coupled {
        None => run_case_with(loaded, engine.as_mut(), None, run_dir, options),
        Some(cc) => match start_cfd(
            cfd,
            cc,
            loaded.dem.dt,
            run_dir,
            &plan,
            std::time::Duration::from_secs_f64(loaded.case.run.stall_timeout),
            par.cfd_procs,
        ) {
            Ok(mut factory) => run_case_with(
                loaded,
                engine.as_mut(),
                Some(factory.as_mut()),
                run_dir,
                options,
            ),
            Err(e) => {
                // Stop the DEM engine before the error is reported.
                let _ = engine.finish();
                return Err(e);
            }
        },
    };
    let finish = engine.finish();
    if let Err(
        e @ crate::orchestrator::RunError::Interrupted {
            signal, checkpoint, ..
        },
    ) = &result
    {
        let code = crate::signals::exit_code(*signal);
        let next = if *checkpoint {
            format!(
                "continue it with: yadefoam resume {}",
                run_dir.path.display()
            )
        } else {
            format!(
                "no checkpoint was written (a second signal stops a run at once, without \
                 one): run it again with --out {} --force",
                run_dir.path.display()
            )
        };
        eprintln!(
            "error: {e}; both engines are stopped and the results written so far are in {} \
             (summary.json: \"status\": \"interrupted\"); {next} (exit code {code} = 128 + \
             {signal})",
            run_dir.path.display(),
            signal = *signal as i32,
        );
        return Ok(code);
    }
    let summary = result.with_context(|| {
        if run_dir.file("summary.json").is_file() {
            format!(
                "run failed; the results written so far are in {}",
                run_dir.path.display()
            )
        } else {
            format!(
                "run failed; nothing was written to {}",
                run_dir.path.display()
            )
        }
    })?;
    finish?;
    eprintln!(
        "{}: {} DEM steps, {} fluid steps in {:.2} s; results in {}",
        loaded.case.name,
        summary.dem_steps,
        summary.fluid_steps,
        summary.wall_time_s,
        run_dir.path.display()
    );
    println!("{}", serde_json::to_string_pretty(&summary.results)?);
    Ok(0)
}

/// `yadefoam sweep`: exit 0 when every run completed, 1 when some failed or were refused
/// (recorded in runs.csv), 128 + the signal when interrupted.
/// The case key that takes each run's seed when `--repeats` > 1 and no `--seed-key` is
/// given: the seed of the case's one random fill. Repeats of a case without random fill
/// are the same run (said on stderr); with several fills the user chooses.
fn default_seed_key(path: &Path, sets: &[String], repeats: usize) -> Result<Option<String>> {
    let case = Case::load(path, sets).with_context(|| "the sweep's case cannot be run")?;
    match case.case.dem.particles.random.len() {
        0 => {
            eprintln!(
                "note: the case has no random fill ([[dem.particles.random]]): its {repeats} \
                 repeats of each value are the same deterministic run"
            );
            Ok(None)
        }
        1 => {
            let key = "dem.particles.random.0.seed".to_string();
            eprintln!("note: each run's seed goes to {key} (--seed-key)");
            Ok(Some(key))
        }
        n => bail!(
            "--repeats {repeats}: the case has {n} random fills; name the one whose seed each \
             run takes with --seed-key (dem.particles.random.K.seed, K < {n}), or the \
             repeats would be the same assembly"
        ),
    }
}

pub fn sweep(a: SweepArgs) -> Result<i32> {
    use crate::sweep::{run_sweep, Param, SweepOptions};
    if let Some(dir) = &a.collect {
        let records = crate::sweep::collect(dir).map_err(anyhow::Error::msg)?;
        let done = records.iter().filter(|r| r.status == "completed").count();
        eprintln!(
            "collected {done} completed of {} runs; {}",
            records.len(),
            dir.join("runs.csv").display()
        );
        return Ok(if done == records.len() { 0 } else { 1 });
    }
    let (Some(case), Some(param), Some(out)) = (&a.case, &a.param, &a.out) else {
        bail!("sweep needs CASE, --param and --out (or --collect DIR)");
    };
    let param = Param::parse(param).map_err(anyhow::Error::msg)?;
    let path = resolve_case_path(case)?;
    let path = std::fs::canonicalize(&path).unwrap_or(path);
    use clap::ValueEnum;
    let name = |v: Option<clap::builder::PossibleValue>| {
        v.map_or(String::new(), |p| p.get_name().to_string())
    };
    let repeats = a.repeats.unwrap_or(if a.search { 6 } else { 1 });
    let search = a
        .search
        .then(|| a.search_rule.unwrap_or((5 * repeats).div_ceil(6)));
    if let Some(k) = search {
        if k == 0 || k > repeats {
            bail!("--search-rule {k}: give 1 to --repeats = {repeats} outcomes");
        }
    } else if a.search_rule.is_some() {
        bail!("--search-rule applies to --search only");
    }
    let seed_key = match a.seed_key {
        Some(k) => Some(k),
        None if repeats > 1 => default_seed_key(&path, &a.sets, repeats)?,
        None => None,
    };
    if let Some(sym) = &a.fit_as {
        if !crate::sweep::is_word(sym) {
            bail!("--fit-as `{sym}`: give a name of letters, digits or _ (e.g. d)");
        }
    }
    let fit_as = a.fit_as.clone();
    let fit_over = a
        .fit_over
        .as_deref()
        .map(crate::sweep::FitOver::parse)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let options = SweepOptions {
        case: path.clone(),
        param,
        repeats,
        seed_key,
        jobs: a.jobs,
        out: out.clone(),
        sets: a.sets,
        dem: name(a.dem.to_possible_value()),
        cfd: name(a.cfd.to_possible_value()),
        fit: a.fit,
        fit_as,
        fit_over,
        search,
    };
    // Every run's case must load: the first and the last value, before anything runs.
    for (value, seed) in [
        (options.param.values[0], 1u64),
        (*options.param.values.last().expect("a value"), 1),
    ] {
        let mut sets = options.sets.clone();
        sets.push(format!("{}={value}", options.param.key));
        if let Some(k) = &options.seed_key {
            sets.push(format!("{k}={seed}"));
        }
        Case::load(&path, &sets).with_context(|| {
            format!(
                "the sweep's case with {}={value} cannot be run",
                options.param.key
            )
        })?;
    }
    if a.slurm {
        let program = std::env::current_exe().context("this program's path")?;
        let (script, tasks) =
            crate::sweep::slurm::write_array(&options, &program).map_err(anyhow::Error::msg)?;
        println!("sbatch {}", script.display());
        eprintln!(
            "{tasks} array tasks in {}; submit with the line above, then: yadefoam sweep \
             --collect {}",
            script.display(),
            options.out.display()
        );
        return Ok(0);
    }
    crate::signals::install().context("cannot install the SIGINT/SIGTERM handlers")?;
    let records = run_sweep(&options).map_err(anyhow::Error::msg)?;
    let done = records.iter().filter(|r| r.status == "completed").count();
    let skipped = records.iter().filter(|r| r.skipped).count();
    eprintln!(
        "sweep of {} over {} values × {} repeats: {done} of {} runs completed ({skipped} \
         from an earlier sweep); {}",
        options.param.key,
        options.param.values.len(),
        options.repeats,
        records.len(),
        options.out.join("runs.csv").display()
    );
    if let Some(signal) = crate::signals::requested() {
        return Ok(crate::signals::exit_code(signal));
    }
    Ok(if done == records.len() { 0 } else { 1 })
}

/// `yadefoam verify`.
pub fn verify(cases: &[String], full: bool, out: Option<&Path>, sets: &[String]) -> Result<i32> {
    crate::verify::cases::run_cli(cases, full, out, sets)
}

/// `yadefoam compare`: exit 0 when every quantity agrees, 1 when any differs (beyond
/// tolerance, or present or complete in one run only); an incomplete run or unreadable
/// input is an error (exit 2).
pub fn compare(a: &Path, b: &Path, rtol: f64, atol: f64, tols: &[String]) -> Result<i32> {
    let tols = crate::compare::Tolerances::new(rtol, atol, tols)?;
    let diffs = crate::compare::compare_runs(a, b, &tols)?;
    println!("A = {}\nB = {}", a.display(), b.display());
    println!(
        "{:<48} {:>6} {:>12} {:>12} {:>10} {:>6}",
        "quantity", "rows", "max |a-b|", "max rel", "rtol", ""
    );
    let (mut failed, mut structural) = (0, 0);
    for d in &diffs {
        let verdict = if d.passed { "PASS" } else { "FAIL" };
        match &d.problem {
            Some(why) if d.rows == 0 => println!(
                "{:<48} {:>6} {:>12} {:>12} {:>10} {verdict:>6}  {why}",
                d.name, "-", "-", "-", "-"
            ),
            _ => println!(
                "{:<48} {:>6} {:>12.4e} {:>12.4e} {:>10.2e} {verdict:>6}{}",
                d.name,
                d.rows,
                d.max_abs,
                d.max_rel,
                d.rtol,
                d.problem
                    .as_ref()
                    .map_or(String::new(), |w| format!("  {w}"))
            ),
        }
        failed += usize::from(!d.passed);
        structural += usize::from(d.problem.is_some());
    }
    if failed > 0 {
        println!(
            "{failed} of {} quantities differ ({} beyond tolerance, {structural} missing or \
             truncated in one run)",
            diffs.len(),
            failed - structural
        );
        Ok(1)
    } else {
        println!("all {} quantities agree", diffs.len());
        Ok(0)
    }
}

/// A benchmark's report: its one-line summary (`--json`) or the whole of it, pretty.
fn print_report(
    json: bool,
    summary: serde_json::Value,
    full: &impl serde::Serialize,
) -> Result<i32> {
    if json {
        println!("{summary}");
    } else {
        println!("{}", serde_json::to_string_pretty(full)?);
    }
    Ok(0)
}

/// `yadefoam bench`.
pub fn bench(args: &crate::cli::BenchArgs) -> Result<i32> {
    let (steps, sets) = (args.steps.unwrap_or(200), &args.sets[..]);
    match args.what.as_str() {
        "cfd" if !sets.is_empty() => bail!("bench cfd has no case keys: --set applies to coupling"),
        "cfd" => {
            let r = crate::bench_cfd::cfd_box(&crate::bench_cfd::CfdBenchOptions {
                cells_per_edge: args.cells,
                steps: args.steps.unwrap_or(10),
                threads: args.threads,
                openfoam: !args.no_openfoam,
                openfoam_procs: args.cfd_procs,
            })?;
            print_report(args.json, r.summary(), &r)
        }
        "dem" if !sets.is_empty() => bail!("bench dem has no case: --set applies to coupling"),
        "dem" => {
            let r = crate::bench::dem_packing(&crate::bench::DemBenchOptions {
                particles: args.particles,
                steps,
                packing: args.packing,
                threads: args.threads,
                yade: !args.no_yade,
            })?;
            print_report(args.json, r.summary(), &r)
        }
        "coupling" => {
            let r = crate::bench_coupling::coupling(steps, sets)?;
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(0)
        }
        "sweep" => {
            let case = resolve_case_path("sinkhole_3d")?;
            let jobs = std::thread::available_parallelism().map_or(2, |n| n.get());
            crate::signals::install().context("cannot install the SIGINT/SIGTERM handlers")?;
            let r = crate::sweep::bench::sweep_speedup(&case, sets, jobs)
                .map_err(anyhow::Error::msg)?;
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(if r.not_completed == 0 { 0 } else { 1 })
        }
        other => bail!("unknown benchmark `{other}`; available: dem, cfd, coupling, sweep"),
    }
}
