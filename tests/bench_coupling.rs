//! `yadefoam bench coupling` runs every part for real and reports consistent figures.
//!
//! Timing values are not checked (they depend on the machine's load); what is checked is
//! that every part ran the requested steps REPEATS times, that the per-step figures and the
//! overheads follow from the wall times as documented, and that YADE/OpenFOAM and the two
//! mixed pairs were timed
//! (when CI=true it must be; otherwise a missing engine is reported loudly as SKIPPED).

mod common;

use serde_json::Value;

const STEPS: u64 = 10;

/// `difference`: the part is timed as the difference of two runs (file-based porousIcoFoam
/// with N steps minus 0 steps), which start-up jitter can make 0 at the test's small N.
fn check_part_with(
    part: &Value,
    name: &str,
    dem_steps: u64,
    repeats: usize,
    difference: bool,
) -> f64 {
    let wall = part["wall_time_s"].as_f64().unwrap();
    let samples: Vec<f64> = part["samples_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(samples.len(), repeats, "{name}");
    assert!(
        samples
            .iter()
            .all(|s| (*s > 0.0 || (difference && *s == 0.0)) && *s >= wall),
        "{name}: {samples:?}"
    );
    assert!(samples.contains(&wall), "{name}: the fastest sample");
    assert_eq!(part["fluid_steps"], STEPS, "{name}");
    assert_eq!(part["dem_steps"], dem_steps, "{name}");
    let per_step = part["per_fluid_step_ms"].as_f64().unwrap();
    assert!(
        (per_step - 1e3 * wall / STEPS as f64).abs() <= 1e-12 * per_step,
        "{name}"
    );
    wall
}

fn check_part(part: &Value, name: &str, dem_steps: u64, repeats: usize) -> f64 {
    check_part_with(part, name, dem_steps, repeats, false)
}

fn check_pair(pair: &Value, ndf: u64, repeats: usize) {
    let c = check_part(&pair["coupled"], "coupled", STEPS * ndf, repeats);
    let d = check_part(&pair["dem_alone"], "dem_alone", STEPS * ndf, repeats);
    let d1 = check_part(
        &pair["dem_alone_single_advance"],
        "dem_alone_single_advance",
        STEPS * ndf,
        repeats,
    );
    let f = check_part_with(&pair["cfd_alone"], "cfd_alone", 0, repeats, true);
    check_part(
        &pair["cfd_alone_through_backend"],
        "cfd_alone_through_backend",
        0,
        repeats,
    );
    check_part(&pair["exchange_alone"], "exchange_alone", 0, repeats);
    let overhead = pair["overhead"].as_f64().unwrap();
    assert!((overhead - (c / (d + f) - 1.0)).abs() < 1e-12);
    let o1 = pair["overhead_vs_single_advance"].as_f64().unwrap();
    assert!((o1 - (c / (d1 + f) - 1.0)).abs() < 1e-12);
}

#[test]
fn bench_coupling_times_every_part() {
    let r = common::yadefoam_json(&["bench", "coupling", "--steps", &STEPS.to_string()]);
    assert_eq!(r["case"], "upward_seepage");
    assert_eq!(r["particles"], 100);
    assert_eq!(r["cells"], 52);
    let ndf = r["ndf"].as_u64().unwrap();
    assert_eq!(ndf, 1);
    assert_eq!(r["native_native"]["dem"], "native");
    check_pair(
        &r["native_native"],
        ndf,
        yadefoam::bench_coupling::NATIVE_REPEATS,
    );
    let ext = &r["yade_openfoam"];
    if let Some(reason) = ext["not_timed"].as_str() {
        common::part_not_run("bench coupling: YADE/OpenFOAM part", reason);
        return;
    }
    common::record_external("YADE (bench coupling)");
    common::record_external("OpenFOAM (bench coupling)");
    assert_eq!(ext["dem"], "yade");
    assert_eq!(ext["cfd"], "openfoam");
    check_pair(ext, ndf, yadefoam::bench_coupling::REPEATS);
    // The mixed pairs (diagnostics): YADE + native fluid, native DEM + OpenFOAM.
    let mixed = r["mixed"].as_array().unwrap();
    assert_eq!(mixed.len(), 2);
    assert_eq!(
        (&mixed[0]["dem"], &mixed[0]["cfd"]),
        (&"yade".into(), &"native".into())
    );
    assert_eq!(
        (&mixed[1]["dem"], &mixed[1]["cfd"]),
        (&"native".into(), &"openfoam".into())
    );
    for m in mixed {
        check_pair(m, ndf, yadefoam::bench_coupling::REPEATS);
    }
    // The OpenFOAM start-up (0-step run) is measured and positive.
    assert!(ext["cfd_alone"]["startup_s"].as_f64().unwrap() > 0.0);
}
