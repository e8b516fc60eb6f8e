//! SPEC §4.2: two stacked spheres between two walls. The Dormand–Prince reference must
//! reproduce the SPEC tables (equilibrium, modal frequencies, the time table; from
//! `reference/two_particle/`) to the printed digits.

use yadefoam::verify::ode::OdeOptions;
use yadefoam::verify::reference_files::{Printed, ReferenceTable, ReferenceValues};
use yadefoam::verify::report::{Check, Report};
use yadefoam::verify::two_particle::{Damping, TwoParticle, TwoParticleParams};

/// A row of `reference/two_particle/reference.csv`: densities (lower, upper), time (inf for
/// the equilibrium) and the printed (z1, z2).
struct Row {
    case: String,
    densities: (f64, f64),
    t: f64,
    z: [Printed; 2],
}

fn table() -> Vec<Row> {
    let t = ReferenceTable::load("two_particle").unwrap();
    t.rows()
        .map(|r| Row {
            case: r.text("case").unwrap().to_string(),
            densities: (
                r.number("lower_density").unwrap(),
                r.number("upper_density").unwrap(),
            ),
            t: r.number("t_s").unwrap(),
            z: [r.printed("z1_m").unwrap(), r.printed("z2_m").unwrap()],
        })
        .collect()
}

/// A printed value of `reference/two_particle/reference.toml`: (value, decimals).
fn printed(values: &ReferenceValues, key: &str) -> (f64, i32) {
    let v = values.value(key).unwrap();
    (v.value, v.decimals.expect("printed decimals"))
}

#[test]
fn equilibrium_and_modes_match_spec() {
    let mut r = Report::new("SPEC §4.2 equilibrium and modes");
    let values = ReferenceValues::load("two_particle").unwrap();
    let rows = table();
    let equilibria: Vec<&Row> = rows.iter().filter(|r| r.case == "equilibrium").collect();
    assert_eq!(equilibria.len(), 2, "both density orders");
    for row in equilibria {
        let (lo, up) = row.densities;
        let tp = TwoParticle::new(TwoParticleParams::spec_4_2(lo, up, Damping::None)).unwrap();
        let e = tp.equilibrium();
        for (k, zk) in row.z.iter().enumerate() {
            r.push(Check::printed(
                format!("{lo}/{up} equilibrium z{}", k + 1),
                zk.value,
                e[k],
                zk.decimals,
                "m",
            ));
        }
        // At equilibrium the unbalanced forces vanish (checks the linear solve itself).
        let f = tp.contact_forces(e);
        let p = tp.params();
        let res1 = -p.m1 * p.g - f[1] + f[0];
        let res2 = -p.m2 * p.g + f[1] - f[2];
        assert!(res1.abs() < 1e-9 && res2.abs() < 1e-9, "{res1} {res2}");
        let w = tp.modal_frequencies();
        let tau = [
            2.0 * std::f64::consts::PI / w[0],
            2.0 * std::f64::consts::PI / w[1],
        ];
        for (key, name, computed, unit) in [
            ("omega_1", "ω1", w[0], "rad/s"),
            ("omega_2", "ω2", w[1], "rad/s"),
            ("period_1", "period 1", tau[0], "s"),
            ("period_2", "period 2", tau[1], "s"),
        ] {
            let (value, decimals) = printed(&values, key);
            r.push(Check::printed(
                format!("{lo}/{up} {name}"),
                value,
                computed,
                decimals,
                unit,
            ));
        }
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn time_table_matches_spec() {
    let rows = table();
    let timed: Vec<&Row> = rows.iter().filter(|r| r.case != "equilibrium").collect();
    let (lo, up) = timed[0].densities;
    let mut r = Report::new(format!("SPEC §4.2 time table (lower {lo}, upper {up})"));
    let mut cases: Vec<&str> = timed.iter().map(|r| r.case.as_str()).collect();
    cases.dedup();
    assert_eq!(cases.len(), 3, "three damping variants: {cases:?}");
    for name in cases {
        let damping =
            Damping::from_name(name).expect("a damping of reference/two_particle/reference.csv");
        let rows: Vec<&&Row> = timed.iter().filter(|r| r.case == name).collect();
        assert!(rows.iter().all(|r| r.densities == (lo, up)));
        let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let tp = TwoParticle::new(TwoParticleParams::spec_4_2(lo, up, damping)).unwrap();
        let z = tp.trajectory(&times).unwrap();
        for (i, row) in rows.iter().enumerate() {
            for (k, zk) in row.z.iter().enumerate() {
                r.push(Check::printed(
                    format!("{name} z{}({})", k + 1, row.t),
                    zk.value,
                    z[i][k],
                    zk.decimals,
                    "m",
                ));
            }
        }
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn contacts_stay_closed_and_damped_runs_settle() {
    let times: Vec<f64> = (0..=2000).map(|i| i as f64 * 5e-4).collect();
    for lo_up in [(5200.0, 2600.0), (2600.0, 5200.0)] {
        for damping in [
            Damping::None,
            Damping::Viscous { ratio: 0.3 },
            Damping::Local { alpha: 0.3 },
        ] {
            let tp =
                TwoParticle::new(TwoParticleParams::spec_4_2(lo_up.0, lo_up.1, damping)).unwrap();
            let z = tp.trajectory(&times).unwrap();
            for zi in &z {
                let f = tp.contact_forces(*zi);
                assert!(
                    f.iter().all(|&x| x > 0.0),
                    "{damping:?} contact opened: {f:?}"
                );
            }
            let eq = tp.equilibrium();
            let last = z.last().unwrap();
            let dev = (last[0] - eq[0]).abs().max((last[1] - eq[1]).abs());
            if matches!(damping, Damping::None) {
                // Undamped: keeps vibrating with the initial amplitude (mm scale).
                assert!(dev > 1e-4, "undamped run came to rest: {dev}");
            } else {
                // Damped: settled to equilibrium within 1 µm after 1 s (≈ 17 slow periods).
                assert!(dev < 1e-6, "{damping:?}: {dev}");
            }
        }
    }
}

#[test]
fn trajectory_is_independent_of_grid_order_and_tolerance() {
    let tp = TwoParticle::new(TwoParticleParams::spec_4_2(
        5200.0,
        2600.0,
        Damping::Local { alpha: 0.3 },
    ))
    .unwrap();
    let shuffled = [0.2, 0.01, 0.1, 0.05, 0.02];
    let a = tp.trajectory(&shuffled).unwrap();
    let tight = OdeOptions {
        rtol: 1e-13,
        atol: 1e-15,
        ..OdeOptions::default()
    };
    let b = tp.trajectory_with_velocity(&shuffled, &tight).unwrap();
    for (x, y) in a.iter().zip(&b) {
        // Default (1e-11) vs tight (1e-13) tolerance: agreement to 1e-10 m shows the default is
        // converged far below the printed 1e-6 m.
        assert!((x[0] - y[0]).abs() < 1e-10 && (x[1] - y[1]).abs() < 1e-10);
    }
}
