//! `yadefoam sweep`: independent runs of one case over the values of a case key, each
//! repeated with its own seed, run in parallel, recorded in `runs.csv`, and — with
//! `--fit RESULT` — the logistic regression of a 0/1 result against the key
//! ([`crate::stats::logistic`]; the d_50 and d_95 of the sinkhole ensembles, SPEC §4.6).
//!
//! Layout of `DIR`: `runs/<index>/` (each a run folder of `yadefoam run`), `runs/<index>.log`
//! (its output), `runs.csv` (`index,value,repeat,seed,status,wall_time_s,outcome`) and
//! `summary.json` (the counts, and the fit), `fit.png` (the fitted curve over the outcomes,
//! [`fit_plot`]). Each run is a child `yadefoam run` (a failed
//! run is recorded, `failed` or `refused`, and the others go on). Started again on the same
//! `DIR`, a sweep skips the runs that finished (completed or failed), continues those with
//! a checkpoint (`yadefoam resume`) and starts the others afresh. SIGINT/SIGTERM reach the
//! runs (they checkpoint when they can); the sweep starts no new run and records what it
//! has.

pub mod bench;
pub mod fit_plot;
pub mod plan;
pub mod search;
pub mod slurm;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;

use serde_json::{json, Value};

pub use plan::{Param, PlannedRun};

/// What a sweep is asked to do (saved as `DIR/sweep.json` for `--collect`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SweepOptions {
    /// The case file.
    pub case: PathBuf,
    pub param: Param,
    pub repeats: usize,
    /// The case key each run's seed is given to (`--seed-key`), if any.
    pub seed_key: Option<String>,
    /// Runs at once.
    pub jobs: usize,
    pub out: PathBuf,
    /// `--set`s of every run.
    pub sets: Vec<String>,
    /// `--dem`, `--cfd` of every run.
    pub dem: String,
    pub cfd: String,
    /// A result of `summary.json` (`results.<path>`, bool or 0/1) to fit against the key.
    pub fit: Option<String>,
    /// The fit's x50 and x95 as named results: `<fit_as>50`, `<fit_as>95` (`--fit-as`,
    /// default `x`), divided by the value of `fit_over` and named `…_over_<name>`
    /// (`--fit-over throat=1.0`: `d50_over_throat` with `--fit-as d`).
    #[serde(default)]
    pub fit_as: Option<String>,
    #[serde(default)]
    pub fit_over: Option<FitOver>,
    /// `--search`: bisect between the first and the last value of `param` (its step is the
    /// bracket width to reach), a value with at least this many outcomes 1 among its
    /// repeats becoming the upper bound.
    pub search: Option<usize>,
}

/// A name for a result: letters, digits and `_`, not empty (`--fit-as`, `--fit-over`).
pub fn is_word(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// `--fit-over NAME=VALUE`: the scale the fit's quantiles are given relative to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitOver {
    pub name: String,
    pub value: f64,
}

impl FitOver {
    /// Parse `NAME=VALUE` (NAME a word of letters, digits and `_`; VALUE finite, > 0).
    pub fn parse(text: &str) -> Result<FitOver, String> {
        let bad = || {
            format!(
                "--fit-over `{text}`: give NAME=VALUE, NAME letters, digits or _ and VALUE a \
                 positive number (e.g. throat=1.0)"
            )
        };
        let (name, value) = text.split_once('=').ok_or_else(bad)?;
        let value: f64 = value.trim().parse().map_err(|_| bad())?;
        let name = name.trim();
        if !(is_word(name) && value.is_finite() && value > 0.0) {
            return Err(bad());
        }
        Ok(FitOver {
            name: name.to_string(),
            value,
        })
    }
}

/// One run as recorded in `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub run: PlannedRun,
    /// `completed`, `failed`, `interrupted`, `refused` (stopped before it started).
    pub status: String,
    pub wall_time_s: f64,
    /// The `--fit` result, when present as a bool or 0/1.
    pub outcome: Option<bool>,
    /// Skipped: finished in an earlier sweep.
    pub skipped: bool,
}

