//! The fluidized bed (`reference/fluidized_bed/`, `src/verify/fluidized_bed.rs`): the CI
//! version on the native engines passes its checks (fixed-bed pressure drop against
//! Ergun, fluidized drop against the bed's buoyant weight, U_mf; tolerances and their
//! reasons in `reference/fluidized_bed/reference.toml`), writes its plot and the bed
//! results into `summary.json`; and the checks fail on a curve that is off.

use std::path::Path;

use yadefoam::verify::cases::{run_case, Ctx};
use yadefoam::verify::fluidized_bed::{self as fb, BedMaterial};

#[test]
fn native_ci_version_follows_ergun_then_carries_the_bed() {
    let dir = tempfile::tempdir().unwrap();
    let ctx = Ctx {
        out: dir.path().to_path_buf(),
        full: false,
        sets: Vec::new(),
    };
    let t = std::time::Instant::now();
    let reports = run_case("fluidized_bed", &ctx).unwrap();
    eprintln!(
        "fluidized_bed CI version: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    for r in &reports {
        println!("{r}");
        assert!(r.all_passed(), "{r}");
    }
    assert!(dir.path().join("fluidized_bed_fluidization.png").is_file());
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("run/summary.json")).unwrap(),
    )
    .unwrap();
    let r = &summary["results"];
    for k in [
        "bed_pressure_drop_pa",
        "bed_height_m",
        "bed_porosity",
        "bed_superficial_velocity_m_s",
        "bed_buoyant_weight_pa",
    ] {
        assert!(
            r[k].as_f64().is_some_and(f64::is_finite),
            "results.{k}: {r}"
        );
    }
    // The ramp's end value is held: the last row's u* is the ramp's `to`.
    assert_eq!(r["bed_superficial_velocity_m_s"].as_f64(), Some(0.02));
}

/// A synthetic run folder: `bed.csv` from Ergun × `factor` below the predicted U_mf and
/// the weight above, a `summary.json` with the weight.
fn synthetic_run(dir: &Path, material: &BedMaterial, factor: f64) {
    let (n, h, w) = (0.44, 0.015, 134.0);
    let umf = material.ergun_umf(n, h, w);
    let mut csv =
        String::from("t,superficial_velocity,pressure_drop,bed_height,porosity,top_height\n");
    for k in 0..=200 {
        // A slow ramp (20 s): the fluid's inertia is negligible (~0.1 Pa).
        let t = k as f64 * 0.1;
        let u = 2.0 * umf * t / 20.0;
        let dp = (factor * material.ergun(u, n, h)).min(w);
        csv.push_str(&format!("{t},{u},{dp},{h},{n},{h}\n"));
    }
    std::fs::write(dir.join("bed.csv"), csv).unwrap();
    std::fs::write(
        dir.join("summary.json"),
        format!("{{\"results\": {{\"bed_buoyant_weight_pa\": {w}}}}}"),
    )
    .unwrap();
}

#[test]
fn the_checks_can_fail() {
    let case = yadefoam::reference::load(fb::CASE, &fb::external_sets()).unwrap();
    let material = BedMaterial::of(&case).unwrap();
    let dir = tempfile::tempdir().unwrap();
    synthetic_run(dir.path(), &material, 1.0);
    let good = fb::verify_fluidization(dir.path(), &case, "synthetic").unwrap();
    assert!(good.all_passed(), "{good}");
    // 8 % above Ergun: the fixed-bed check fails (5 %).
    synthetic_run(dir.path(), &material, 1.08);
    let bad = fb::verify_fluidization(dir.path(), &case, "synthetic").unwrap();
    let failed: Vec<String> = bad.failures().iter().map(|c| c.quantity.clone()).collect();
    assert!(failed.iter().any(|q| q.starts_with("fixed bed")), "{bad}");
}
