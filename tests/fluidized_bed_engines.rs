//! The short external version of the fluidized bed (`fluidized_bed::external_sets`: 400
//! spheres, a 0.3 s ramp) on YADE/OpenFOAM against its checks and against native/native:
//! the inlet ramp reaches OpenFOAM as a `uniformFixedValue` table counted from the stage's
//! t = 0, YADE carries the bed. YADE/native and native/OpenFOAM too: the four
//! combinations agree on U_mf within 3 % (`acceptance.cross_combination_umf`), one test per
//! combination. Runs for real when CI=true (a failure if YADE or OpenFOAM
//! is missing); skips loudly without them otherwise.

mod common;

use yadefoam::verify::fluidized_bed::{self as fb, FluidizationAnalysis};
use yadefoam::verify::reference_files::ReferenceValues;

/// The native/native run of the short version, checked; each test below compares its
/// combination with it (one test per combination, so the test runner spreads them over
/// the cores).
fn native(dir: &std::path::Path) -> std::path::PathBuf {
    let sets = fb::external_sets();
    let case = yadefoam::reference::load(fb::CASE, &sets).unwrap();
    let set_args: Vec<&str> = sets.iter().map(String::as_str).collect();
    let native = common::run(fb::CASE, "native", "native", &set_args, &dir.join("nn"));
    let report = fb::verify_fluidization(&native, &case, "native/native").unwrap();
    println!("{report}");
    assert!(report.all_passed(), "{report}");
    native
}

/// The run of `dem`/`cfd`, its U_mf against native/native's
/// (`acceptance.cross_combination_umf`); returns both analyses.
fn umf_against_native(
    dir: &std::path::Path,
    native: &std::path::Path,
    (dem, cfd): (&str, &str),
) -> (
    std::path::PathBuf,
    FluidizationAnalysis,
    FluidizationAnalysis,
) {
    let sets = fb::external_sets();
    let case = yadefoam::reference::load(fb::CASE, &sets).unwrap();
    let set_args: Vec<&str> = sets.iter().map(String::as_str).collect();
    let t = std::time::Instant::now();
    let run = common::run(
        fb::CASE,
        dem,
        cfd,
        &set_args,
        &dir.join(format!("{dem}-{cfd}")),
    );
    eprintln!(
        "fluidized_bed {dem}/{cfd} short version: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    let values = ReferenceValues::load(fb::CASE).unwrap();
    let a = FluidizationAnalysis::new(native, &case, &values).unwrap();
    let x = FluidizationAnalysis::new(&run, &case, &values).unwrap();
    println!(
        "U_mf {dem}/{cfd}: {:.4e} m/s (native/native {:.4e} m/s)",
        x.umf_measured, a.umf_measured
    );
    let umf = values.criterion("cross_combination_umf").unwrap();
    let check = umf.check(
        format!("U_mf {dem}/{cfd} vs native/native"),
        a.umf_measured,
        x.umf_measured,
        "m/s",
    );
    assert!(check.passed(), "{check:?}");
    (run, a, x)
}

#[test]
fn yade_openfoam_short_version_fluidizes_as_native() {
    let dir = tempfile::tempdir().unwrap();
    let native = native(dir.path());
    if !common::yade_and_openfoam() {
        return;
    }
    let (ext, a, b) = umf_against_native(dir.path(), &native, ("yade", "openfoam"));
    let sets = fb::external_sets();
    let case = yadefoam::reference::load(fb::CASE, &sets).unwrap();
    let report = fb::verify_fluidization(&ext, &case, "YADE/OpenFOAM").unwrap();
    println!("{report}");
    assert!(report.all_passed(), "{report}");
    // Against native/native: the fixed-bed drop at the end of its window (before the
    // random motion of a moving bed separates the runs) and the fluidized mean.
    let values = ReferenceValues::load(fb::CASE).unwrap();
    let crit = values.criterion("cross_combination").unwrap();
    let last = |x: &FluidizationAnalysis| x.curve.dp[*x.fixed_rows.last().unwrap()];
    for (what, r, c) in [
        ("fixed-bed drop at the window's end", last(&a), last(&b)),
        ("fluidized mean drop", a.plateau, b.plateau),
    ] {
        let check = crit.check(what, r, c, "Pa");
        assert!(check.passed(), "{check:?}");
    }
}

#[test]
fn yade_native_has_the_native_umf() {
    let dir = tempfile::tempdir().unwrap();
    let native = native(dir.path());
    if common::yade() {
        umf_against_native(dir.path(), &native, ("yade", "native"));
    }
}

#[test]
fn native_openfoam_has_the_native_umf() {
    let dir = tempfile::tempdir().unwrap();
    let native = native(dir.path());
    if common::openfoam() {
        umf_against_native(dir.path(), &native, ("native", "openfoam"));
    }
}
