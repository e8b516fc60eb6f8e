//! The short external version of the fluidized bed (`fluidized_bed::external_sets`: 400
//! spheres, a 0.3 s ramp) on YADE/OpenFOAM against its checks and against native/native:
//! the inlet ramp reaches OpenFOAM as a `uniformFixedValue` table counted from the stage's
//! t = 0, YADE carries the bed. YADE/native and native/OpenFOAM too: the four
//! combinations agree on U_mf within 3 % (`acceptance.cross_combination_umf`). Runs for real when CI=true (a failure if YADE or OpenFOAM
//! is missing); skips loudly without them otherwise.

mod common;

use yadefoam::verify::fluidized_bed::{self as fb, FluidizationAnalysis};
use yadefoam::verify::reference_files::ReferenceValues;

#[test]
fn yade_openfoam_short_version_fluidizes_as_native() {
    let sets = fb::external_sets();
    let case = yadefoam::reference::load(fb::CASE, &sets).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let set_args: Vec<&str> = sets.iter().map(String::as_str).collect();
    let native = common::run(
        fb::CASE,
        "native",
        "native",
        &set_args,
        &dir.path().join("nn"),
    );
    let report = fb::verify_fluidization(&native, &case, "native/native").unwrap();
    println!("{report}");
    assert!(report.all_passed(), "{report}");
    if !common::yade_and_openfoam() {
        return;
    }
    let t = std::time::Instant::now();
    let ext = common::run(
        fb::CASE,
        "yade",
        "openfoam",
        &set_args,
        &dir.path().join("yo"),
    );
    eprintln!(
        "fluidized_bed YADE/OpenFOAM short version: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    let report = fb::verify_fluidization(&ext, &case, "YADE/OpenFOAM").unwrap();
    println!("{report}");
    assert!(report.all_passed(), "{report}");
    // Against native/native: the fixed-bed drop at the end of its window (before the
    // random motion of a moving bed separates the runs) and the fluidized mean.
    let values = ReferenceValues::load(fb::CASE).unwrap();
    let crit = values.criterion("cross_combination").unwrap();
    let a = FluidizationAnalysis::new(&native, &case, &values).unwrap();
    let b = FluidizationAnalysis::new(&ext, &case, &values).unwrap();
    let last = |x: &FluidizationAnalysis| x.curve.dp[*x.fixed_rows.last().unwrap()];
    for (what, r, c) in [
        ("fixed-bed drop at the window's end", last(&a), last(&b)),
        ("fluidized mean drop", a.plateau, b.plateau),
    ] {
        let check = crit.check(what, r, c, "Pa");
        assert!(check.passed(), "{check:?}");
    }
    let umf = values.criterion("cross_combination_umf").unwrap();
    let mut analyses = vec![("YADE/OpenFOAM", b)];
    for (dem, cfd, label) in [
        ("yade", "native", "YADE/native"),
        ("native", "openfoam", "native/OpenFOAM"),
    ] {
        let run = common::run(
            fb::CASE,
            dem,
            cfd,
            &set_args,
            &dir.path().join(format!("{dem}-{cfd}")),
        );
        analyses.push((
            label,
            FluidizationAnalysis::new(&run, &case, &values).unwrap(),
        ));
    }
    for (label, x) in &analyses {
        println!(
            "U_mf {label}: {:.4e} m/s (native/native {:.4e} m/s)",
            x.umf_measured, a.umf_measured
        );
        let check = umf.check(
            format!("U_mf {label} vs native/native"),
            a.umf_measured,
            x.umf_measured,
            "m/s",
        );
        assert!(check.passed(), "{check:?}");
    }
}
