//! YADE free fall against closed-form leap-frog trajectories (SPEC §3.5, §3.6, §4.1),
//! for every first-step mode and local-damping variant, before the sphere reaches the
//! wall. With the half-kick start (`FirstStepMode::Yade`) leap-frog is exact for a
//! constant acceleration, so z_n equals the continuous z0 − ½ a t_n² there; the full-kick
//! starts have their own exact discrete forms. Tolerance: 1e-12 relative (the rounding
//! accumulated over ~430 additions is ~1e-13).

mod yade_common;

use nalgebra::Vector3;
use yade_common::*;
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::DemBackend;
use yadefoam::dem::setup::{FirstStepMode, LocalDampingVelocity};

const Z0: f64 = 1.0;
const TOL: f64 = 1e-12;

/// Closed-form (z_n, v_n) of step n ≥ 1: (velocity increment of step 1, of later steps).
fn discrete(n: u64, dt: f64, first_dv: f64, dv: f64) -> (f64, f64) {
    // v_1 = first_dv, v_k = first_dv + (k-1) dv; z_n = z0 + dt Σ_{k=1..n} v_k
    let nf = n as f64;
    let v = first_dv + (nf - 1.0) * dv;
    let z = Z0 + dt * (nf * first_dv + dv * nf * (nf - 1.0) / 2.0);
    (z, v)
}

/// One free-fall run: first-step mode, local damping α (lagged sign or not), the
/// expected velocity increments of step 1 and of later steps, and an upward external
/// force as a fraction of the weight.
struct Case {
    label: &'static str,
    mode: FirstStepMode,
    local: f64,
    lagged: bool,
    first_dv: f64,
    dv: f64,
    lift: f64,
}

const DT: f64 = 1e-3;

fn run_case(opts: &yadefoam::backends::yade::YadeOptions, case: Case) {
    let Case {
        label,
        mode,
        local,
        lagged,
        first_dv,
        dv,
        lift,
    } = case;
    let dt = DT;
    let mut d = damping(0.3, local);
    if lagged {
        d.local_velocity = LocalDampingVelocity::Lagged;
    }
    let setup = single_sphere(dt, mode, d);
    let dir = tempfile::tempdir().unwrap();
    let mut dem = YadeDem::start_with(&setup, dir.path(), opts).unwrap();
    let force = vec![Vector3::new(0.0, 0.0, lift * setup.mass(0) * G)];
    let mut n = 0u64;
    let mut checked = 0;
    loop {
        // one step per exchange at first, then batches of 7 (forces held over a batch)
        let k = if n < 50 { 1 } else { 7 };
        let (z_next, _) = discrete(n + k, dt, first_dv, dv);
        if z_next <= R0 + 1e-3 {
            break;
        }
        dem.advance(k, &force).unwrap();
        n += k;
        assert_eq!(dem.steps_done(), n);
        assert!(
            (dem.time() - n as f64 * dt).abs() <= TOL * n as f64 * dt,
            "{label}: time"
        );
        let (z, v) = discrete(n, dt, first_dv, dv);
        let p = dem.positions()[0];
        let u = dem.velocities()[0];
        assert!(
            ((p.z - z) / z).abs() <= TOL,
            "{label}: step {n}: z = {} vs closed form {z}",
            p.z
        );
        assert!(
            ((u.z - v) / v).abs() <= TOL,
            "{label}: step {n}: v = {} vs closed form {v}",
            u.z
        );
        assert_eq!((p.x, p.y, u.x, u.y), (0.0, 0.0, 0.0, 0.0), "{label}");
        assert_eq!(dem.stats().contacts, 0, "{label}: contact before impact");
        checked += 1;
    }
    assert!(checked > 50, "{label}: only {checked} states checked");
    dem.finish().unwrap();
}

