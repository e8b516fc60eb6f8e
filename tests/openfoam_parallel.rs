//! `yadefoam run --cfd openfoam --cfd-procs P`: porousIcoFoam decomposed into P slabs
//! (decomposePar) and run with `mpirun -np P … -parallel`; its master rank gathers and
//! scatters the exchange fields, so the run sees the fields of the whole mesh.
//!
//! * P = 2 gives the P = 1 results to the solver tolerance, on the consolidation column
//!   (YADE/OpenFOAM) and on the 3D packed bed (native DEM, 4 × 4 × 8 cells split in two
//!   slabs of 4 × 4 × 4).
//!
//!   Tolerance: 1e-5 of each compared quantity's largest magnitude. With two ranks the DIC
//!   preconditioner works on each rank's block (the coefficients of the faces between the
//!   ranks are left out), so PCG reaches the same tolerance (1e-10 on OpenFOAM's normalised
//!   residual) by another path: the solutions differ by up to the tolerance times the
//!   condition number of the pressure matrix, ~(52 cells)² ≈ 3e3 for the column, i.e.
//!   ~3e-7 of the pressure scale per solve. Measured: 1.1e-7 (column, 0.03 s), 1.7e-8
//!   (bed). The factor 100 above the estimate leaves room for the coupled feedback over a
//!   run and for the other rounding of another machine; a wrong exchange (a rank's cells
//!   in the wrong place, a missing face between ranks) is off by the pressure scale.
//! * A checkpoint written on two ranks resumes on two with the same bytes (the SNAP frame
//!   carries each rank's flux on the faces between the ranks), and on one rank to the
//!   tolerance above.
//! * A rank killed in a run fails the run with the solver's last log lines; no process of
//!   the run is left.
//! * Ranks that cannot be used are refused before anything starts; a parallel run waits
//!   without polling (`run.lock_step = "free"` instead of the default `spin`).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Relative tolerance of the comparisons of one-rank and two-rank runs (module docs).
const RTOL: f64 = 1e-5;

fn yadefoam() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null());
    c
}

fn run_args(case: &str, engines: &[&str], sets: &[&str], procs: usize, out: &Path) -> Command {
    let mut c = yadefoam();
    c.args(["run", case]).args(engines);
    c.args([
        "--cfd",
        "openfoam",
        "--cfd-procs",
        &procs.to_string(),
        "--out",
    ])
    .arg(out);
    for s in sets {
        c.args(["--set", s]);
    }
    c
}

use common::text;

fn run(case: &str, engines: &[&str], sets: &[&str], procs: usize, out: &Path) -> PathBuf {
    let o = run_args(case, engines, sets, procs, out).output().unwrap();
    assert!(o.status.success(), "{case} on {procs} ranks: {}", text(&o));
    out.to_path_buf()
}

