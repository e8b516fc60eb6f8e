//! Two coupled YADE/OpenFOAM runs started at once give the results of a lone run.
//!
//! Everything a run creates lives in its own run folder, which it locks
//! (`output::run_dir`): the YADE worker's script and scene, the OpenFOAM case folders and
//! their FIFOs (`openfoam-*/fifo/`), the logs. No engine opens a port (tests/yade_no_ports.rs).
//! The lock-step placement may pin both runs' engines to the same cores, and the pollers
//! then back off (`backends::placement`): slower, never different. So the shortened
//! upward-seepage column (2 ms of settling, 5 ms of loading) is run alone, then twice at
//! once, and `yadefoam compare` must find every CSV column and every result of the three
//! identical with rtol = atol = 0 (the CPUs the engines ran on, `results.lock_step`, are
//! not compared; both engines are deterministic: single-threaded YADE,
//! serial OpenFOAM). Needs YADE and OpenFOAM (scripts/install-externals.sh); with CI=true
//! they must be there, otherwise the test prints SKIPPED and returns.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};

fn start(out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            "upward_seepage",
            "--dem",
            "yade",
            "--cfd",
            "openfoam",
        ])
        .args([
            "--set",
            "settle.tolerance=1e300",
            "--set",
            "settle.fluid_force_tolerance=1e300",
            "--set",
            "settle.min_time=2e-3",
            "--set",
            "run.duration=5e-3",
        ])
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start yadefoam")
}

fn finish(child: Child, what: &str) {
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn identical(a: &Path, b: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .args(["compare"])
        .arg(a)
        .arg(b)
        .args(["--rtol", "0", "--atol", "0"])
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{} against {}:\n{report}{}",
        a.display(),
        b.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(report.contains("quantities agree"), "{report}");
}

#[test]
fn two_yade_openfoam_runs_at_once_give_the_results_of_a_lone_run() {
    if !common::yade_and_openfoam() {
        eprintln!("SKIPPED: ***** concurrent_runs did NOT run (YADE or OpenFOAM missing) *****");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let lone = tmp.path().join("lone");
    finish(start(&lone), "the lone run");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let (ca, cb) = (start(&a), start(&b));
    finish(ca, "run a");
    finish(cb, "run b");
    identical(&a, &lone);
    identical(&b, &lone);
    // Each run's OpenFOAM stages were set up in its own folder.
    for dir in [&a, &b] {
        assert!(dir.join("openfoam-settle").is_dir() && dir.join("openfoam-load").is_dir());
    }
}
