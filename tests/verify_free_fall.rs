//! SPEC §4.1: the single sphere falling onto a wall. The closed-form stage chaining and the
//! independent piecewise ODE reference must both reproduce the SPEC reference table
//! (`reference/free_fall/reference.csv`) to the printed digits, and agree with each other
//! along the whole trajectory.

use yadefoam::verify::free_fall::{Damping, FreeFall, FreeFallEvents, FreeFallParams};
use yadefoam::verify::ode::OdeOptions;
use yadefoam::verify::reference_files::{Printed, ReferenceTable};
use yadefoam::verify::report::{Check, Report};

/// The SPEC §4.1 table (`reference/free_fall/reference.csv`): columns compared, with the
/// name and unit of each check.
const COLUMNS: [(&str, &str, &str); 7] = [
    ("impact_time_s", "impact t", "s"),
    ("impact_velocity_m_s", "impact v", "m/s"),
    ("contact_duration_s", "contact duration", "s"),
    ("lowest_z_m", "lowest z", "m"),
    ("exit_velocity_m_s", "exit v", "m/s"),
    ("apex_z_m", "apex z", "m"),
    ("apex_time_s", "apex t", "s"),
];

/// One row of the table: the case and its printed values (with their digits), and which of
/// them the reference file marks as typos of the source.
struct Row {
    damping: Damping,
    k: f64,
    label: String,
    values: [Printed; 7],
    typo: [bool; 7],
}

fn table() -> Vec<Row> {
    let t = ReferenceTable::load("free_fall").unwrap();
    let rows: Vec<Row> = t
        .rows()
        .map(|r| {
            let name = r.text("damping").unwrap();
            let k = r.number("k_N_per_m").unwrap();
            Row {
                damping: Damping::from_name(name)
                    .expect("a damping of reference/free_fall/reference.csv"),
                k,
                label: format!("{}, k={k:e}", name.replace('_', " ")),
                values: COLUMNS.map(|(c, ..)| r.printed(c).unwrap()),
                typo: COLUMNS.map(|(c, ..)| r.is_typo(c)),
            }
        })
        .collect();
    assert_eq!(rows.len(), 6, "three dampings x two stiffnesses");
    rows
}

/// The rebound is ballistic with deceleration a_up = (1+α)g (local) or g, so the exit velocity
/// is fixed by the apex: v_E = √(2 a_up (z_apex − r0)). For an entry the reference file marks
/// as a typo (a fixed-step RK4 at 1e-6 s, as stated in the SPEC, gives 1.50347, 1.52931 and
/// 2.57955 m/s instead of the printed 1.5036, 1.5295 and 2.5796; the printed apex heights of
/// the same rows agree with the recomputed exit velocities) v_E is checked against the value
/// implied by the printed apex, with the tolerance propagated from the apex's last printed
/// digit: δv = a_up δz / v_E.
fn exit_velocity_from_printed_apex(r: &Row, printed: &Check) -> Check {
    let p = FreeFallParams::table_2_1(r.k, r.damping);
    let a_up = match r.damping {
        Damping::Local { alpha } => (1.0 + alpha) * p.g,
        _ => p.g,
    };
    let apex = r.values[5];
    let dz = 0.5 * 10f64.powi(-apex.decimals);
    let v_implied = (2.0 * a_up * (apex.value - p.r0)).sqrt();
    let dv = a_up * dz / v_implied;
    eprintln!(
        "SPEC erratum: {}: printed exit v {} but the printed apex {} implies {v_implied:.6}",
        r.label, r.values[4].value, apex.value
    );
    Check::absolute(
        printed.quantity.clone(),
        v_implied,
        printed.computed,
        dv + 1e-12,
        "m/s",
    )
}

fn add_row(report: &mut Report, e: &FreeFallEvents, r: &Row) {
    let computed = [
        e.impact_time,
        e.impact_velocity,
        e.contact_duration,
        e.lowest_z,
        e.exit_velocity,
        e.apex_z,
        e.apex_time,
    ];
    for (i, (_, name, unit)) in COLUMNS.iter().enumerate() {
        let mut check = Check::printed(
            format!("{}: {name}", r.label),
            r.values[i].value,
            computed[i],
            r.values[i].decimals,
            *unit,
        );
        if r.typo[i] {
            assert_eq!(i, 4, "only exit velocities have a rule for their typos");
            check = exit_velocity_from_printed_apex(r, &check)
                .with_note("printed exit v is a SPEC typo; checked against the printed apex");
        }
        report.push(check);
    }
}

/// ODE tolerances of the independent reference, far below the printed digits.
fn tight() -> OdeOptions {
    OdeOptions {
        rtol: 1e-12,
        atol: 1e-14,
        ..OdeOptions::default()
    }
}

#[test]
fn closed_form_reproduces_spec_table() {
    let mut report = Report::new("SPEC §4.1 closed form");
    for row in table() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(row.k, row.damping)).unwrap();
        add_row(&mut report, &ff.events(), &row);
    }
    println!("{report}");
    assert!(report.all_passed(), "{report}");
}

#[test]
fn ode_reference_reproduces_spec_table_and_matches_closed_form() {
    let opts = tight();
    let mut report = Report::new("SPEC §4.1 piecewise ODE");
    let mut cross = Report::new("closed form vs ODE events");
    for row in table() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(row.k, row.damping)).unwrap();
        let e = ff
            .ode_events(&opts)
            .unwrap_or_else(|err| panic!("{}: {err}", row.label));
        let label = &row.label;
        add_row(&mut report, &e, &row);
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
    let opts = tight();
    let times: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
    for row in table() {
        let ff = FreeFall::new(FreeFallParams::table_2_1(row.k, row.damping)).unwrap();
        let name = &row.label;
        let closed = ff.trajectory_with_velocity(&times);
        let ode = ff
            .ode_trajectory(&times, &opts)
            .unwrap_or_else(|err| panic!("{name}: {err}"));
        let mut max_dz = 0.0f64;
        let mut max_dv = 0.0f64;
        for (a, b) in closed.iter().zip(&ode) {
            max_dz = max_dz.max((a.0 - b.0).abs());
            max_dv = max_dv.max((a.1 - b.1).abs());
        }
        println!("{name}: max |dz| = {max_dz:.2e} m, max |dv| = {max_dv:.2e} m/s over 3 s");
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
