//! A poured random packing is a preparation for any engine: YADE starts from the
//! settled positions of the native pour. The scene it receives carries the particle tags
//! and the generation record, which the worker ignores.
//!
//! Tolerances: the initial state carries no shear history (contacts start with zero
//! shear spring), so a frictional packing creeps a little while its friction is
//! re-mobilised: measured 2.6e-3 radii in 200 steps (4 ms); allowed 1e-2. Native and YADE
//! integrate the same contact law from the same positions, so they differ by rounding
//! grown through the contact network: measured 1.5e-9 m; allowed 1e-4 of a radius
//! (1e-7 m). Step-by-step agreement to 10 digits is tested in yade_vs_native.rs; this
//! test is about the hand-over.

mod generate_fixture;
mod yade_common;

use nalgebra::Vector3;
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::DemBackend;
use yadefoam::dem::NativeDem;

#[test]
fn yade_starts_from_the_poured_packing() {
    let Some(opts) = yade_common::yade_or_skip("yade_starts_from_the_poured_packing") else {
        return;
    };
    let text = generate_fixture::case_text(
        2e-5,
        1e3,
        &generate_fixture::box_planes([0.0; 3], [0.012, 0.012, 0.02]),
        r#"
[[dem.particles.random]]
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.012, 0.02] }
count = 120
diameter = { uniform = [1.8e-3, 2.2e-3] }
seed = 8
bands = { count = 3, axis = "z" }
pour = { max_time = 2.0 }
"#,
    )
    .replace("ratio = 0.3", "ratio = 0.3\nlocal_velocity = \"predicted\"")
    .replace("[dem]\n", "[dem]\nfirst_step = \"leapfrog\"\n");
    let setup = generate_fixture::load(&text, &[]).unwrap().dem;
    assert!(setup.generation[0].pour.is_some());
    assert!(setup.particles.iter().any(|p| p.tag == 2));
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    let scene = std::fs::read_to_string(dir.path().join("yade_scene.json")).unwrap();
    assert!(scene.contains("\"tag\":2") && scene.contains("\"generation\""));
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); setup.particles.len()];
    yade.advance(200, &zero).unwrap();
    native.advance(200, &zero).unwrap();
    let (mut worst, mut moved) = (0.0f64, 0.0f64);
    for (i, p) in setup.particles.iter().enumerate() {
        let (y, n) = (yade.positions()[i], native.positions()[i]);
        worst = worst.max((y - n).norm());
        moved = moved.max((y - p.position).norm() / p.radius);
    }
    println!(
        "after 200 steps: largest YADE-native position difference {worst:.3e} m, \
         largest displacement {moved:.3e} radii"
    );
    assert!(moved < 1e-2, "moved {moved} radii");
    assert!(worst < 1e-7, "{worst}");
    yade.finish().unwrap();
}
