//! `yadefoam sweep` on the native seepage column: the quick condition against the
//! superficial velocity (critical u* = 0.0165 m/s at the column's porosity, SPEC §4.3),
//! runs in parallel, runs.csv, the fit of the 0/1 outcome (here separated: the column is
//! a lattice, every run at a velocity is the same), a failed run recorded, a second sweep
//! skipping what finished, and bad arguments refused before anything runs; the `--slurm`
//! array run task by task here and submitted to a real single-node Slurm
//! (`scripts/slurm-single-node.sh`).

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn sweep(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "sweep",
            "upward_seepage",
            "--set",
            "run.duration=0.05",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .stdin(Stdio::null())
        .output()
        .expect("start yadefoam")
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\n{}\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn rows(out: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(out.join("runs.csv")).unwrap();
    assert_eq!(
        r.headers().unwrap().iter().collect::<Vec<_>>(),
        [
            "index",
            "value",
            "repeat",
            "seed",
            "status",
            "wall_time_s",
            "outcome"
        ]
    );
    r.records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect()
}

const PARAM: &str = "inlet.superficial_velocity=0.012:0.018:0.002";

#[test]
fn the_quick_condition_is_bracketed_and_a_second_sweep_skips_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let args = ["--param", PARAM, "--jobs", "2", "--fit", "quick_condition"];
    let o = sweep(&out, &args);
    assert!(o.status.success(), "{}", text(&o));
    let r = rows(&out);
    assert_eq!(r.len(), 4);
    let values: Vec<&str> = r.iter().map(|x| x[1].as_str()).collect();
    assert_eq!(values, ["1.2e-2", "1.4e-2", "1.6e-2", "1.8e-2"]);
    assert!(r.iter().all(|x| x[4] == "completed"), "{r:?}");
    // Quick above the critical 0.0165 m/s only.
    let outcomes: Vec<&str> = r.iter().map(|x| x[6].as_str()).collect();
    assert_eq!(outcomes, ["0", "0", "0", "1"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["completed"], 4);
    let err = s["fit"]["error"].as_str().unwrap();
    assert!(
        err.contains("separated") && err.contains("0.016") && err.contains("0.018"),
        "{s}"
    );

    // A second sweep on the same folder skips every finished run; a run recorded as
    // failed stays failed and makes the exit code 1.
    let summary = out.join("runs/00001/summary.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    v["status"] = "failed".into();
    std::fs::write(&summary, v.to_string()).unwrap();
    let stamp = std::fs::metadata(out.join("runs/00000/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    let o = sweep(&out, &args);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("3 of 4 runs completed (4 from an earlier sweep)"),
        "{}",
        text(&o)
    );
    assert_eq!(rows(&out)[1][4], "failed");
    let again = std::fs::metadata(out.join("runs/00000/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(stamp, again, "a finished run was run again");
}

#[test]
fn bad_sweeps_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, expect) in [
        (
            vec!["--param", "inlet.superficial_velocity=0.01:0.02"],
            "START:STOP:STEP",
        ),
        (
            vec!["--param", "inlet.superficial_velocity=0.02:0.01:0.01"],
            "STOP",
        ),
        (
            vec!["--param", "inlet.superficial_velocity=0.01:0.02:0"],
            "STEP must be positive",
        ),
        (vec!["--param", "no.such.key=1:2:1"], "no.such.key"),
        (vec!["--param", "fluid.viscosity=-1:1:1"], "fluid.viscosity"),
        (vec!["--param", PARAM, "--repeats", "0"], "--repeats"),
        (vec!["--param", PARAM, "--jobs", "0"], "--jobs"),
    ] {
        let out = dir.path().join("never");
        let o = sweep(&out, &extra);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {t}");
        assert!(t.contains(expect), "{extra:?}: expected `{expect}` in {t}");
        assert!(!t.contains("panicked"), "{t}");
        assert!(
            !out.join("runs.csv").exists(),
            "{extra:?}: a refused sweep ran"
        );
    }
}

#[test]
fn the_binary_search_brackets_the_critical_velocity() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = sweep(
        &out,
        &[
            "--param",
            "inlet.superficial_velocity=0.010:0.020:0.0025",
            "--search",
            "--repeats",
            "1",
            "--fit",
            "quick_condition",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let probes: Vec<f64> = s["search"]["probes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    // The ends, then two bisections down to a 0.0025 m/s bracket.
    assert_eq!(probes, [0.010, 0.020, 0.015, 0.0175]);
    let b = &s["search"]["bracket"];
    let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
    assert!(lo < 0.0165 && 0.0165 < hi, "{s}");
    assert_eq!(rows(&out).len(), 4);
    // --search needs the outcome.
    let o = sweep(
        &dir.path().join("t"),
        &[
            "--param",
            "inlet.superficial_velocity=0.01:0.02:0.005",
            "--search",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--search needs --fit"), "{}", text(&o));
}

/// Every task of the array in `out` run as Slurm runs it, one after another, here:
/// `SLURM_ARRAY_TASK_ID=k bash sweep.slurm`.
fn run_tasks_by_hand(out: &Path, tasks: usize) {
    for k in 0..tasks {
        let o = Command::new("bash")
            .arg(out.join("sweep.slurm"))
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(o.status.success(), "task {k}: {}", text(&o));
    }
}

/// `sweep --collect out`, which must succeed.
fn collect(out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .args(["sweep", "--collect"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
}

/// `sweep --collect out` of the quick-condition array: every run completed, outcomes 1
/// above the critical 0.0165 m/s only.
fn collect_completed(out: &Path) {
    collect(out);
    let r = rows(out);
    assert!(r.iter().all(|x| x[4] == "completed"), "{r:?}");
    let outcomes: Vec<&str> = r.iter().map(|x| x[6].as_str()).collect();
    assert_eq!(outcomes, ["0", "0", "0", "1"]);
}

/// `--slurm` writes the array script and its task lines; every task is run here the way
/// Slurm runs it (`SLURM_ARRAY_TASK_ID=k bash sweep.slurm`), and `--collect` gathers them
/// into the runs.csv a local sweep writes. No Slurm daemon is started by this test
/// (`a_sweep_runs_as_a_real_slurm_array` starts one).
#[test]
fn a_slurm_array_runs_task_by_task_and_collects_like_a_local_sweep() {
    eprintln!(
        "NOTE: ***** the Slurm array script is run task by task under bash; no slurmctld or \
         slurmd is started by this test *****"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("array");
    let args = ["--param", PARAM, "--fit", "quick_condition", "--slurm"];
    let o = sweep(&out, &args);
    assert!(o.status.success(), "{}", text(&o));
    let script = std::fs::read_to_string(out.join("sweep.slurm")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    assert!(
        script.contains(&format!("#SBATCH --chdir={}\n", out.display())),
        "{script}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("sbatch "));
    let tasks = std::fs::read_to_string(out.join("tasks.txt")).unwrap();
    assert_eq!(tasks.lines().count(), 4);
    assert!(!out.join("runs.csv").exists(), "--slurm runs nothing");
    run_tasks_by_hand(&out, 4);
    // A task beyond the array is an error, not a silent success.
    let o = Command::new("bash")
        .arg(out.join("sweep.slurm"))
        .env("SLURM_ARRAY_TASK_ID", "9")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    collect_completed(&out);
    // Separated outcomes have no fit and no plot; with the second run's outcome flipped
    // (0, 1, 0, 1: overlapping) the collected sweep has both.
    let summary = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    assert!(summary(&out.join("summary.json"))["fit"]["error"].is_string());
    assert!(!out.join("fit.png").exists());
    let run1 = out.join("runs").join("00001").join("summary.json");
    let mut s1 = summary(&run1);
    s1["results"]["quick_condition"] = serde_json::Value::Bool(true);
    std::fs::write(&run1, serde_json::to_string(&s1).unwrap()).unwrap();
    collect(&out);
    let fit = summary(&out.join("summary.json"))["fit"].clone();
    assert!(fit["b1"].as_f64().is_some_and(f64::is_finite), "{fit}");
    assert_eq!(fit["plot"], "fit.png", "{fit}");
    let png = std::fs::read(out.join("fit.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // --collect of a folder that is not a sweep.
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .args(["sweep", "--collect"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("sweep.json"), "{}", text(&o));
}

/// The private single-node cluster of `scripts/slurm-single-node.sh` in `dir`, stopped
/// (its daemons, by the PIDs the script recorded) when dropped, so that a failing
/// assertion reaps them too.
struct Cluster {
    dir: std::path::PathBuf,
    stopped: bool,
}

const CLUSTER_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/slurm-single-node.sh");

impl Cluster {
    fn script(command: &str, dir: &Path) -> Output {
        Command::new("bash")
            .arg(CLUSTER_SCRIPT)
            .arg(command)
            .arg(dir)
            .stdin(Stdio::null())
            .output()
            .expect("start bash")
    }

    /// `stop`, once; the script's output.
    fn stop(&mut self) -> Output {
        self.stopped = true;
        Self::script("stop", &self.dir)
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if !self.stopped {
            let o = self.stop();
            eprintln!("slurm-single-node.sh stop (on drop): {}", text(&o));
        }
    }
}

fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// The last lines of every file of `dir`.
fn tails(dir: &Path) -> String {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    let mut s = String::new();
    for f in files {
        let t = std::fs::read_to_string(&f).unwrap_or_default();
        let lines: Vec<&str> = t.lines().collect();
        s += &format!("----- {} -----\n", f.display());
        for l in &lines[lines.len().saturating_sub(30)..] {
            s += l;
            s += "\n";
        }
    }
    s
}

/// The `--slurm` array submitted to a real single-node Slurm (Debian's slurm-wlm, the
/// private cluster of `scripts/slurm-single-node.sh`, started here as root in a
/// temporary folder and always stopped): `sbatch --wait` runs the four tasks, Slurm
/// records each as COMPLETED, each wrote its log, and `--collect` gathers them as a local
/// sweep would. When the cluster cannot be started (not root, the daemons refuse) the test
/// says so loudly and runs the tasks here instead; without `sbatch` under `CI=true` it
/// fails (scripts/install-slurm.sh installs it).
#[test]
fn a_sweep_runs_as_a_real_slurm_array() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("array");
    let o = sweep(
        &out,
        &["--param", PARAM, "--fit", "quick_condition", "--slurm"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let fallback = |why: &str| {
        eprintln!(
            "NOTE: ***** no real Slurm: {why}\n***** the array's tasks run here under bash \
             instead (SLURM_ARRAY_TASK_ID=k bash sweep.slurm) *****"
        );
        run_tasks_by_hand(&out, 4);
        collect_completed(&out);
    };
    // (Any sbatch invocation, even --version, needs a slurm.conf: look on PATH instead.)
    let on_path = |program: &str| {
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
            .any(|d| d.join(program).is_file())
    };
    if !on_path("sbatch") {
        let why = "no sbatch on PATH; install Slurm with `bash scripts/install-slurm.sh` (root)";
        assert!(!ci(), "CI=true needs a real Slurm: {why}");
        return fallback(why);
    }
    let mut cluster = Cluster {
        dir: dir.path().join("cluster"),
        stopped: false,
    };
    let start = std::time::Instant::now();
    let o = Cluster::script("start", &cluster.dir);
    if !o.status.success() {
        let mut why = format!("scripts/slurm-single-node.sh start failed:\n{}", text(&o));
        if ci() {
            why += &format!(
                "\nCI=true: the cluster's logs ({}):\n{}",
                cluster.dir.join("log").display(),
                tails(&cluster.dir.join("log"))
            );
        }
        drop(cluster);
        return fallback(&why);
    }
    eprintln!(
        "single-node Slurm up in {:.1} s ({}):\n{}",
        start.elapsed().as_secs_f64(),
        String::from_utf8_lossy(&o.stdout).trim(),
        String::from_utf8_lossy(&o.stderr).trim_end()
    );
    let conf = cluster.dir.join("slurm.conf");
    let slurm = |program: &str| {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &conf)
            .current_dir(dir.path())
            .stdin(Stdio::null());
        c
    };

    // Submitted from another folder than the sweep's: the script runs in its own.
    let submitted = std::time::Instant::now();
    let mut child = slurm("sbatch")
        .args(["--wait", "--parsable"])
        .arg(out.join("sweep.slurm"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Duration::from_secs(300);
    while child.try_wait().unwrap().is_none() {
        if submitted.elapsed() > deadline {
            child.kill().unwrap();
            let o = child.wait_with_output().unwrap();
            panic!(
                "sbatch --wait still waiting after {deadline:?}: {}\n{}",
                text(&o),
                tails(&cluster.dir.join("log"))
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "sbatch --wait: {}\n{}",
        text(&o),
        tails(&cluster.dir.join("log"))
    );
    let job = String::from_utf8_lossy(&o.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap()
        .to_string();
    eprintln!(
        "array job {job}: 4 tasks ran under Slurm in {:.1} s",
        submitted.elapsed().as_secs_f64()
    );
    // Slurm's own record of the tasks (kept MinJobAge = 300 s after they end; no sacct).
    let o = slurm("scontrol")
        .args(["--oneliner", "show", "job", &job])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let shown = String::from_utf8_lossy(&o.stdout).to_string();
    let mut tasks: Vec<(u32, String)> = shown
        .lines()
        .filter_map(|l| {
            let field = |k: &str| {
                l.split_whitespace()
                    .find_map(|w| w.strip_prefix(k))
                    .map(str::to_string)
            };
            Some((field("ArrayTaskId=")?.parse().ok()?, l.to_string()))
        })
        .collect();
    tasks.sort();
    assert_eq!(
        tasks.iter().map(|t| t.0).collect::<Vec<_>>(),
        [0, 1, 2, 3],
        "{shown}"
    );
    for (k, line) in &tasks {
        assert!(
            line.contains("JobState=COMPLETED") && line.contains("ExitCode=0:0"),
            "task {k}: {line}"
        );
        assert!(
            line.contains(&format!("WorkDir={}", out.display())),
            "task {k}: {line}"
        );
        let log = out.join("runs").join(format!("{k:05}.log"));
        assert!(log.is_file(), "task {k}: no {}", log.display());
    }
    collect_completed(&out);

    let o = cluster.stop();
    assert!(o.status.success(), "stop: {}", text(&o));
    eprintln!("{}", String::from_utf8_lossy(&o.stderr).trim_end());
    for d in ["munged", "slurmctld", "slurmd"] {
        assert!(
            !cluster.dir.join("pids").join(d).exists(),
            "{d} still recorded: {}",
            text(&o)
        );
    }
}
