//! SPEC §4.2: two stacked spheres between two walls. The Dormand–Prince reference must
//! reproduce the SPEC tables (equilibrium, modal frequencies, the time table) to the printed
//! digits.

use yadefoam::verify::ode::OdeOptions;
use yadefoam::verify::report::{Check, Report};
use yadefoam::verify::two_particle::{Damping, TwoParticle, TwoParticleParams};

const TIMES: [f64; 5] = [0.01, 0.02, 0.05, 0.10, 0.20];

/// SPEC §4.2 time table (primary case, lower 5200 / upper 2600): (z1, z2) per time, 6 decimals.
fn table(damping: Damping) -> [[f64; 2]; 5] {
    match damping {
        Damping::None => [
            [0.086182, 0.275725],
            [0.083497, 0.273907],
            [0.086506, 0.276254],
            [0.084572, 0.274091],
            [0.082326, 0.273872],
        ],
        Damping::Viscous { .. } => [
            [0.087362, 0.273486],
            [0.085299, 0.273317],
            [0.085789, 0.272719],
            [0.085683, 0.272553],
            [0.085777, 0.272622],
        ],
        Damping::Local { .. } => [
            [0.087087, 0.274555],
            [0.084298, 0.274723],
            [0.085363, 0.274402],
            [0.085596, 0.272032],
            [0.085757, 0.272702],
        ],
    }
}

#[test]
fn equilibrium_and_modes_match_spec() {
    let mut r = Report::new("SPEC §4.2 equilibrium and modes");
    for (lo, up, eq) in [
        (5200.0, 2600.0, [0.085776, 0.272621]),
        (2600.0, 5200.0, [0.085954, 0.272443]),
    ] {
        let tp = TwoParticle::new(TwoParticleParams::spec_4_2(lo, up, Damping::None)).unwrap();
        let e = tp.equilibrium();
        r.push(Check::printed(
            format!("{lo}/{up} equilibrium z1"),
            eq[0],
            e[0],
            6,
            "m",
        ));
        r.push(Check::printed(
            format!("{lo}/{up} equilibrium z2"),
            eq[1],
            e[1],
            6,
            "m",
        ));
        // At equilibrium the unbalanced forces vanish (checks the linear solve itself).
        let f = tp.contact_forces(e);
        let p = tp.params();
        let res1 = -p.m1 * p.g - f[1] + f[0];
        let res2 = -p.m2 * p.g + f[1] - f[2];
        assert!(res1.abs() < 1e-9 && res2.abs() < 1e-9, "{res1} {res2}");
        let w = tp.modal_frequencies();
        r.push(Check::printed(
            format!("{lo}/{up} ω1"),
            107.90,
            w[0],
            2,
            "rad/s",
        ));
        r.push(Check::printed(
            format!("{lo}/{up} ω2"),
            208.45,
            w[1],
            2,
            "rad/s",
        ));
        let tau = [
            2.0 * std::f64::consts::PI / w[0],
            2.0 * std::f64::consts::PI / w[1],
        ];
        r.push(Check::printed(
            format!("{lo}/{up} period 1"),
            0.0582,
            tau[0],
            4,
            "s",
        ));
        r.push(Check::printed(
            format!("{lo}/{up} period 2"),
            0.0301,
            tau[1],
            4,
            "s",
        ));
    }
    println!("{r}");
    assert!(r.all_passed(), "{r}");
}

#[test]
fn time_table_matches_spec() {
    let mut r = Report::new("SPEC §4.2 time table (lower 5200, upper 2600)");
    for (damping, name) in [
        (Damping::None, "none"),
        (Damping::Viscous { ratio: 0.3 }, "viscous"),
        (Damping::Local { alpha: 0.3 }, "local"),
    ] {
        let tp = TwoParticle::new(TwoParticleParams::spec_4_2(5200.0, 2600.0, damping)).unwrap();
        let z = tp.trajectory(&TIMES).unwrap();
        for (i, t) in TIMES.iter().enumerate() {
            let refv = table(damping)[i];
            r.push(Check::printed(
                format!("{name} z1({t})"),
                refv[0],
                z[i][0],
                6,
                "m",
            ));
            r.push(Check::printed(
                format!("{name} z2({t})"),
                refv[1],
                z[i][1],
                6,
                "m",
            ));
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
