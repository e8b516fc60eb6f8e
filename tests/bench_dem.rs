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

/// `--packing random --threads 2 --json`: one line of JSON with the headline figures,
/// YADE timed with the same two threads on the same poured packing, and the native
/// engine's peak heap per particle (counted by the binary's allocator).
#[test]
fn bench_dem_json_line_on_a_random_packing_with_two_threads() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "bench",
            "dem",
            "--packing",
            "random",
            "--particles",
            "300",
            "--steps",
            "20",
            "--threads",
            "2",
            "--json",
        ])
        .output()
        .expect("yadefoam runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.trim_end().lines().count(), 1, "one line: {stdout}");
    let r: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(r["packing"], "random");
    assert_eq!(r["threads"], 2);
    assert_eq!(r["particles"], 300);
    let native = r["native_particle_steps_per_s"].as_f64().unwrap();
    assert!(native > 0.0);
    // A sphere's own arrays alone take ~190 B; a packing with its contacts takes more,
    // and nothing near a megabyte per particle once the fixed costs are shared by 300.
    let bytes = r["native_peak_bytes_per_particle"].as_f64().unwrap();
    assert!(
        (190.0..1e6).contains(&bytes),
        "peak bytes per particle {bytes}"
    );
    match r["yade_particle_steps_per_s"].as_f64() {
        Some(yade) => {
            common::record_external("YADE (bench dem, random packing)");
            let ratio = r["ratio"].as_f64().unwrap();
            assert!((ratio - native / yade).abs() <= 1e-9 * ratio);
        }
        None => {
            assert!(r["ratio"].is_null());
            common::part_not_run("bench dem --packing random: YADE part", "not timed");
        }
    }
}

/// Out-of-range options are refused before anything runs.
#[test]
fn bench_dem_refuses_out_of_range_options() {
    for args in [
        &["--particles", "0"][..],
        &["--particles", "2000000"][..],
        &["--threads", "0"][..],
        &["--packing", "hexagonal"][..],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .args(["bench", "dem", "--no-yade"])
            .args(args)
            .output()
            .expect("yadefoam runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            err.contains(args[0]) || err.contains("hexagonal"),
            "{args:?}: {err}"
        );
    }
}

/// The native engine's heap stays below 512 bytes per particle (issue target at 10⁶
/// spheres; the share of the walls and the grid is no larger at 8,000, measured 506 B):
/// the state (149 B: six vectors, three scalars, material and flag; no list of zero
/// external forces in a dry run), one 88 B slot per candidate pair (≈ 3.3 per particle
/// on the lattice) with its 8 B pair, the neighbour lists' reference positions and grid.
/// Heap counts do not depend on the machine's speed: the same packing gives the same
/// bytes, so the bound is exact and a slot or array added per particle fails it.
#[test]
fn native_peak_heap_per_particle_is_below_512_bytes() {
    let r = common::yadefoam_json(&[
        "bench",
        "dem",
        "--particles",
        "8000",
        "--steps",
        "10",
        "--no-yade",
        "--json",
    ]);
    let bytes = r["native_peak_bytes_per_particle"]
        .as_f64()
        .expect("the binary counts its heap");
    assert!(bytes < 512.0, "{bytes} B per particle");
    assert!(
        bytes > 200.0,
        "{bytes} B per particle: the count lost the state"
    );
}