/// The numeric columns of a CSV file.
fn columns(path: &Path) -> Vec<(String, Vec<f64>)> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let names: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut cols: Vec<(String, Vec<f64>)> = names.into_iter().map(|n| (n, vec![])).collect();
    for rec in r.records() {
        for (c, v) in cols.iter_mut().zip(rec.unwrap().iter()) {
            c.1.push(v.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// Columns that are round-off, not results: the porous continuity error of a step is the
/// mass balance's rounding (1e-22 to 1e-15 here), which any change of summation order
/// changes entirely.
const NOISE: &[&str] = &["continuity_error"];

/// Every numeric column (but [`NOISE`]) of the CSV files `files` of runs `a` and `b`: the same rows, and
/// max |a − b| ≤ RTOL · max |a| per column. The failures, one line each.
fn differences(a: &Path, b: &Path, files: &[&str]) -> Vec<String> {
    let mut bad = vec![];
    for f in files {
        let (ca, cb) = (columns(&a.join(f)), columns(&b.join(f)));
        assert_eq!(ca.len(), cb.len(), "{f}: other columns");
        for ((name, x), (_, y)) in ca.iter().zip(&cb) {
            if NOISE.contains(&name.as_str()) {
                continue;
            }
            if x.len() != y.len() {
                bad.push(format!("{f}:{name}: {} rows vs {}", x.len(), y.len()));
                continue;
            }
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = x.iter().zip(y).fold(0.0f64, |m, (p, q)| {
                if p.is_nan() && q.is_nan() {
                    m
                } else if p.is_nan() || q.is_nan() {
                    f64::INFINITY
                } else {
                    m.max((p - q).abs())
                }
            });
            println!("{f}:{name}: max |Δ| = {diff:.3e} of max |a| = {scale:.3e}");
            if diff.is_nan() || diff > RTOL * scale {
                bad.push(format!(
                    "{f}:{name}: max |Δ| = {diff:e} above {RTOL:e} × {scale:e}"
                ));
            }
        }
    }
    bad
}

const COLUMN_FILES: &[&str] = &["series.csv", "pressure_profiles.csv", "settlement.csv"];

fn assert_agree(a: &Path, b: &Path, files: &[&str]) {
    let bad = differences(a, b, files);
    assert!(bad.is_empty(), "two ranks against one:\n{}", bad.join("\n"));
}

#[test]
fn the_consolidation_column_on_two_ranks_gives_the_one_rank_results() {
    if !common::yade_and_openfoam() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "settle.tolerance=1e-2",
        "settle.fluid_force_tolerance=0.5",
        "run.duration=0.01",
    ];
    let yade = ["--dem", "yade"];
    let one = run("consolidation", &yade, &sets, 1, &dir.path().join("one"));
    let two = run("consolidation", &yade, &sets, 2, &dir.path().join("two"));
    assert_agree(&one, &two, COLUMN_FILES);
    // Two ranks ran, and their time folders were joined into the case folder.
    let load = two.join("openfoam-load");
    let log = std::fs::read_to_string(load.join("log.porousIcoFoam")).unwrap();
    assert!(log.contains("on 2 ranks"), "{log}");
    assert!(load.join("processor1").is_dir() && load.join("log.reconstructPar").is_file());
    let times = std::fs::read_dir(&load)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<f64>().ok())
        .filter(|t| *t > 0.0)
        .count();
    assert!(
        times > 0,
        "no reconstructed time folder in {}",
        load.display()
    );
}

#[test]
fn a_3d_bed_on_two_ranks_gives_the_one_rank_results() {
    if !common::openfoam() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "settle.max_time=0.002",
        "settle.at_max_time=continue",
        "run.duration=0.002",
    ];
    let one = run("packed_bed_3d", &[], &sets, 1, &dir.path().join("one"));
    let two = run("packed_bed_3d", &[], &sets, 2, &dir.path().join("two"));
    assert_agree(
        &one,
        &two,
        &["series.csv", "pressure_profiles.csv", "bed.csv"],
    );
    // The ranks take the cores that the default `spin` policy would give to pollers: a
    // parallel run waits without polling, and says so.
    let policy = |d: &Path| {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        s["results"]["lock_step"]["policy"].clone()
    };
    assert_eq!(policy(&two), "free");
    assert_ne!(policy(&one), "free");
}

/// The comparison of the tests above catches a pressure off by a thousandth of its scale.
#[test]
fn the_comparison_can_fail() {
    let dir = tempfile::tempdir().unwrap();
    for (name, p) in [("a", 100.0), ("b", 100.1)] {
        let d = dir.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("x.csv"), format!("t,p\n0,1\n1,{p}\n")).unwrap();
    }
    let bad = differences(&dir.path().join("a"), &dir.path().join("b"), &["x.csv"]);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].starts_with("x.csv:p"), "{bad:?}");
}

/// Bytes of `path`, 0 when absent.
fn size(path: &Path) -> u64 {
    std::fs::metadata(path).map(|m| m.len()).unwrap_or(0)
}

