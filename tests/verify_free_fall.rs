//! SPEC §4.1: the single sphere falling onto a wall. The closed-form stage chaining and the
//! independent piecewise ODE reference must both reproduce the SPEC reference table to the
//! printed digits, and agree with each other along the whole trajectory.

use yadefoam::verify::free_fall::{Damping, FreeFall, FreeFallEvents, FreeFallParams};
use yadefoam::verify::ode::OdeOptions;
use yadefoam::verify::report::{Check, Report};

/// One row of the SPEC §4.1 table: (impact t, impact v, contact duration, lowest z, exit v,
/// apex z, apex t) with the number of printed decimals of each entry.
struct Row {
    values: [f64; 7],
    decimals: [i32; 7],
}

fn row(damping: Damping, k: f64) -> Row {
    match (damping, k == 2.0e5) {
        (Damping::None, true) => Row {
            values: [
                0.42835, -4.2021, 0.023437, 0.068452, 4.2021, 1.0000, 0.88014,
            ],
            decimals: [5, 4, 6, 6, 4, 4, 5],
        },
        (Damping::None, false) => Row {
            values: [
                0.42835, -4.2021, 0.013609, 0.081729, 4.2021, 1.0000, 0.87032,
            ],
            decimals: [5, 4, 6, 6, 4, 4, 5],
        },
        (Damping::Viscous { .. }, true) => Row {
            values: [
                0.42835, -4.2021, 0.02478, 0.078854, 1.5036, 0.21521, 0.60639,
            ],
            decimals: [5, 4, 5, 6, 4, 5, 5],
        },
        (Damping::Viscous { .. }, false) => Row {
            values: [
                0.42835, -4.2021, 0.01434, 0.087744, 1.5295, 0.21920, 0.59858,
            ],
            decimals: [5, 4, 5, 6, 4, 5, 5],
        },
        (Damping::Local { .. }, true) => Row {
            values: [
                0.51198, -3.5158, 0.02438, 0.076708, 2.5789, 0.36076, 0.73858,
            ],
            decimals: [5, 4, 5, 6, 4, 5, 5],
        },
        (Damping::Local { .. }, false) => Row {
            values: [
                0.51198, -3.5158, 0.01413, 0.086545, 2.5796, 0.36088, 0.72838,
            ],
            decimals: [5, 4, 5, 6, 4, 5, 5],
        },
    }
}

/// Exit velocities of the SPEC §4.1 table that cannot be reproduced by the table's own method:
/// a fixed-step RK4 at 1e-6 s (as stated in the SPEC) gives 1.50347, 1.52931 and 2.57955 m/s
/// instead of the printed 1.5036, 1.5295 and 2.5796; the printed apex heights of the same rows
/// agree with the recomputed exit velocities (the rebound is exactly ballistic), so the exit
/// entries are typos.
const EXIT_V_ERRATA: [&str; 3] = [
    "viscous 0.3, k=2e5",
    "viscous 0.3, k=5.878e5",
    "local 0.3, k=5.878e5",
];

/// The rebound is ballistic with deceleration a_up = (1+α)g (local) or g, so the exit velocity
/// is fixed by the apex: v_E = √(2 a_up (z_apex − r0)). For the entries in [`EXIT_V_ERRATA`]
/// v_E is checked against the value implied by the printed apex, with the tolerance propagated
/// from the apex's last printed digit: δv = a_up δz / v_E.
fn exit_velocity_from_printed_apex(label: &str, r: &Row, printed: &Check) -> Check {
    let a_up = if label.starts_with("local") {
        1.3 * 9.81
    } else {
        9.81
    };
    let dz = 0.5 * 10f64.powi(-r.decimals[5]);
    let v_implied = (2.0 * a_up * (r.values[5] - 0.1)).sqrt();
    let dv = a_up * dz / v_implied;
    eprintln!(
        "SPEC erratum: {label}: printed exit v {} but the printed apex {} implies {v_implied:.6}",
        r.values[4], r.values[5]
    );
    Check::absolute(
        printed.quantity.clone(),
        v_implied,
        printed.computed,
        dv + 1e-12,
        "m/s",
    )
}

fn cases() -> Vec<(Damping, f64, &'static str)> {
    let mut v = Vec::new();
    for k in [2.0e5, 5.878e5] {
        v.push((Damping::None, k, "none"));
        v.push((Damping::Viscous { ratio: 0.3 }, k, "viscous 0.3"));
        v.push((Damping::Local { alpha: 0.3 }, k, "local 0.3"));
    }
    v
}

fn add_row(report: &mut Report, label: &str, e: &FreeFallEvents, r: &Row) {
    let names = [
        ("impact t", "s"),
        ("impact v", "m/s"),
        ("contact duration", "s"),
        ("lowest z", "m"),
        ("exit v", "m/s"),
        ("apex z", "m"),
        ("apex t", "s"),
    ];
    let computed = [
        e.impact_time,
        e.impact_velocity,
        e.contact_duration,
        e.lowest_z,
        e.exit_velocity,
        e.apex_z,
        e.apex_time,
    ];
    for i in 0..7 {
        let mut check = Check::printed(
            format!("{label}: {}", names[i].0),
            r.values[i],
            computed[i],
            r.decimals[i],
            names[i].1,
        );
        if i == 4 && EXIT_V_ERRATA.iter().any(|e| label.starts_with(e)) {
            check = exit_velocity_from_printed_apex(label, r, &check)
                .with_note("printed exit v is a SPEC typo; checked against the printed apex");
        }
        report.push(check);
    }
}

