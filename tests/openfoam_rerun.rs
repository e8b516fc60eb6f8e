//! `yadefoam run … --cfd openfoam --out DIR` twice into the same run folder: the second run
//! replaces the OpenFOAM stage folders of the first (`openfoam-settle/`, `openfoam-load/`,
//! which carry the project's marker file), while a stage folder that the project did not
//! make stops the run with an error and is left as it was.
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

fn available(test: &str) -> bool {
    match OpenFoamPrograms::locate() {
        Ok(_) => true,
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

fn run(out: &Path) -> std::process::Output {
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
    let first = run(&out);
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

    let second = run(&out);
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

    // A settle folder without the marker (not made by yadefoam) is kept, and the run stops.
    let settle = out.join("openfoam-settle");
    std::fs::remove_dir_all(&settle).unwrap();
    std::fs::create_dir_all(&settle).unwrap();
    std::fs::write(settle.join("notes.txt"), "keep me").unwrap();
    let third = run(&out);
    assert!(!third.status.success());
    let err = String::from_utf8_lossy(&third.stderr);
    assert!(
        err.contains("not empty") && err.contains(MARKER),
        "error names the folder and the marker: {err}"
    );
    assert_eq!(
        std::fs::read_to_string(settle.join("notes.txt")).unwrap(),
        "keep me"
    );
}
