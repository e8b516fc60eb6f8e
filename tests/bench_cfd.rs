//! `yadefoam bench cfd` times the native PISO solver and porousIcoFoam on the same porous
//! box. Timing values are not checked (they depend on the machine's load); what is
//! checked is that both solvers did the same steps of the same problem — the same pressure
//! iterations per step and the same pressure field — and that the rates follow from the
//! wall times. Without OpenFOAM its part is reported as not timed (a failure when CI=true,
//! loudly SKIPPED otherwise).

mod common;

const CELLS: usize = 14;
const STEPS: u64 = 4;

/// The full report of `yadefoam bench cfd --cells CELLS --steps STEPS OPTIONS...`.
fn bench_cfd(options: &[&str]) -> serde_json::Value {
    let (cells, steps) = (CELLS.to_string(), STEPS.to_string());
    let mut args = vec!["bench", "cfd", "--cells", &cells, "--steps", &steps];
    args.extend_from_slice(options);
    common::yadefoam_json(&args)
}

/// On two threads (the native solver's matrix products and the pipelined sweeps of its
/// incomplete factorisations; the box's 14 × 14 planes are below the pipeline's size, so
/// 3D pipelining is tested in `cfd_linear_solvers`), against porousIcoFoam serial.
#[test]
fn bench_cfd_times_native_and_openfoam_on_the_same_box() {
    let r = bench_cfd(&["--threads", "2"]);
    let nc = CELLS.pow(3);
    assert_eq!(r["cells"], nc);
    assert_eq!(r["timed_steps"], STEPS - 1);
    let n = &r["native"];
    assert_eq!(n["threads"], 2);
    assert_eq!(n["converged"], true);
    let wall = n["wall_time_s"].as_f64().unwrap();
    let rate = n["cell_steps_per_s"].as_f64().unwrap();
    assert!(wall > 0.0);
    assert!((rate - nc as f64 * (STEPS - 1) as f64 / wall).abs() <= 1e-9 * rate);
    let iterations = n["p_iterations_per_step"].as_f64().unwrap();
    assert!(
        iterations >= 2.0,
        "{iterations} pressure iterations per step"
    );

    let f = &r["openfoam"];
    if let Some(reason) = f["not_timed"].as_str() {
        assert!(r["ratio"].is_null());
        common::part_not_run("bench cfd: porousIcoFoam part", reason);
        return;
    }
    common::record_external("OpenFOAM (bench cfd)");
    let f_wall = f["wall_time_s"].as_f64().unwrap();
    let f_rate = f["cell_steps_per_s"].as_f64().unwrap();
    assert!((f_rate - nc as f64 * (STEPS - 1) as f64 / f_wall).abs() <= 1e-9 * f_rate);
    // The same algorithm (PISO, DIC-PCG with OpenFOAM's normalised residual) on the same
    // matrices: the same iteration counts, and pressures equal to within what the stopping
    // test leaves (the case's p tolerance, 1e-10 of the normalised residual; measured 1e-13 of max|p|).
    assert_eq!(f["p_iterations_per_step"].as_f64().unwrap(), iterations);
    let dp = f["pressure_difference"].as_f64().unwrap();
    assert!(dp < 1e-9, "max|p_native − p_openfoam| / max|p| = {dp:e}");
    let ratio = r["ratio"].as_f64().unwrap();
    assert!((ratio - rate / f_rate).abs() <= 1e-9 * ratio);
}

/// porousIcoFoam on two MPI ranks (`--cfd-procs 2`: the box decomposed into two slabs):
/// the same problem, so the same pressure field to the solver tolerance. The iteration
/// counts may differ (each rank's DIC preconditions its own block) and are not compared;
/// the pressures are held to 1e-7 of max|p| (the p tolerance 1e-10 on the normalised
/// residual times the condition number of the 14³ Laplacian, ~1e2–1e3; measured 2.8e-13).
#[test]
fn bench_cfd_times_openfoam_on_two_ranks() {
    let r = bench_cfd(&["--cfd-procs", "2"]);
    let f = &r["openfoam"];
    if let Some(reason) = f["not_timed"].as_str() {
        common::part_not_run("bench cfd --cfd-procs 2: porousIcoFoam part", reason);
        return;
    }
    common::record_external("OpenFOAM (bench cfd --cfd-procs 2)");
    assert_eq!(f["procs"], 2);
    assert!(f["p_iterations_per_step"].as_f64().unwrap() >= 2.0, "{f}");
    let dp = f["pressure_difference"].as_f64().unwrap();
    assert!(dp < 1e-7, "max|p_native − p_openfoam| / max|p| = {dp:e}");
    assert!(f["cell_steps_per_s"].as_f64().unwrap() > 0.0);
}

/// Out-of-range options are refused before anything runs.
#[test]
fn bench_cfd_refuses_out_of_range_options() {
    for (args, key) in [
        (&["--cells", "1"][..], "--cells"),
        (&["--cells", "101"][..], "--cells"),
        (&["--steps", "1"][..], "--steps"),
        (&["--threads", "0"][..], "--threads"),
        (&["--cells", "4", "--cfd-procs", "5"][..], "--cfd-procs"),
        (&["--cfd-procs", "0"][..], "--cfd-procs"),
        (&["--set", "mesh.cells=[2,2,2]"][..], "--set"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .args(["bench", "cfd", "--no-openfoam"])
            .args(args)
            .output()
            .expect("yadefoam runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        assert!(err.contains(key), "{args:?}: {err}");
    }
}
