//! `yadefoam sweep` on the native seepage column: the quick condition against the
//! superficial velocity (critical u* = 0.0165 m/s at the column's porosity, SPEC §4.3),
//! runs in parallel, runs.csv, the fit of the 0/1 outcome (here separated: the column is
//! a lattice, every run at a velocity is the same), a failed run recorded, a second sweep
//! skipping what finished, and bad arguments refused before anything runs.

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

/// `--slurm` writes the array script and its task lines; every task is run here the way
/// Slurm runs it (`SLURM_ARRAY_TASK_ID=k bash sweep.slurm`), and `--collect` gathers them
/// into the runs.csv a local sweep writes. No Slurm daemon is started by this test.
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
    assert!(String::from_utf8_lossy(&o.stdout).contains("sbatch "));
    let tasks = std::fs::read_to_string(out.join("tasks.txt")).unwrap();
    assert_eq!(tasks.lines().count(), 4);
    assert!(!out.join("runs.csv").exists(), "--slurm runs nothing");
    for k in 0..4 {
        let o = Command::new("bash")
            .arg(out.join("sweep.slurm"))
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(o.status.success(), "task {k}: {}", text(&o));
    }
    // A task beyond the array is an error, not a silent success.
    let o = Command::new("bash")
        .arg(out.join("sweep.slurm"))
        .env("SLURM_ARRAY_TASK_ID", "9")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let collect = || {
        let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .args(["sweep", "--collect"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
    };
    collect();
    let r = rows(&out);
    assert!(r.iter().all(|x| x[4] == "completed"), "{r:?}");
    let outcomes: Vec<&str> = r.iter().map(|x| x[6].as_str()).collect();
    assert_eq!(outcomes, ["0", "0", "0", "1"]);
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
    collect();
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
