//! The sinkhole repair scenes of SPEC §4.6: `reference/sinkhole_3d` (rock dumped from a bin
//! into an 8-plate funnel around a 1 m throat, plate angles 30°, 45° and 70°) and
//! `reference/sinkhole_2d` (plane-strain disks over a hopper throat of R = 1 m, the middle
//! wall removed). Each trial's outcome comes from the `throat` observer.
//!
//! The clear-cut sizes of the source: d_m/d_throat ≤ 0.2 always unstable and ≥ 0.6 always
//! stable (3D, every angle); r_min/R well below and above the median 0.429 (2D). The
//! unstable sizes used here are 0.25 (3D) and 0.15 (2D): every one of the 6 seeds of each
//! angle drained in the ensembles of README "Sinkhole ensembles", and 0.25 is cheaper to
//! run than 0.2 (fewer particles). A factor 2 on the contact stiffness (the case files'
//! choice, SPEC §4.6 [U]) must leave these outcomes unchanged, and YADE must reach the same
//! ones on the same case files.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

const D_M: &str = "dem.particles.random.0.diameter.uniform_ratio.mean";
const R_MIN: &str = "dem.particles.random.0.radius.gaussian_ratio.min";

/// The `results` of one run of `case` on `dem` with `sets`.
fn trial(case: &str, dem: &str, sets: &[String], out: &Path) -> Value {
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    common::run(case, dem, "native", &sets, out);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["results"].clone()
}

fn assert_outcome(r: &Value, stable: bool, what: &str) {
    assert_eq!(r["stable"], stable, "{what}: {r}");
    // Unstable: everything drained, or grains still trickling through at the hard limit
    // (the shallow 30° plates drain the last of the fill slowly).
    let by = r["decided_by"].as_str().unwrap();
    if stable {
        assert_eq!(by, "arch", "{what}: {r}");
    } else {
        assert!(by == "all passed" || by == "time limit", "{what}: {r}");
    }
    let passed = r["particles_passed"].as_u64().unwrap();
    if stable {
        // An arch over the throat lets a few grains through before it forms.
        assert!(passed <= 10, "{what}: {passed} passed: {r}");
    } else {
        assert!(passed >= 50, "{what}: only {passed} passed: {r}");
    }
    assert!(r["throat_rule"]
        .as_str()
        .unwrap()
        .contains("slower than 0.01 m/s"));
}

#[test]
fn funnel_small_rock_drains_and_large_rock_arches_at_every_angle() {
    let dir = tempfile::tempdir().unwrap();
    for angle in [30, 45, 70] {
        for (d_m, stable) in [(0.25, false), (0.6, true)] {
            let sets = vec![
                format!("dem.walls.0.angle_deg={angle}"),
                format!("{D_M}={d_m}"),
            ];
            let out = dir.path().join(format!("a{angle}_{d_m}"));
            let r = trial("sinkhole_3d", "native", &sets, &out);
            assert_outcome(&r, stable, &format!("{angle}° funnel, d_m = {d_m}"));
        }
    }
}

#[test]
fn hopper_small_disks_drain_and_large_ones_arch() {
    let dir = tempfile::tempdir().unwrap();
    for (r_min, stable) in [(0.15, false), (0.6, true)] {
        let out = dir.path().join(format!("r{r_min}"));
        let r = trial("sinkhole_2d", "native", &[format!("{R_MIN}={r_min}")], &out);
        assert_outcome(&r, stable, &format!("2D hopper, r_min = {r_min} m"));
        // The fill settled on the middle wall before it was removed (Step 1): R below the
        // case's settle.tolerance = 0.02.
        assert!(r["settling"]["ratio"].as_f64().unwrap() < 0.02, "{r}");
    }
}

/// SPEC §4.6 gives no stiffness: the case files choose kn = 1e7 N/m. Doubling it (the time
/// step stays below the critical one) keeps every clear-cut outcome.
#[test]
fn doubling_the_stiffness_keeps_the_clear_cut_outcomes() {
    let dir = tempfile::tempdir().unwrap();
    for (case, key, small, what) in [
        ("sinkhole_3d", D_M, 0.25, "70° funnel, 2 kn, d_m"),
        ("sinkhole_2d", R_MIN, 0.15, "2D hopper, 2 kn, r_min"),
    ] {
        for (value, stable) in [(small, false), (0.6, true)] {
            let sets = vec![format!("{key}={value}"), "dem.contact.kn=2e7".into()];
            let out = dir.path().join(format!("{case}_{value}"));
            let r = trial(case, "native", &sets, &out);
            assert_outcome(&r, stable, &format!("{what} = {value}"));
        }
    }
}