#[test]
fn free_fall_matches_closed_form_for_every_first_step_mode() {
    let Some(opts) = yade_or_skip("free_fall_matches_closed_form_for_every_first_step_mode") else {
        return;
    };
    let a = -G * DT;
    // undamped: viscous damping does nothing in free flight
    run_case(
        &opts,
        Case {
            label: "yade",
            mode: FirstStepMode::Yade,
            local: 0.0,
            lagged: false,
            first_dv: a / 2.0,
            dv: a,
            lift: 0.0,
        },
    );
    run_case(
        &opts,
        Case {
            label: "leapfrog",
            mode: FirstStepMode::Leapfrog,
            local: 0.0,
            lagged: false,
            first_dv: a,
            dv: a,
            lift: 0.0,
        },
    );
    run_case(
        &opts,
        Case {
            label: "pfc",
            mode: FirstStepMode::Pfc,
            local: 0.0,
            lagged: false,
            first_dv: a,
            dv: a,
            lift: 0.0,
        },
    );
    // external upward force of half the weight, held over each exchange
    run_case(
        &opts,
        Case {
            label: "yade+force",
            mode: FirstStepMode::Yade,
            local: 0.0,
            lagged: false,
            first_dv: a / 4.0,
            dv: a / 2.0,
            lift: 0.5,
        },
    );
}

#[test]
fn free_fall_with_local_damping_matches_closed_form() {
    let Some(opts) = yade_or_skip("free_fall_with_local_damping_matches_closed_form") else {
        return;
    };
    let a = -G * DT;
    let ad = (1.0 - 0.3) * a; // moving down: −(1−α)g (SPEC §3.5)
                              // predicted velocity (YADE 2023): damping acts from step 1
    run_case(
        &opts,
        Case {
            label: "yade/predicted",
            mode: FirstStepMode::Yade,
            local: 0.3,
            lagged: false,
            first_dv: ad / 2.0,
            dv: ad,
            lift: 0.0,
        },
    );
    run_case(
        &opts,
        Case {
            label: "leapfrog/predicted",
            mode: FirstStepMode::Leapfrog,
            local: 0.3,
            lagged: false,
            first_dv: ad,
            dv: ad,
            lift: 0.0,
        },
    );
    // PFC: step 1 undamped
    run_case(
        &opts,
        Case {
            label: "pfc/predicted",
            mode: FirstStepMode::Pfc,
            local: 0.3,
            lagged: false,
            first_dv: a,
            dv: ad,
            lift: 0.0,
        },
    );
    // lagged velocity: v0 = 0 so step 1 is undamped in every mode
    run_case(
        &opts,
        Case {
            label: "yade/lagged",
            mode: FirstStepMode::Yade,
            local: 0.3,
            lagged: true,
            first_dv: a / 2.0,
            dv: ad,
            lift: 0.0,
        },
    );
    run_case(
        &opts,
        Case {
            label: "leapfrog/lagged",
            mode: FirstStepMode::Leapfrog,
            local: 0.3,
            lagged: true,
            first_dv: a,
            dv: ad,
            lift: 0.0,
        },
    );
}

#[test]
fn first_step_reproduces_the_app_2c_table() {
    // SPEC §3.6: Δt = 2e-3 s, y0 = 1 m; PFC (full kick) and YADE-2009 (half kick) values.
    let Some(opts) = yade_or_skip("first_step_reproduces_the_app_2c_table") else {
        return;
    };
    for (mode, v1, z1) in [
        (FirstStepMode::Pfc, -1.962e-2, 0.99996076),
        (FirstStepMode::Yade, -9.81e-3, 0.99998038),
        (FirstStepMode::Leapfrog, -1.962e-2, 0.99996076),
    ] {
        let setup = single_sphere(2e-3, mode, damping(0.0, 0.3));
        let dir = tempfile::tempdir().unwrap();
        let mut dem = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
        dem.advance(1, &[]).unwrap();
        let (z, v) = (dem.positions()[0].z, dem.velocities()[0].z);
        // Pfc suppresses damping in step 1; Yade and Leapfrog apply α = 0.3 (×0.7).
        let f = if mode == FirstStepMode::Pfc { 1.0 } else { 0.7 };
        let (v_want, z_want) = (f * v1, 1.0 - f * (1.0 - z1));
        assert!(
            ((v - v_want) / v_want).abs() < 1e-12,
            "{mode:?}: v1 = {v}, want {v_want}"
        );
        assert!(
            ((z - z_want) / z_want).abs() < 1e-12,
            "{mode:?}: z1 = {z}, want {z_want}"
        );
        dem.finish().unwrap();
    }
}