#[test]
fn a_checkpoint_on_two_ranks_resumes_on_two_with_the_same_bytes_and_on_one() {
    if !common::openfoam() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 10 ms of settling (not the ~0.13 s to R < 1e-7): what is checked is the resume, not
    // the settled column; the loading stage starts from the state reached.
    let sets = [
        "run.duration=0.03",
        "settle.max_time=0.01",
        "settle.at_max_time=continue",
    ];
    let whole1 = run("consolidation", &[], &sets, 1, &d.join("whole1"));
    let whole2 = run("consolidation", &[], &sets, 2, &d.join("whole2"));
    // SIGINT once the loading stage has written half of its series: the run stops at the
    // end of a step with a checkpoint.
    let parts = d.join("parts");
    let half = size(&whole2.join("series.csv")) / 2;
    let mut child = run_args("consolidation", &[], &sets, 2, &parts)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while size(&parts.join("series.csv")) < half {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the stop"
        );
        assert!(t0.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGINT,
    )
    .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(130),
        "SIGINT stops the run with a checkpoint"
    );
    let copy = d.join("parts-on-one");
    let o = Command::new("cp")
        .arg("-a")
        .arg(&parts)
        .arg(&copy)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    // On the two ranks it was started with (the default): the same bytes.
    let o = yadefoam().arg("resume").arg(&parts).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let o = yadefoam()
        .args(["compare", "--rtol", "0", "--atol", "0"])
        .args([&whole2, &parts])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "resumed on two ranks, not the run never stopped:\n{}",
        text(&o)
    );
    // On one rank: the one-rank run to the solver tolerance.
    let o = yadefoam()
        .arg("resume")
        .arg(&copy)
        .args(["--cfd-procs", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_agree(&whole1, &copy, COLUMN_FILES);
}

/// The processes whose command line mentions `dir`.
fn processes_of(dir: &Path) -> Vec<(u32, String)> {
    let key = dir.display().to_string();
    let mut out = vec![];
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
        if cmd.contains(&key) {
            out.push((pid, cmd));
        }
    }
    out
}

#[test]
fn a_killed_rank_fails_the_run_with_the_solver_log_and_leaves_no_process() {
    if !common::openfoam() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let child = run_args("consolidation", &[], &["run.duration=0.3"], 2, &out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let me = child.id();
    // Both ranks up and stepping (the settling stage's rows are coming).
    let t0 = Instant::now();
    let rank = loop {
        let ranks: Vec<u32> = processes_of(&out)
            .into_iter()
            .filter(|(pid, cmd)| *pid != me && cmd.contains("-parallel") && !cmd.contains("mpirun"))
            .map(|(pid, _)| pid)
            .collect();
        if ranks.len() == 2 && size(&out.join("settling.csv")) > 2000 {
            break *ranks.iter().max().unwrap();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the ranks did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(rank as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .unwrap();
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        stderr.contains("porousIcoFoam failed") && stderr.contains("last output of porousIcoFoam"),
        "{stderr}"
    );
    let left = processes_of(&out);
    assert!(left.is_empty(), "processes left: {left:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
}

fn refused(args: &[&str]) -> String {
    let o = yadefoam().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn ranks_that_cannot_be_used_are_refused_before_the_run_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = out.to_str().unwrap();
    let e = refused(&["run", "consolidation", "--cfd-procs", "2", "--out", o]);
    assert!(e.contains("--cfd-procs 2 needs --cfd openfoam"), "{e}");
    let e = refused(&[
        "run",
        "consolidation",
        "--cfd",
        "openfoam",
        "--cfd-procs",
        "53",
        "--out",
        o,
    ]);
    assert!(
        e.contains("--cfd-procs 53") && e.contains("mesh.cells") && e.contains("at most 52"),
        "{e}"
    );
    let e = refused(&[
        "run",
        "hopper",
        "--cfd",
        "openfoam",
        "--cfd-procs",
        "2",
        "--out",
        o,
    ]);
    assert!(e.contains("has no fluid"), "{e}");
    for bad in ["0", "65", "two"] {
        let e = refused(&["run", "consolidation", "--cfd-procs", bad, "--out", o]);
        assert!(e.contains("--cfd-procs"), "{bad}: {e}");
    }
    assert!(!out.exists(), "a refused run made its folder");
}
