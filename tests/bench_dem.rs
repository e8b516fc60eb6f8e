//! `yadefoam bench dem` times the native DEM and YADE side by side on the same settled
//! packing and reports consistent figures. Timing values are not checked (they depend on
//! the machine's load); what is checked is that both engines ran the requested steps on the
//! same packing and that the rates and the speed-up follow from the wall times. Without
//! YADE the YADE part is reported as not timed (a failure when CI=true, loudly SKIPPED
//! otherwise).

mod common;

const PARTICLES: usize = 343;
const STEPS: u64 = 20;

#[test]
fn bench_dem_times_native_and_yade_on_the_same_packing() {
    let r = common::yadefoam_json(&[
        "bench",
        "dem",
        "--particles",
        &PARTICLES.to_string(),
        "--steps",
        &STEPS.to_string(),
    ]);
    assert_eq!(r["particles"], PARTICLES);
    assert_eq!(r["timed_steps"], STEPS);
    let wall = r["wall_time_s"].as_f64().unwrap();
    let rate = r["particle_steps_per_s"].as_f64().unwrap();
    assert!(wall > 0.0);
    assert!((rate - PARTICLES as f64 * STEPS as f64 / wall).abs() <= 1e-9 * rate);
    // A jammed packing: every sphere touches its lattice neighbours and the walls.
    let z = r["contacts_per_particle"].as_f64().unwrap();
    assert!(z > 4.0, "contacts per particle {z}");

    let y = &r["yade"];
    if let Some(reason) = y["not_timed"].as_str() {
        assert!(r["speedup_per_core"].is_null());
        common::part_not_run("bench dem: YADE part", reason);
        return;
    }
    common::record_external("YADE (bench dem)");
    assert_eq!(y["threads"], 1);
    assert_eq!(y["timed_steps"], STEPS);
    let y_wall = y["wall_time_s"].as_f64().unwrap();
    let y_rate = y["particle_steps_per_s"].as_f64().unwrap();
    assert!(y_wall > 0.0);
    assert!((y_rate - PARTICLES as f64 * STEPS as f64 / y_wall).abs() <= 1e-9 * y_rate);
    // The same packing: YADE starts from the native engine's settled state, so it finds
    // (nearly) the same contacts; ±10 % allows contacts that open or close at a gap of
    // the order of the settling residual.
    let yz = y["contacts_per_particle"].as_f64().unwrap();
    assert!(
        (yz - z).abs() <= 0.1 * z,
        "YADE {yz} vs native {z} contacts/particle"
    );
    let speedup = r["speedup_per_core"].as_f64().unwrap();
    assert!((speedup - rate / y_rate).abs() <= 1e-9 * speedup);
}
