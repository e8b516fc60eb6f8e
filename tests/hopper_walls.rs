//! The hopper of `reference/hopper`: 10,000 polydisperse spheres placed at random in a
//! closed container above a funnel of 12 triangular facets, thrown down and outwards at
//! (0.4, 0.4, −0.5) m/s so that they strike the plates and two sides of the container within
//! the test's 400 steps.
//!
//! Native: the walls hold. With kn = 1e3 N/m, the heaviest sphere (2.4e-6 kg) at a normal
//! speed of at most 0.5 m/s (plus g·t ≈ 0.02 m/s) overlaps a wall by at most
//! v·sqrt(m/k) = 2.5e-5 m, 6 % of the smallest radius; a sphere the walls missed would pass through them, by a radius or
//! more. Required: every overlap with every wall part below 10 % of the sphere's radius,
//! at every check (every 25 steps: 6 µm of travel, a fraction of any radius), and the
//! plates and the container both touched.
//!
//! YADE against native, frictionless: the engines differ by rounding only (YADE computes a
//! facet's geometry in the facet's frame, a box's in the box frame; tests/yade_walls.rs),
//! ~1e-16 relative per step, amplified by the collisions. Required: the same contacts
//! every 50 steps over 200 steps and positions to 1e-10 of the smallest radius (4e-14 m) — a wall or a
//! pair one engine missed moves a sphere by far more (a sphere against a wall it does not
//! feel travels 0.125 mm in 50 steps).

mod yade_common;

use std::collections::BTreeSet;
use std::path::Path;

use nalgebra::Vector3;
use yade_common::yade_or_skip;
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::DemBackend;
use yadefoam::case::Case;
use yadefoam::dem::geometry::walls::WallSet;
use yadefoam::dem::setup::DemSetup;
use yadefoam::dem::NativeDem;

/// Overlaps with a wall stay below this fraction of the radius (module docs).
const WALL_OVERLAP_FRACTION: f64 = 0.1;
/// YADE and native positions agree to this fraction of the smallest radius (module docs).
const POS_RTOL: f64 = 1e-10;

fn hopper(sets: &[&str]) -> DemSetup {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/hopper/case.toml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let mut setup = Case::load(&path, &sets).unwrap().dem;
    for p in setup.particles.iter_mut() {
        p.velocity = Vector3::new(0.4, 0.4, -0.5);
    }
    setup
}

#[test]
fn the_walls_of_the_hopper_hold_ten_thousand_spheres() {
    let setup = hopper(&[]);
    assert_eq!(setup.particles.len(), 10_000);
    assert_eq!(setup.walls.len(), 13, "the container and 12 plates");
    let walls = WallSet::new(&setup.walls);
    let mut dem = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); setup.particles.len()];
    let n = setup.particles.len();
    let mut touched = BTreeSet::new();
    let mut worst = 0.0f64;
    for _ in 0..16 {
        dem.advance(25, &zero).unwrap();
        for c in dem.contact_forces() {
            if c.b >= n {
                touched.insert(c.b - n);
            }
        }
        for (i, (x, r)) in dem.positions().iter().zip(dem.radii()).enumerate() {
            for part in 0..walls.parts() {
                if let Some(g) = walls.contact(part, x, *r) {
                    worst = worst.max(g.overlap / r);
                    assert!(
                        g.overlap < WALL_OVERLAP_FRACTION * r,
                        "sphere {i} overlaps wall {} by {:.3e} m (radius {r:.3e} m) at t = {} s",
                        walls.wall_of(part),
                        g.overlap,
                        dem.time()
                    );
                }
            }
        }
    }
    eprintln!("hopper: walls touched {touched:?}, worst wall overlap {worst:.3} of a radius");
    assert!(
        touched.contains(&0),
        "the container is touched: {touched:?}"
    );
    assert!(
        touched.iter().filter(|&&w| w >= 1).count() >= 6,
        "most funnel plates are struck: {touched:?}"
    );
}

#[test]
fn the_hopper_runs_on_yade_as_on_native() {
    let Some(opts) = yade_or_skip("the_hopper_runs_on_yade_as_on_native") else {
        return;
    };
    let setup = hopper(&[
        "dem.contact.friction_pp_deg=0",
        "dem.contact.friction_pw_deg=0",
    ]);
    let dir = tempfile::tempdir().unwrap();
    let t0 = std::time::Instant::now();
    let mut yade = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    let t_start = t0.elapsed().as_secs_f64();
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); setup.particles.len()];
    let r_min = setup
        .particles
        .iter()
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    let mut dpos = 0.0f64;
    let mut contacts = 0;
    for chunk in 1..=4 {
        yade.advance(50, &zero).unwrap();
        native.advance(50, &zero).unwrap();
        let key = |d: &dyn DemBackend| -> BTreeSet<(usize, usize)> {
            d.contact_forces().iter().map(|c| (c.a, c.b)).collect()
        };
        let (ky, kn) = (key(&yade), key(&native));
        assert_eq!(ky, kn, "contacts differ after {} steps", chunk * 50);
        contacts = contacts.max(kn.len());
        for (py, pn) in yade.positions().iter().zip(native.positions()) {
            dpos = dpos.max((py - pn).norm());
        }
    }
    yade.finish().unwrap();
    eprintln!(
        "hopper YADE vs native: up to {contacts} contacts, positions to {dpos:.2e} m ({:.1e} of r_min); \
         YADE start {t_start:.1} s, whole {:.1} s",
        dpos / r_min,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        contacts > 20,
        "the spheres reach the walls: {contacts} contacts"
    );
    assert!(dpos <= POS_RTOL * r_min, "positions differ by {dpos:e} m");
}