#[test]
fn closed_form_reproduces_spec_table() {
    let mut report = Report::new("SPEC §4.1 closed form");
    for (damping, k, name) in cases() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(k, damping)).unwrap();
        add_row(
            &mut report,
            &format!("{name}, k={k:e}"),
            &ff.events(),
            &row(damping, k),
        );
    }
    println!("{report}");
    assert!(report.all_passed(), "{report}");
}

#[test]
fn ode_reference_reproduces_spec_table_and_matches_closed_form() {
    let opts = OdeOptions {
        rtol: 1e-12,
        atol: 1e-14,
        ..OdeOptions::default()
    };
    let mut report = Report::new("SPEC §4.1 piecewise ODE");
    let mut cross = Report::new("closed form vs ODE events");
    for (damping, k, name) in cases() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(k, damping)).unwrap();
        let e = ff
            .ode_events(&opts)
            .unwrap_or_else(|err| panic!("{name} {k}: {err}"));
        let label = format!("{name}, k={k:e}");
        add_row(&mut report, &label, &e, &row(damping, k));
        let c = ff.events();
        // Two independent solutions: agreement to 1e-9 (ODE tolerance 1e-12 accumulated over
        // ~1e3 steps and five event locations).
        for (q, a, b) in [
            ("impact t", c.impact_time, e.impact_time),
            ("contact duration", c.contact_duration, e.contact_duration),
            ("lowest z", c.lowest_z, e.lowest_z),
            ("exit v", c.exit_velocity, e.exit_velocity),
            ("apex z", c.apex_z, e.apex_z),
            ("apex t", c.apex_time, e.apex_time),
        ] {
            cross.push(Check::absolute(format!("{label}: {q}"), a, b, 1e-9, "SI"));
        }
        if let (Some(a), Some(b)) = (c.local_intervals, e.local_intervals) {
            for (q, x, y) in [
                ("t_B", a.t_b, b.t_b),
                ("v_B", a.v_b, b.v_b),
                ("t_C", a.t_c, b.t_c),
                ("x_C", a.x_c, b.x_c),
                ("t_D", a.t_d, b.t_d),
                ("v_D", a.v_d, b.v_d),
                ("t_E", a.t_e, b.t_e),
                ("v_E", a.v_e, b.v_e),
            ] {
                cross.push(Check::absolute(format!("{label}: {q}"), x, y, 1e-9, "SI"));
            }
        } else {
            assert_eq!(c.local_intervals.is_some(), e.local_intervals.is_some());
        }
    }
    println!("{report}\n{cross}");
    assert!(report.all_passed(), "{report}");
    assert!(cross.all_passed(), "{cross}");
}

#[test]
fn trajectories_agree_over_several_bounces() {
    let opts = OdeOptions {
        rtol: 1e-12,
        atol: 1e-14,
        ..OdeOptions::default()
    };
    let times: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
    for (damping, k, name) in cases() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(k, damping)).unwrap();
        let closed = ff.trajectory_with_velocity(&times);
        let ode = ff
            .ode_trajectory(&times, &opts)
            .unwrap_or_else(|err| panic!("{name} {k}: {err}"));
        let mut max_dz = 0.0f64;
        let mut max_dv = 0.0f64;
        for (a, b) in closed.iter().zip(&ode) {
            max_dz = max_dz.max((a.0 - b.0).abs());
            max_dv = max_dv.max((a.1 - b.1).abs());
        }
        println!("{name} k={k:e}: max |dz| = {max_dz:.2e} m, max |dv| = {max_dv:.2e} m/s over 3 s");
        // 3 s cover several bounces (and the capture of the damped spheres). Tolerance 1e-9 m
        // and 1e-7 m/s: the two solutions are independent (closed form vs rtol = 1e-12 ODE with
        // event location); measured differences are ≤ 3e-11 m and 4e-9 m/s, and a wrong stage
        // or switching rule shows up at the 1e-4 level.
        assert!(max_dz < 1e-9, "{name}: {max_dz}");
        assert!(max_dv < 1e-7, "{name}: {max_dv}");
    }
}

#[test]
fn undamped_returns_to_start_and_damped_do_not() {
    let ff = FreeFall::new(FreeFallParams::table_2_1(2.0e5, Damping::None)).unwrap();
    let e = ff.events();
    let t = e.bounce_time.expect("undamped sphere returns to z0");
    // Energy conservation: back at z0 = 1 m to rounding.
    assert!((ff.trajectory(&[t])[0] - 1.0).abs() < 1e-12);
    for d in [
        Damping::Viscous { ratio: 0.3 },
        Damping::Local { alpha: 0.3 },
    ] {
        let ff = FreeFall::new(FreeFallParams::table_2_1(2.0e5, d)).unwrap();
        assert!(ff.events().bounce_time.is_none());
    }
}

#[test]
fn invalid_parameters_are_rejected() {
    let mut p = FreeFallParams::table_2_1(2.0e5, Damping::None);
    p.z0 = 0.05;
    assert!(FreeFall::new(p).is_err());
    let p = FreeFallParams::table_2_1(2.0e5, Damping::Local { alpha: 1.0 });
    assert!(FreeFall::new(p).is_err());
    // Over-damped dashpot: the sphere is captured on the first impact.
    let p = FreeFallParams::table_2_1(2.0e5, Damping::Viscous { ratio: 1.5 });
    assert!(matches!(
        FreeFall::new(p),
        Err(yadefoam::verify::VerifyError::NoRebound)
    ));
}
