//! A fluid that blows up is reported, not written: upward_seepage with the explicit drag
//! treatment and a 10⁴ times larger viscosity (μ = 10 Pa s) makes Ksl·Δt ≈ 9 in the packed
//! cells, far above the explicit stability limit 2 (SPEC §1.4 drag with Δt = 1e-5 s), so
//! |U| grows by about an order of magnitude per fluid step during settling. Such a case is
//! refused before it starts (`case::limits`; tests/bad_input/limit_explicit_drag.toml);
//! here `coupling.check_limits = false` runs it to see the divergence reported. For
//! `--cfd native` and `--cfd openfoam` (with the native DEM, and with YADE when it is
//! installed) the run must
//!
//! * exit with a non-zero status, naming the fluid step, the stage and the offending cell
//!   by index and (i, j, k), with index = i + nx·(j + ny·k) inside the mesh and the cell
//!   in the packed part of the column (the particle-free end cells have no drag and cannot
//!   start the instability);
//! * have written exactly the rows of the completed steps (observe.settling.interval = 1), all
//!   finite, no loading rows, and a "failed" summary carrying the same message;
//! * leave no process behind.
//!
//! Both solvers discretise the same equations, so they must name the same step and cell.
//! OpenFOAM (and YADE) runs need the externals; with CI=true they must be there, otherwise
//! those runs print SKIPPED.

mod common;
mod orchestrator_common;

use std::path::Path;
use std::process::Command;

use orchestrator_common::*;

/// Cells of the upward_seepage mesh (reference/upward_seepage/case.toml).
const DIMS: [usize; 3] = [1, 1, 52];

const SETS: [&str; 4] = [
    "cfd.drag_treatment=explicit",
    "fluid.viscosity=10",
    "coupling.check_limits=false",
    "observe.settling.interval=1",
];

#[derive(Debug, PartialEq)]
struct Report {
    step: usize,
    cell: usize,
    ijk: [usize; 3],
}

/// Parses "... diverged at fluid step S: ... in cell C (i=I, j=J, k=K) (settling stage ...".
fn parse(msg: &str) -> Report {
    let after = |pat: &str| -> &str {
        let at = msg
            .find(pat)
            .unwrap_or_else(|| panic!("no `{pat}` in: {msg}"));
        &msg[at + pat.len()..]
    };
    let number = |s: &str| -> usize {
        let digits: String = s.chars().take_while(|c| c.is_ascii_digit()).collect();
        digits
            .parse()
            .unwrap_or_else(|e| panic!("number in {s:?}: {e}"))
    };
    Report {
        step: number(after("diverged at fluid step ")),
        cell: number(after(" in cell ")),
        ijk: [
            number(after("(i=")),
            number(after(", j=")),
            number(after(", k=")),
        ],
    }
}

fn diverging_run(dem: &str, cfd: &str, dir: &Path) -> Report {
    let me = std::process::id() as i32;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "upward_seepage", "--dem", dem, "--cfd", cfd, "--out"])
        .arg(dir);
    for s in SETS {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().expect("run yadefoam");
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("--dem {dem} --cfd {cfd}: {}\n{}", out.status, stderr.trim());
    assert!(!out.status.success(), "the run must fail:\n{stderr}");
    assert!(stderr.contains("settling stage"), "{stderr}");
    let r = parse(&stderr);
    let [nx, ny, nz] = DIMS;
    assert_eq!(r.cell, r.ijk[0] + nx * (r.ijk[1] + ny * r.ijk[2]), "{r:?}");
    assert!(r.ijk[0] < nx && r.ijk[1] < ny && r.ijk[2] < nz, "{r:?}");
    assert!(
        (1..nz - 1).contains(&r.ijk[2]),
        "the instability starts in a packed cell: {r:?}"
    );
    assert!(r.step >= 2, "step 1 starts from rest: {r:?}");

    let summary = summary(dir);
    assert_eq!(summary["status"], "failed", "{summary:#}");
    let error = summary["error"].as_str().unwrap_or_default();
    assert_eq!(parse(error), r, "summary error: {error}");
    let rows = finite_rows(&dir.join("settling.csv"), &SETTLING_HEADER);
    assert_eq!(
        rows.len(),
        r.step - 1,
        "one settling row per completed fluid step, none for the failed one"
    );
    assert_increasing(&dir.join("settling.csv"), &rows);
    assert!(
        !dir.join("series.csv").exists(),
        "the loading stage must not have started"
    );
    let left = descendants(me);
    assert!(left.is_empty(), "processes left: {left:#?}");
    r
}

#[test]
fn diverging_fluid_is_reported_with_step_and_cell() {
    let tmp = tempfile::tempdir().unwrap();
    let native = diverging_run("native", "native", &tmp.path().join("native"));
    if !common::openfoam() {
        eprintln!("SKIPPED: ***** the OpenFOAM part of the divergence test did NOT run *****");
        return;
    }
    let foam = diverging_run("native", "openfoam", &tmp.path().join("openfoam"));
    assert_eq!(foam, native, "OpenFOAM and the native solver");
    if !common::yade() {
        eprintln!("SKIPPED: ***** the YADE part of the divergence test did NOT run *****");
        return;
    }
    let yade = diverging_run("yade", "openfoam", &tmp.path().join("yade-openfoam"));
    assert_eq!(yade, native, "YADE/OpenFOAM and native/native");
    let yade_native = diverging_run("yade", "native", &tmp.path().join("yade-native"));
    assert_eq!(yade_native, native, "YADE/native and native/native");
}
