//! `yadefoam run … --cfd openfoam --out DIR` twice into the same run folder: without
//! `--force` the second run is refused and the first run's folder is left as it was; with
//! `--force` it replaces the first run, OpenFOAM stage folders (`openfoam-settle/`,
//! `openfoam-load/`, which carry the project's marker file) included, and nothing of the
//! first run stays. (Inside a run, a stage folder the project did not make is never
//! removed: `backends::openfoam::case_folder`'s unit tests.)
//!
//! The upward-seepage column is shortened to a few fluid steps per stage (settling ends at
//! settle.min_time = 2e-4 s with a tolerance that any state meets, loading lasts 3e-4 s).
//! Needs the OpenFOAM programs (scripts/install-externals.sh): without them the test fails
//! when CI=true and otherwise prints SKIPPED.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use yadefoam::backends::openfoam::case_folder::MARKER;
use yadefoam::backends::openfoam::OpenFoamPrograms;

#[path = "common/ledger.rs"]
mod ledger;

fn available(test: &str) -> bool {
    match OpenFoamPrograms::locate() {
        Ok(_) => {
            ledger::record_external("OpenFOAM (porousIcoFoam)");
            true
        }
        Err(e) => {
            let msg = format!("{test}: {e}");
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("{msg}");
            }
            let banner =
                format!("SKIPPED: {msg}\nSKIPPED: ***** OpenFOAM test {test} did NOT run *****\n");
            let _ = std::io::stderr().write_all(banner.as_bytes());
            false
        }
    }
}

fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "upward_seepage", "--cfd", "openfoam"])
        .args([
            "--set",
            "settle.tolerance=1e300",
            "--set",
            "settle.min_time=2e-4",
            "--set",
            "run.duration=3e-4",
            "--set",
            "observe.pressure_profiles.times=[]",
        ])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .expect("yadefoam runs")
}

#[test]
fn a_second_run_replaces_the_stage_folders_of_the_first() {
    if !available("a_second_run_replaces_the_stage_folders_of_the_first") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let first = run(&out, &[]);
    assert!(
        first.status.success(),
        "first run: {}",
        String::from_utf8_lossy(&first.stderr)
    );
    let load = out.join("openfoam-load");
    assert!(load.join(MARKER).is_file());
    assert!(out.join("openfoam-settle").join(MARKER).is_file());
    // Something left from the first run that the second must not keep.
    std::fs::write(load.join("stale"), "from the first run").unwrap();

    let refused = run(&out, &[]);
    assert_eq!(
        refused.status.code(),
        Some(2),
        "second run without --force: {}",
        String::from_utf8_lossy(&refused.stderr)
    );
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("--force") && err.contains("already holds a run"),
        "{err}"
    );
    assert!(
        load.join("stale").exists(),
        "a refused run changed the folder"
    );

    let second = run(&out, &["--force"]);
    assert!(
        second.status.success(),
        "second run into the same folder: {}",
        String::from_utf8_lossy(&second.stderr)
    );
    assert!(
        !load.join("stale").exists(),
        "the load folder was not replaced"
    );
    assert!(load.join(MARKER).is_file());
    assert!(load.join("log.porousIcoFoam").is_file());
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"completed\""), "{summary}");
}
