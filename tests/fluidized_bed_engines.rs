//! The short external version of the fluidized bed (`fluidized_bed::external_sets`: 400
//! spheres, a 0.3 s ramp) on YADE/OpenFOAM against its checks and against native/native:
//! the inlet ramp reaches OpenFOAM as a `uniformFixedValue` table counted from the stage's
//! t = 0, YADE carries the bed. YADE/native and native/OpenFOAM too: the four
//! combinations agree on U_mf within 3 % (`acceptance.cross_combination_umf`), one test per
//! combination. Runs for real when CI=true (a failure if YADE or OpenFOAM
//! is missing); skips loudly without them otherwise.

mod common;

use std::path::{Path, PathBuf};

use yadefoam::case::LoadedCase;
use yadefoam::verify::fluidized_bed::{self as fb, FluidizationAnalysis};
use yadefoam::verify::reference_files::ReferenceValues;

/// The short version, loaded once per test: its `--set` lines, the case they give and its
/// reference values. Each test runs native/native and one other combination (one test per
/// combination, so the test runner spreads them over the cores).
struct Short {
    sets: Vec<String>,
    case: LoadedCase,
    values: ReferenceValues,
    dir: tempfile::TempDir,
}

impl Short {
    fn new() -> Self {
        let sets = fb::external_sets();
        Short {
            case: yadefoam::reference::load(fb::CASE, &sets).unwrap(),
            sets,
            values: ReferenceValues::load(fb::CASE).unwrap(),
            dir: tempfile::tempdir().unwrap(),
        }
    }

    /// The run of `dem`/`cfd` in its own folder.
    fn run(&self, dem: &str, cfd: &str) -> PathBuf {
        let set_args: Vec<&str> = self.sets.iter().map(String::as_str).collect();
        let t = std::time::Instant::now();
        let run = common::run(
            fb::CASE,
            dem,
            cfd,
            &set_args,
            &self.dir.path().join(format!("{dem}-{cfd}")),
        );
        eprintln!(
            "fluidized_bed {dem}/{cfd} short version: {:.1} s",
            t.elapsed().as_secs_f64()
        );
        run
    }

    /// The run of `dem`/`cfd` meets the checks of the short version.
    fn verified(&self, dem: &str, cfd: &str) -> PathBuf {
        let run = self.run(dem, cfd);
        let report = fb::verify_fluidization(&run, &self.case, &format!("{dem}/{cfd}")).unwrap();
        println!("{report}");
        assert!(report.all_passed(), "{report}");
        run
    }

    fn analysis(&self, run: &Path) -> FluidizationAnalysis {
        FluidizationAnalysis::new(run, &self.case, &self.values).unwrap()
    }

    /// The U_mf of `x` (run `dem`/`cfd`) against native/native's `a`
    /// (`acceptance.cross_combination_umf`).
    fn same_umf(&self, a: &FluidizationAnalysis, x: &FluidizationAnalysis, dem: &str, cfd: &str) {
        println!(
            "U_mf {dem}/{cfd}: {:.4e} m/s (native/native {:.4e} m/s)",
            x.umf_measured, a.umf_measured
        );
        let umf = self.values.criterion("cross_combination_umf").unwrap();
        let check = umf.check(
            format!("U_mf {dem}/{cfd} vs native/native"),
            a.umf_measured,
            x.umf_measured,
            "m/s",
        );
        assert!(check.passed(), "{check:?}");
    }

    /// native/native (checked) and `dem`/`cfd`, compared on U_mf; both analyses.
    fn umf_against_native(
        &self,
        dem: &str,
        cfd: &str,
    ) -> (PathBuf, FluidizationAnalysis, FluidizationAnalysis) {
        let native = self.analysis(&self.verified("native", "native"));
        let run = self.run(dem, cfd);
        let x = self.analysis(&run);
        self.same_umf(&native, &x, dem, cfd);
        (run, native, x)
    }
}

#[test]
fn yade_openfoam_short_version_fluidizes_as_native() {
    let short = Short::new();
    if !common::yade_and_openfoam() {
        short.verified("native", "native");
        return;
    }
    let (ext, a, b) = short.umf_against_native("yade", "openfoam");
    let report = fb::verify_fluidization(&ext, &short.case, "YADE/OpenFOAM").unwrap();
    println!("{report}");
    assert!(report.all_passed(), "{report}");
    // Against native/native: the fixed-bed drop at the end of its window (before the
    // random motion of a moving bed separates the runs) and the fluidized mean.
    let crit = short.values.criterion("cross_combination").unwrap();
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
    let short = Short::new();
    if common::yade() {
        short.umf_against_native("yade", "native");
    } else {
        short.verified("native", "native");
    }
}

#[test]
fn native_openfoam_has_the_native_umf() {
    let short = Short::new();
    if common::openfoam() {
        short.umf_against_native("native", "openfoam");
    } else {
        short.verified("native", "native");
    }
}
