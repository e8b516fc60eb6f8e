//! `yadefoam run --threads T` runs the native engines in a rayon pool of T threads: the
//! DEM's contact and integration loops and the fluid solver's matrix products and
//! pipelined sweeps. Both give the same bits on any thread count, so a run on two threads
//! must write the files of the run on one, byte for byte (`compare --rtol 0 --atol 0`).
//! Checked on the dry hopper (10,000 spheres: several parallel blocks of particles) and on
//! the 3D packed bed in a box of 48 × 48 × 8 fluid cells (18,432 cells and planes of 2,304:
//! the matrix product runs in blocks and the sweeps as a pipeline).

mod common;

use std::path::Path;
use std::process::Command;

fn run(case: &str, sets: &[&str], threads: &str, out: &Path) {
    common::run_with(case, &["--threads", threads], sets, out);
}

fn same_on_one_and_two_threads(case: &str, sets: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    run(case, sets, "1", &one);
    run(case, sets, "2", &two);
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .args(["compare", "--rtol", "0", "--atol", "0"])
        .args([&one, &two])
        .output()
        .expect("yadefoam compare runs");
    assert!(
        o.status.success(),
        "{case}: two threads differ from one:\n{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn the_hopper_on_two_threads_is_the_hopper_on_one() {
    same_on_one_and_two_threads("hopper", &["run.duration=0.01"]);
}

#[test]
fn a_coupled_bed_on_two_threads_is_the_bed_on_one() {
    same_on_one_and_two_threads(
        "packed_bed_3d",
        &[
            "mesh.cells=[48,48,8]",
            "mesh.lengths=[0.048,0.048,0.016]",
            "settle.max_time=0.001",
            "settle.at_max_time=continue",
            "run.duration=0.001",
        ],
    );
}

/// The thread count is checked by the command line: 0 and absurd counts are refused.
#[test]
fn a_thread_count_out_of_range_is_refused() {
    for t in ["0", "100000", "two"] {
        let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "run",
                "hopper",
                "--threads",
                t,
                "--out",
                "/nonexistent/never",
            ])
            .output()
            .expect("yadefoam runs");
        assert_eq!(o.status.code(), Some(2), "--threads {t}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--threads"), "--threads {t}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