/// The `--set`s of run `r`.
fn run_sets(o: &SweepOptions, r: &PlannedRun) -> Vec<String> {
    let mut sets = o.sets.clone();
    sets.push(format!("{}={}", o.param.key, r.value));
    if let Some(k) = &o.seed_key {
        sets.push(format!("{k}={}", r.seed));
    }
    sets
}

/// `summary.json` of a run folder, if readable.
fn summary_of(dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// The `--fit` result `path` (dotted, under `results`) of `summary` as a 0/1 outcome.
fn outcome(summary: &Value, path: &str) -> Option<bool> {
    let mut v = &summary["results"];
    for k in path.split('.') {
        v = v.get(k)?;
    }
    match v {
        Value::Bool(b) => Some(*b),
        Value::Number(n) if n.as_f64() == Some(0.0) => Some(false),
        Value::Number(n) if n.as_f64() == Some(1.0) => Some(true),
        _ => None,
    }
}

/// The record of `r` from its folder as it is (`missing` without a summary).
fn record_of(o: &SweepOptions, r: &PlannedRun, skipped: bool) -> RunRecord {
    let s = summary_of(&r.dir);
    RunRecord {
        run: r.clone(),
        wall_time_s: s
            .as_ref()
            .and_then(|s| s["wall_time_s"].as_f64())
            .unwrap_or(f64::NAN),
        outcome: match (&s, &o.fit) {
            (Some(s), Some(f)) => outcome(s, f),
            _ => None,
        },
        status: s
            .as_ref()
            .and_then(|s| s["status"].as_str().map(str::to_string))
            .unwrap_or_else(|| "missing".into()),
        skipped,
    }
}

/// The command line of run `r` (a fresh run; `--force` replaces a partial one).
fn run_command(o: &SweepOptions, r: &PlannedRun, program: &Path) -> Vec<String> {
    let mut a = vec![
        program.display().to_string(),
        "run".into(),
        o.case.display().to_string(),
        "--dem".into(),
        o.dem.clone(),
        "--cfd".into(),
        o.cfd.clone(),
        "--out".into(),
        r.dir.display().to_string(),
        "--force".into(),
    ];
    for s in run_sets(o, r) {
        a.push("--set".into());
        a.push(s);
    }
    a
}

/// Run (or resume, or skip) `r`; its record.
fn execute(o: &SweepOptions, r: &PlannedRun, program: &Path) -> std::io::Result<RunRecord> {
    let record = |status: String, skipped: bool| RunRecord {
        status,
        ..record_of(o, r, skipped)
    };
    let before = summary_of(&r.dir);
    let status = before
        .as_ref()
        .and_then(|s| s["status"].as_str().map(str::to_string));
    if let Some(s @ ("completed" | "failed")) = status.as_deref() {
        return Ok(record(s.to_string(), true));
    }
    let mut cmd = Command::new(program);
    if r.dir.join(crate::orchestrator::checkpoint::FILE).is_file() {
        cmd.arg("resume").arg(&r.dir);
    } else {
        cmd.args(&run_command(o, r, program)[1..]);
    }
    let log = std::fs::File::create(r.dir.with_extension("log"))?;
    let status = cmd
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .status()?;
    let recorded = summary_of(&r.dir)
        .and_then(|s| s["status"].as_str().map(str::to_string))
        // Refused before the run started (exit 2 without a summary).
        .unwrap_or_else(|| {
            if status.success() {
                "completed"
            } else {
                "refused"
            }
            .into()
        });
    Ok(record(recorded, false))
}

/// Run the runs `runs`, `jobs` at once; their records, or the first error that stopped a
/// run from being started. Stops taking runs on SIGINT/SIGTERM.
fn run_batch(
    o: &SweepOptions,
    runs: &[PlannedRun],
    program: &Path,
) -> Result<Vec<RunRecord>, String> {
    let next = Mutex::new(0usize);
    let records: Mutex<Vec<RunRecord>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<String>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..o.jobs.min(runs.len()) {
            s.spawn(|| loop {
                if crate::signals::requested().is_some() {
                    return;
                }
                let k = {
                    let mut n = next.lock().expect("sweep queue");
                    let k = *n;
                    *n += 1;
                    k
                };
                let Some(r) = runs.get(k) else { return };
                match execute(o, r, program) {
                    Ok(rec) => records.lock().expect("records").push(rec),
                    Err(e) => {
                        failure
                            .lock()
                            .expect("failure")
                            .get_or_insert(format!("run {}: {e}", r.dir.display()));
                        return;
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let mut records = records.into_inner().expect("records");
    records.sort_by_key(|r| r.run.index);
    Ok(records)
}

/// Run the sweep; the records of every run (in index order).
pub fn run_sweep(o: &SweepOptions) -> Result<Vec<RunRecord>, String> {
    if o.jobs == 0 {
        return Err("--jobs must be at least 1".into());
    }
    if o.repeats == 0 {
        return Err("--repeats must be at least 1".into());
    }
    let io = |what: &Path| {
        let p = what.display().to_string();
        move |e: std::io::Error| format!("{p}: {e}")
    };
    let program = std::env::current_exe().map_err(|e| format!("this program's path: {e}"))?;
    let (records, planned, probes) = match o.search {
        None => {
            let runs = plan::plan(&o.param, o.repeats, &o.out)?;
            std::fs::create_dir_all(o.out.join("runs")).map_err(io(&o.out))?;
            save(o)?;
            (run_batch(o, &runs, &program)?, runs.len(), None)
        }
        Some(k) => {
            if o.fit.is_none() {
                return Err("--search needs --fit RESULT: the outcome it bisects on".into());
            }
            let (lo, hi) = (o.param.values[0], *o.param.values.last().expect("a value"));
            let width = o.param.values.get(1).map_or(hi - lo, |v| v - lo);
            if !(hi > lo) {
                return Err("--search needs STOP above START".into());
            }
            let steps = ((hi - lo) / width).log2().ceil().max(0.0) as usize;
            std::fs::create_dir_all(o.out.join("runs")).map_err(io(&o.out))?;
            let mut all = Vec::new();
            let mut failure = None;
            let probes = search::bisect(lo, hi, steps, k, |value| {
                let i = all.len() / o.repeats;
                let single = Param {
                    key: o.param.key.clone(),
                    values: vec![value],
                };
                let mut runs = plan::plan(&single, o.repeats, &o.out).ok()?;
                for (r, run) in runs.iter_mut().enumerate() {
                    run.index = i * o.repeats + r;
                    run.seed = (run.index + 1) as u64;
                    run.dir = o.out.join("runs").join(format!("{:05}", run.index));
                }
                match run_batch(o, &runs, &program) {
                    Ok(recs) => {
                        let done =
                            recs.len() == runs.len() && crate::signals::requested().is_none();
                        let ones = recs.iter().filter(|r| r.outcome == Some(true)).count();
                        let counted = recs.iter().filter(|r| r.outcome.is_some()).count();
                        all.extend(recs);
                        done.then_some((ones, counted))
                    }
                    Err(e) => {
                        failure = Some(e);
                        None
                    }
                }
            });
            if let Some(e) = failure {
                return Err(e);
            }
            let planned = all.len();
            (all, planned, Some((probes, k)))
        }
    };
    write_runs_csv(&o.out.join("runs.csv"), &records).map_err(io(&o.out))?;
    let mut summary = summarize(o, &records, planned);
    if let Some((probes, k)) = probes {
        summary["search"] = json!({
            "rule": format!("at least {k} of {} outcomes 1: upper bound", o.repeats),
            "probes": probes.iter().map(|p| json!({"value": p.value, "ones": p.ones, "runs": p.runs}))
                .collect::<Vec<_>>(),
            "bracket": search::bracket(&probes, k).map(|(a, b)| vec![a, b]),
        });
    }
    let path = o.out.join("summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n",
    )
    .map_err(io(&path))?;
    Ok(records)
}

/// Save `o` as `DIR/sweep.json` (read back by `--collect`).
fn save(o: &SweepOptions) -> Result<(), String> {
    let path = o.out.join(SWEEP_FILE);
    std::fs::write(
        &path,
        serde_json::to_string_pretty(o).unwrap_or_default() + "\n",
    )
    .map_err(|e| format!("{}: {e}", path.display()))
}

/// The sweep of `DIR/sweep.json`.
pub fn load(dir: &Path) -> Result<SweepOptions, String> {
    let path = dir.join(SWEEP_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e} (a sweep folder written by `yadefoam sweep` or `sweep --slurm`)",
            path.display()
        )
    })?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The file a sweep saves its options to.
pub const SWEEP_FILE: &str = "sweep.json";

/// `sweep --collect DIR`: the records of the runs of `DIR` as they are (run by a Slurm
/// array, or by hand), `runs.csv` and `summary.json` with the fit, running nothing.
pub fn collect(dir: &Path) -> Result<Vec<RunRecord>, String> {
    let o = load(dir)?;
    if o.search.is_some() {
        return Err(
            "a --search sweep runs its values one after another; it has nothing to \
                    collect"
                .into(),
        );
    }
    let o = SweepOptions {
        out: dir.to_path_buf(),
        ..o
    };
    let runs = plan::plan(&o.param, o.repeats, &o.out)?;
    let records: Vec<RunRecord> = runs.iter().map(|r| record_of(&o, r, true)).collect();
    write_runs_csv(&o.out.join("runs.csv"), &records)
        .map_err(|e| format!("{}: {e}", o.out.display()))?;
    let summary = summarize(&o, &records, runs.len());
    let path = o.out.join("summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n",
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(records)
}

fn write_runs_csv(path: &Path, records: &[RunRecord]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(crate::output::run_dir::create_file(path)?);
    w.write_record([
        "index",
        "value",
        "repeat",
        "seed",
        "status",
        "wall_time_s",
        "outcome",
    ])?;
    for r in records {
        w.write_record([
            r.run.index.to_string(),
            format!("{:e}", r.run.value),
            r.run.repeat.to_string(),
            r.run.seed.to_string(),
            r.status.clone(),
            format!("{:e}", r.wall_time_s),
            r.outcome.map_or(String::new(), |b| u8::from(b).to_string()),
        ])?;
    }
    w.flush()?;
    w.into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?
        .sync_all()
}

/// The PNG of the fit in `DIR`.
pub const FIT_PLOT: &str = "fit.png";

/// `summary.json` of the sweep: the counts, and the fit of `--fit` (drawn as [`FIT_PLOT`]).
fn summarize(o: &SweepOptions, records: &[RunRecord], planned: usize) -> Value {
    let count = |s: &str| records.iter().filter(|r| r.status == s).count();
    let mut v = json!({
        "case": o.case.display().to_string(),
        "param": o.param.key,
        "values": o.param.values,
        "repeats": o.repeats,
        "seed_key": o.seed_key,
        "runs_planned": planned,
        "runs_recorded": records.len(),
        "completed": count("completed"),
        "failed": count("failed"),
        "refused": count("refused"),
        "interrupted": count("interrupted"),
    });
    if let Some(f) = &o.fit {
        let (x, y): (Vec<f64>, Vec<bool>) = records
            .iter()
            .filter(|r| r.status == "completed")
            .filter_map(|r| r.outcome.map(|b| (r.run.value, b)))
            .unzip();
        let fit = match crate::stats::logistic::fit(&x, &y) {
            Ok(m) => {
                let (s0, s1) = m.standard_errors();
                let (d, p) = m.likelihood_ratio_test();
                // x at p = 0.5 and 0.95, computed once for the fit and the named results.
                let quantiles = [
                    (50, m.inverse_prediction(0.5, 0.95)),
                    (95, m.inverse_prediction(0.95, 0.95)),
                ];
                let inv = |k: usize| {
                    let ip = &quantiles[k].1;
                    json!({"x": ip.x, "standard_error": ip.standard_error,
                           "interval_95": ip.interval.map(|(a, b)| vec![a, b])})
                };
                let png = o.out.join(FIT_PLOT);
                let plot = match fit_plot::plot_fit(&png, &o.param.key, f, &x, &y, &m) {
                    Ok(()) => json!(FIT_PLOT),
                    Err(e) => {
                        eprintln!("sweep: {} not drawn: {e}", png.display());
                        Value::Null
                    }
                };
                let (symbol, scale, suffix) = (
                    o.fit_as.as_deref().unwrap_or("x"),
                    o.fit_over.as_ref().map_or(1.0, |f| f.value),
                    o.fit_over
                        .as_ref()
                        .map_or(String::new(), |f| format!("_over_{}", f.name)),
                );
                let mut results = serde_json::Map::new();
                for (pct, ip) in &quantiles {
                    let name = format!("{symbol}{pct}{suffix}");
                    results.insert(name.clone(), json!(ip.x / scale));
                    results.insert(
                        format!("{name}_standard_error"),
                        json!(ip.standard_error / scale),
                    );
                    results.insert(
                        format!("{name}_interval_95"),
                        json!(ip.interval.map(|(a, b)| vec![a / scale, b / scale])),
                    );
                }
                v["results"] = Value::Object(results);
                json!({
                    "result": f,
                    "observations": x.len(),
                    "b0": m.b0, "b1": m.b1,
                    "b0_standard_error": s0, "b1_standard_error": s1,
                    "likelihood_ratio": d, "p_value": p,
                    "x50": inv(0), "x95": inv(1),
                    "plot": plot,
                })
            }
            Err(e) => json!({"result": f, "observations": x.len(), "error": e.to_string()}),
        };
        v["fit"] = fit;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_over_names_and_scales_the_quantiles() {
        let dir = tempfile::tempdir().unwrap();
        let o = SweepOptions {
            case: PathBuf::from("case.toml"),
            param: Param::parse("k=0.1:0.6:0.1").unwrap(),
            repeats: 4,
            seed_key: None,
            jobs: 1,
            out: dir.path().to_path_buf(),
            sets: Vec::new(),
            dem: "native".into(),
            cfd: "native".into(),
            fit: Some("stable".into()),
            fit_as: Some("d".into()),
            fit_over: Some(FitOver::parse("throat=2.0").unwrap()),
            search: None,
        };
        let runs = plan::plan(&o.param, o.repeats, &o.out).unwrap();
        // Overlapping outcomes: more 1s as the value grows.
        let records: Vec<RunRecord> = runs
            .iter()
            .map(|r| RunRecord {
                run: r.clone(),
                status: "completed".into(),
                wall_time_s: 1.0,
                outcome: Some((r.value * 10.0).round() as usize > 2 + (r.repeat * 7) % 4),
                skipped: false,
            })
            .collect();
        let v = summarize(&o, &records, runs.len());
        let x50 = v["fit"]["x50"]["x"].as_f64().unwrap();
        let r = &v["results"];
        assert_eq!(r["d50_over_throat"].as_f64().unwrap(), x50 / 2.0, "{v}");
        let x95 = v["fit"]["x95"]["x"].as_f64().unwrap();
        assert_eq!(r["d95_over_throat"].as_f64().unwrap(), x95 / 2.0);
        let se = v["fit"]["x50"]["standard_error"].as_f64().unwrap();
        assert_eq!(
            r["d50_over_throat_standard_error"].as_f64().unwrap(),
            se / 2.0
        );
        assert!(
            r["d95_over_throat_interval_95"].is_array()
                || r["d95_over_throat_interval_95"].is_null()
        );
        // Bad --fit-over values are refused with the expected form.
        for bad in [
            "throat",
            "=1",
            "throat=0",
            "throat=-1",
            "thr oat=1",
            "throat=nan",
        ] {
            assert!(
                FitOver::parse(bad).unwrap_err().contains("NAME=VALUE"),
                "{bad}"
            );
        }
    }
}
