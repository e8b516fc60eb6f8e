//! Cross-validation of the backend combinations on the 1D column cases (upward seepage at
//! u* = 0.005 m/s on every combination and 0.010 m/s on YADE/OpenFOAM, consolidation on
//! every combination; one test per combination):
//! each combination against native/native, on displacement, bottom pressure, settlement
//! and the profile RMS over the pressure scale,
//! with the tolerances of `reference/<case>/reference.toml` (`yadefoam::verify::cross`); and
//! each combination against the analytical references (`yadefoam::verify::column`).
//!
//! The runs are the CI versions of `yadefoam verify` (`verify::cases::seepage_ci_sets`:
//! 0.15 s of loading instead of 0.3 s, steady by then; `consolidation_ci_sets`: 0.05 s,
//! past the last compared T_v = 0.75); `yadefoam verify --full` runs the full lengths on
//! the native engines, and `yadefoam run … --dem yade --cfd openfoam` on any.

mod common;

use yadefoam::verify::cases::{consolidation_ci_sets, load_reference, seepage_ci_sets};
use yadefoam::verify::column::{verify_consolidation, verify_seepage, SeepageReference};
use yadefoam::verify::cross::compare_column_runs;

fn cross(case: &str, sets: &[String], p0: Option<f64>, (dem, cfd): (&str, &str)) {
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let sets = &sets[..];
    let dir = tempfile::tempdir().unwrap();
    let native = common::run(
        case,
        "native",
        "native",
        sets,
        &dir.path().join("native-native"),
    );
    let out = common::run(
        case,
        dem,
        cfd,
        sets,
        &dir.path().join(format!("{dem}-{cfd}")),
    );
    let mut failed = vec![];
    let report =
        compare_column_runs(&native, &out, &format!("{case} {sets:?} {dem}/{cfd}"), p0).unwrap();
    println!("{report}");
    if !report.all_passed() {
        failed.push(report.title.clone());
    }
    // The combination also meets the analytical references with the native tolerances.
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = load_reference(case, &sets).unwrap();
    let analytical = match p0 {
        None => verify_seepage(&out, &loaded).unwrap(),
        Some(_) => verify_consolidation(&out, &loaded).unwrap(),
    };
    println!("{analytical}");
    if !analytical.all_passed() {
        failed.push(format!("{dem}/{cfd}: {}", analytical.title));
    }
    assert!(failed.is_empty(), "beyond tolerance: {failed:?}");
}

/// The CI seepage run at superficial velocity `u` [m/s].
fn seepage_sets(u: f64) -> Vec<String> {
    let reference = SeepageReference::load().unwrap();
    let mut sets = vec![format!("inlet.superficial_velocity={u}")];
    sets.extend(seepage_ci_sets(&reference));
    sets
}

/// Whether the programs of combination `dem`/`cfd` are available (a missing one skips
/// loudly in `common`, and fails under CI=true).
fn available(dem: &str, cfd: &str) -> bool {
    match (dem, cfd) {
        ("yade", "openfoam") => common::yade_and_openfoam(),
        ("yade", _) => common::yade(),
        (_, "openfoam") => common::openfoam(),
        _ => true,
    }
}

/// One test per combination, each against its own native/native run (a few seconds), so
/// the test runner spreads the combinations over the cores.
fn seepage(u: f64, dem: &str, cfd: &str) {
    if available(dem, cfd) {
        cross("upward_seepage", &seepage_sets(u), None, (dem, cfd));
    }
}

fn consolidation(dem: &str, cfd: &str) {
    if available(dem, cfd) {
        cross(
            "consolidation",
            &consolidation_ci_sets(),
            Some(200.0),
            (dem, cfd),
        );
    }
}

#[test]
fn seepage_0_005_native_openfoam() {
    seepage(0.005, "native", "openfoam");
}

#[test]
fn seepage_0_005_yade_native() {
    seepage(0.005, "yade", "native");
}

#[test]
fn seepage_0_005_yade_openfoam() {
    seepage(0.005, "yade", "openfoam");
}

/// The second velocity on YADE/OpenFOAM only: each engine's own path is crossed at
/// u* = 0.005 m/s above, and the velocity enters the coupling code every combination
/// shares; YADE/OpenFOAM is the combination of both external paths (the three at 0.010
/// took 150 s of CI's 2 cores).
#[test]
fn seepage_0_010_yade_openfoam() {
    seepage(0.010, "yade", "openfoam");
}

#[test]
fn consolidation_native_openfoam() {
    consolidation("native", "openfoam");
}

#[test]
fn consolidation_yade_native() {
    consolidation("yade", "native");
}

#[test]
fn consolidation_yade_openfoam() {
    consolidation("yade", "openfoam");
}

#[test]
fn the_comparison_can_fail() {
    // A run compared with a run of another inlet velocity must fail the 2 % checks.
    let dir = tempfile::tempdir().unwrap();
    let a = common::run(
        "upward_seepage",
        "native",
        "native",
        &["inlet.superficial_velocity=0.005", "run.duration=0.05"],
        &dir.path().join("a"),
    );
    let b = common::run(
        "upward_seepage",
        "native",
        "native",
        &["inlet.superficial_velocity=0.0055", "run.duration=0.05"],
        &dir.path().join("b"),
    );
    let r = compare_column_runs(&a, &b, "perturbed", None).unwrap();
    assert!(!r.all_passed(), "a 10 % change of u* went unnoticed:\n{r}");
}