/// The same case files on YADE (funnel and bin as facets and boxes, the plane-strain
/// layer with YADE's blocked DOFs): the same clear-cut outcomes. The draining trials use a
/// smaller fill (63 and 40 grains instead of several hundred: YADE steps them about 50
/// times slower than the native engine); the native engine runs the same fill beside it.
#[test]
fn yade_reaches_the_same_clear_cut_outcomes() {
    if !common::yade() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let trials: Vec<(&str, Vec<String>, bool)> = vec![
        ("sinkhole_3d", vec![format!("{D_M}=0.6")], true),
        (
            "sinkhole_3d",
            vec![
                format!("{D_M}=0.25"),
                "dem.particles.random.0.solid_fraction=0.06".into(),
            ],
            false,
        ),
        ("sinkhole_2d", vec![format!("{R_MIN}=0.6")], true),
        (
            "sinkhole_2d",
            vec![
                format!("{R_MIN}=0.2"),
                "dem.particles.random.0.area_fraction=0.1".into(),
            ],
            false,
        ),
    ];
    for (k, (case, sets, stable)) in trials.iter().enumerate() {
        for dem in ["native", "yade"] {
            let r = trial(case, dem, sets, &dir.path().join(format!("{k}_{dem}")));
            let what = format!("{case} {sets:?} on {dem}");
            assert_eq!(r["stable"], *stable, "{what}: {r}");
            if !stable {
                assert_eq!(r["decided_by"], "all passed", "{what}: {r}");
            }
        }
    }
}

/// `--repeats` without `--seed-key` on a case with one random fill gives each run its own
/// assembly (the fill's seed), instead of repeating one run.
#[test]
fn a_sweep_of_the_funnel_repeats_with_new_assemblies() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["sweep", "sinkhole_3d", "--param"])
        .arg(format!("{D_M}=0.6:0.6:0.1"))
        .args(["--repeats", "2", "--jobs", "2", "--fit", "stable", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("dem.particles.random.0.seed"), "{err}");
    let series = |k: usize| {
        std::fs::read_to_string(out.join("runs").join(format!("{k:05}")).join("series.csv"))
            .unwrap()
    };
    assert_ne!(series(0), series(1), "two repeats ran the same assembly");
}

/// `yadefoam verify sinkhole_3d sinkhole_2d` (the short version: the clear-cut sizes, two
/// seeds each, every funnel angle) passes and writes its reports and the ensembles' runs.
#[test]
fn the_short_verification_of_both_scenes_passes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("verify");
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["verify", "sinkhole_3d", "sinkhole_2d", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    let report = |case: &str| -> Value {
        let f = std::fs::read_dir(out.join(case))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .find(|p| p.extension().is_some_and(|x| x == "json"))
            .unwrap_or_else(|| panic!("no report of {case}"));
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    // 3 angles x (always unstable, always stable); the hopper's two.
    assert_eq!(report("sinkhole_3d")["checks"].as_array().unwrap().len(), 6);
    assert_eq!(report("sinkhole_2d")["checks"].as_array().unwrap().len(), 2);
    assert!(out.join("sinkhole_3d/funnel_30/runs.csv").exists());
}

/// What a user changes first on the funnel — another angle, more or fewer plates, a
/// lighter or smoother rock, no damping, a wider throat — runs to an outcome with the
/// case's defaults; what cannot run is refused before it starts, naming the key.
#[test]
fn a_new_users_first_changes_run_or_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    for (k, set) in [
        "dem.walls.0.angle_deg=20",
        "dem.walls.0.angle_deg=90",
        "dem.walls.0.plates=4",
        "dem.walls.0.plates=16",
        "dem.materials.0.density=1000",
        "dem.contact.friction_pp_deg=10",
        "dem.damping.ratio=0",
        "dem.walls.0.throat_diameter=2.0",
    ]
    .iter()
    .enumerate()
    {
        let r = trial(
            "sinkhole_3d",
            "native",
            &[set.to_string()],
            &dir.path().join(k.to_string()),
        );
        assert!(r["stable"].is_boolean(), "{set}: {r}");
        assert!(r["decided_by"].is_string(), "{set}: {r}");
    }
    for (set, key) in [
        ("dem.walls.0.angle_deg=0", "dem.walls[0].angle_deg"),
        ("dem.walls.0.plates=2", "dem.walls[0].plates"),
        // d_min = 0.04 m: the critical step sqrt(m_min/kn) = 9.4e-5 s < dt.
        (
            "dem.particles.random.0.diameter.uniform_ratio.mean=0.05",
            "dem.dt",
        ),
        (
            "observe.throat.catchment_radius=0.1",
            "observe.throat.catchment_radius",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["run", "sinkhole_3d", "--set", set, "--out"])
            .arg(dir.path().join("refused"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key), "{set}: {err}");
        assert!(!dir.path().join("refused").join("summary.json").exists());
    }
}
