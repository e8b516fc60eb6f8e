//! Pouring (`pour = { ... }` of a random fill): a few hundred spheres placed loosely in a
//! box settle to rest under gravity in the native DEM with the case's contact model and
//! walls, and the settled packing is the initial state.

mod generate_fixture;

use generate_fixture::{box_planes, brute_force_overlaps, case_text, load};
use yadefoam::dem::NativeDem;

/// 300 spheres, d 1.8–2.2 mm, placed at solid fraction 0.15 in a 20 × 20 × 30 mm box
/// of six planes, poured. Sand: m ≈ 1.1e-5 kg, kn = 1e3 N/m, √(m/k) ≈ 1e-4 s, dt = 2e-5 s.
fn poured(pour: &str) -> String {
    case_text(
        2e-5,
        1e3,
        &box_planes([0.0; 3], [0.02, 0.02, 0.03]),
        &format!(
            r#"
[[dem.particles.random]]
region = {{ kind = "box", min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.03] }}
count = 300
diameter = {{ uniform = [1.8e-3, 2.2e-3] }}
seed = 3
bands = {{ count = 4, axis = "z" }}
pour = {pour}
"#
        ),
    )
}

#[test]
fn a_pour_settles_to_rest_inside_the_box() {
    let loaded = load(&poured("{ max_time = 2.0 }"), &[]).unwrap();
    let setup = &loaded.dem;
    let report = setup.generation[0].pour.clone().expect("a pour report");
    println!("{report:#?}");
    // The criterion held: kinetic energy per particle below 1e-6·m̄·g·d̄ and R < 1e-2,
    // after the free fall over the assembly height.
    assert!(report.kinetic_energy_per_particle_j < report.kinetic_energy_tolerance_j);
    assert!(report.force_ratio < 1e-2);
    assert!(report.time_s >= report.min_time_s && report.time_s <= 2.0);
    let ps = &setup.particles;
    let n = ps.len() as f64;
    let m = (0..ps.len()).map(|i| setup.mass(i)).sum::<f64>() / n;
    let d = ps.iter().map(|p| 2.0 * p.radius).sum::<f64>() / n;
    let tol = 1e-6 * m * 9.81 * d;
    assert!((report.kinetic_energy_tolerance_j / tol - 1.0).abs() < 1e-9);
    assert_eq!(report.poured, 300);
    // At rest, inside the box (within the settled wall overlap), velocities zero.
    for p in ps {
        assert_eq!(p.velocity, nalgebra::Vector3::zeros());
        for a in 0..3 {
            let hi = [0.02, 0.02, 0.03][a];
            assert!(p.position[a] - p.radius >= -report.max_overlap_m - 1e-12);
            assert!(p.position[a] + p.radius <= hi + report.max_overlap_m + 1e-12);
        }
    }
    // Settled: the packing sits at the bottom. 300 spheres of mean volume 4.2e-9 m³ at
    // a random-packing fraction of ~0.55–0.64 fill 3.3–3.8 mm of the 20 × 20 mm floor
    // (plus the spheres' own height); placed loosely they reached up to 30 mm.
    let top = ps
        .iter()
        .map(|p| p.position.z + p.radius)
        .fold(0.0, f64::max);
    assert!(top < 0.012, "top of the packing at {top} m");
    // Overlaps are contact overlaps of a settled packing: the weight of the column above
    // a contact over kn. A bed ~5 particles deep weighs ~5·m·g = 5.5e-4 N per contact at
    // most, 0.55 µm at kn = 1e3 N/m: allow 3 µm (a few percent of the radius), and the
    // brute force agrees with the reported largest overlap.
    let over = brute_force_overlaps(ps, 0.0);
    assert!(!over.is_empty(), "a settled packing has contacts");
    let worst = over.iter().map(|o| o.2).fold(0.0, f64::max);
    assert!(
        worst <= report.max_overlap_m + 1e-15,
        "{worst} > {}",
        report.max_overlap_m
    );
    assert!(report.max_overlap_m < 3e-6, "{}", report.max_overlap_m);
    // Bands are tagged on the settled positions: 4 bands by height.
    assert!(ps.iter().all(|p| p.tag < 4));
    assert!((0..4).all(|k| ps.iter().any(|p| p.tag == k)));
    // Started from the settled state the packing stays at rest: after 0.05 s the
    // kinetic energy per particle is still below the tolerance's 100-fold.
    let mut dem = NativeDem::new(setup.clone());
    for _ in 0..2500 {
        dem.step();
    }
    let ke = dem.stats().kinetic_energy / 300.0;
    assert!(ke < 100.0 * report.kinetic_energy_tolerance_j, "{ke}");
}

#[test]
fn a_pour_that_does_not_settle_is_a_clear_error() {
    // 5 ms is not even the free fall.
    let e = load(&poured("{ max_time = 5e-3 }"), &[])
        .unwrap_err()
        .to_string();
    for want in [
        "dem.particles.random[0].pour",
        "did not settle within max_time",
        "J (tolerance",
    ] {
        assert!(e.contains(want), "`{want}` missing in: {e}");
    }
}
