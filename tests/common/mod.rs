//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod ledger;
pub use ledger::record_external;

/// Names of the external programs as recorded in the ledger (the `what` of
/// [`record_external`]; `scripts/test.sh` counts by the `YADE` / `OpenFOAM` prefix).
pub const YADE: &str = "YADE";
pub const OPENFOAM: &str = "OpenFOAM (porousIcoFoam)";

/// Whether an external program family is usable. With `CI=true` a missing program is a
/// test failure; otherwise the test is skipped with a loud message. On success a `what`
/// naming YADE or OpenFOAM is recorded in the externals ledger ([`record_external`]).
pub fn externals_available(what: &str, probe: impl FnOnce() -> Result<(), String>) -> bool {
    let ok = probe_externals(what, probe);
    if ok && (what.starts_with("YADE") || what.starts_with("OpenFOAM")) {
        record_external(what);
    }
    ok
}

/// [`externals_available`] without the ledger line (for checks of several programs that
/// record only once all of them are found).
fn probe_externals(what: &str, probe: impl FnOnce() -> Result<(), String>) -> bool {
    match probe() {
        Ok(()) => true,
        Err(why) => {
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("{what} is required when CI=true but is not available: {why}");
            }
            eprintln!("\n==============================================================");
            eprintln!("SKIPPED: {what} is not available ({why});");
            eprintln!("run `bash scripts/install-externals.sh` to install it.");
            eprintln!("==============================================================\n");
            false
        }
    }
}

/// OpenFOAM (porousIcoFoam, blockMesh) available?
pub fn openfoam() -> bool {
    externals_available(OPENFOAM, openfoam_probe)
}

/// YADE importable from /usr/bin/python3?
pub fn yade() -> bool {
    externals_available(YADE, yade_probe)
}

/// Both YADE and OpenFOAM available (for a test that needs both)? Recorded in the ledger
/// for both, and only when both are found.
pub fn yade_and_openfoam() -> bool {
    let ok = probe_externals(YADE, yade_probe) && probe_externals(OPENFOAM, openfoam_probe);
    if ok {
        record_external(YADE);
        record_external(OPENFOAM);
    }
    ok
}

fn openfoam_probe() -> Result<(), String> {
    yadefoam::backends::openfoam::OpenFoamPrograms::locate()
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn yade_probe() -> Result<(), String> {
    let out = Command::new("/usr/bin/python3")
        .args([
            "-c",
            "import sys; sys.path.insert(0, '/usr/lib/x86_64-linux-gnu/yade-double/py'); import yade",
        ])
        .output()
        .map_err(|e| e.to_string())?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr)
            .lines()
            .last()
            .unwrap_or("import failed")
            .to_string())
    }
}

/// Run `yadefoam run CASE ...` and return the run folder; panics with stderr on failure.
pub fn run(case: &str, dem: &str, cfd: &str, sets: &[&str], out: &Path) -> PathBuf {
    run_with(case, &["--dem", dem, "--cfd", cfd], sets, out)
}

/// Run `yadefoam run CASE OPTIONS... --out OUT --set S...` from the project root and return
/// the run folder; panics with stderr on failure.
pub fn run_with(case: &str, options: &[&str], sets: &[&str], out: &Path) -> PathBuf {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", case])
        .args(options)
        .arg("--out")
        .arg(out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().expect("run yadefoam");
    assert!(
        o.status.success(),
        "yadefoam run {case} {options:?} {sets:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out.to_path_buf()
}

/// `yadefoam ARGS...` from the project root; its standard output parsed as JSON (panics with
/// stderr on failure).
pub fn yadefoam_json(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("yadefoam runs");
    assert!(
        out.status.success(),
        "yadefoam {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON report")
}

/// A part that needs YADE or OpenFOAM did not run: a failure when CI=true, else a loud
/// SKIPPED message (the caller then returns).
pub fn part_not_run(what: &str, reason: &str) {
    let msg = format!("{what} not timed: {reason}");
    if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
        panic!("{msg}");
    }
    eprintln!("SKIPPED: {msg}\nSKIPPED: ***** {what} did NOT run *****");
}

/// The OpenFOAM programs for `test`, or `None` after a loud SKIPPED message (a failure when
/// CI=true).
pub fn openfoam_programs(test: &str) -> Option<yadefoam::backends::openfoam::OpenFoamPrograms> {
    match yadefoam::backends::openfoam::OpenFoamPrograms::locate() {
        Ok(p) => {
            record_external("OpenFOAM (porousIcoFoam, blockMesh)");
            Some(p)
        }
        Err(e) => {
            let msg = format!("{test}: {e}");
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("{msg}");
            }
            eprintln!("SKIPPED: {msg}\nSKIPPED: ***** OpenFOAM test {test} did NOT run *****");
            None
        }
    }
}

/// A finished command's exit code, standard output and standard error, for a failure
/// message.
pub fn text(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
