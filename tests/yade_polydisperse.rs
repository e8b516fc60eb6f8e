//! A polydisperse assembly of 2048 spheres, every radius distinct, under the macro–micro
//! stiffness rule (contact stiffness depends on both radii) on YADE against the native
//! engine: 2048 contact classes, ten times the 200 whose pairs the backend tabulates at
//! start, so YADE registers the particle pairs as they come within reach
//! (`backends::yade::DynamicPairs`).
//!
//! The spheres start in a loose lattice in an open box with random velocities and
//! collide with one another and the walls for 600 steps (≈ 3500 pairs come into
//! contact); every contact must have the native kn, ks. Frictionless: with friction the
//! engines differ by more than rounding (YADE turns the stored shear force with the
//! normal to first order, `ScGeom::rotate`, the native engine projects it and keeps its
//! magnitude; see yade_scripts/README.md), which is no matter of the stiffness.
//! Tolerance: the engines differ by rounding only (YADE sums a = f/m + g and its forces
//! in interaction order, the native engine a = (m g + f)/m in pair order), ~1e-16
//! relative per step, amplified by the collisions; measured: positions to 3e-14 m (3e-12
//! of a radius), velocities and forces to 2e-11 of their largest. Required: positions to
//! 1e-10 of a radius, velocities and contact forces to 1e-9 of their largest, the same
//! contacts every 50 steps. Neighbouring radius classes differ by 1e-4 relative, so a pair
//! given another class's stiffness would be off by ~1e-4 in its force, and a pair left
//! unregistered gets kn = NaN.
//!
//! The test also prints the cost of the registration: the same scene under the direct
//! rule (all particles one class, a static table) against the macro–micro one, seconds
//! per step on YADE (never asserted).

mod yade_common;

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use yade_common::yade_or_skip;
use yadefoam::backends::yade::{resolve, YadeDem, YadeOptions};
use yadefoam::backends::DemBackend;
use yadefoam::dem::setup::{
    BoxFace, DampingSetup, DemSetup, FirstStepMode, LocalDampingVelocity, Material, ParticleInit,
    StiffnessRule, Wall, WallShape,
};
use yadefoam::dem::NativeDem;

const COUNTS: [usize; 3] = [16, 16, 8];
const SPACING: f64 = 0.021;

fn assembly(rule: StiffnessRule) -> DemSetup {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2048);
    let n = COUNTS.iter().product::<usize>();
    let mut order: Vec<usize> = (0..n).collect();
    // distinct radii 8.0–9.9 mm, shuffled over the lattice
    for i in (1..n).rev() {
        order.swap(i, rng.gen_range(0..=i));
    }
    let mut particles = Vec::with_capacity(n);
    let mut k = 0;
    for z in 0..COUNTS[2] {
        for y in 0..COUNTS[1] {
            for x in 0..COUNTS[0] {
                let c = Vector3::new(x as f64, y as f64, z as f64) * SPACING;
                particles.push(ParticleInit {
                    position: c + Vector3::repeat(0.5 * SPACING + 0.001),
                    velocity: Vector3::new(
                        rng.gen_range(-0.6..0.6),
                        rng.gen_range(-0.6..0.6),
                        rng.gen_range(-0.6..0.6),
                    ),
                    radius: 0.008 + 0.0019 * order[k] as f64 / (n - 1) as f64,
                    material: 0,
                    fixed: false,
                    tag: 0,
                });
                k += 1;
            }
        }
    }
    let side = |m: usize| m as f64 * SPACING + 0.002;
    let mat = |name: &str, young: f64| Material {
        name: name.into(),
        density: 2600.0,
        young,
        poisson: 0.2,
        kn: 0.0,
        ks: 0.0,
    };
    DemSetup {
        dt: 5e-5,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        first_step: FirstStepMode::Leapfrog,
        blocked_dofs: String::new(),
        materials: vec![mat("grain", 1.0e6), mat("wall", 3.0e6)],
        particles,
        walls: vec![Wall {
            name: Some("bin".into()),
            ..Wall::new(
                WallShape::Box {
                    min: Vector3::zeros(),
                    max: Vector3::new(side(COUNTS[0]), side(COUNTS[1]), 1.0),
                    open: vec![BoxFace::Zmax],
                },
                1,
            )
        }],
        stiffness: rule,
        friction_pp: 0.0,
        friction_pw: 0.0,
        damping: DampingSetup {
            local_alpha: 0.1,
            local_velocity: LocalDampingVelocity::Predicted,
            ..Default::default()
        },
        generation: Vec::new(),
    }
}

fn forces(dem: &dyn DemBackend) -> BTreeMap<(usize, usize), f64> {
    let mut m = BTreeMap::new();
    for c in dem.contact_forces() {
        *m.entry((c.a, c.b)).or_insert(0.0) += c.normal_force;
    }
    m
}

/// Seconds per step of `steps` steps on YADE in exchanges of `per` steps.
fn yade_seconds_per_step(setup: &DemSetup, opts: &YadeOptions, steps: u64, per: u64) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(setup, dir.path(), opts).unwrap();
    let zero = vec![Vector3::zeros(); setup.particles.len()];
    yade.advance(per, &zero).unwrap();
    let t = Instant::now();
    for _ in 0..steps / per {
        yade.advance(per, &zero).unwrap();
    }
    let s = t.elapsed().as_secs_f64() / (steps / per * per) as f64;
    yade.finish().unwrap();
    if let Ok(log) = std::fs::read_to_string(dir.path().join("yade.log")) {
        for l in log.lines().filter(|l| l.contains("registered")) {
            eprintln!("  {l}");
        }
    }
    s
}

#[test]
fn thousands_of_distinct_radii_run_on_yade_with_the_native_stiffness() {
    let Some(opts) =
        yade_or_skip("thousands_of_distinct_radii_run_on_yade_with_the_native_stiffness")
    else {
        return;
    };
    let rule = StiffnessRule::MacroMicro {
        alpha: 2.5,
        beta: 2.0,
        gamma: 2.65,
    };
    let setup = assembly(rule);
    let n = setup.particles.len();
    let resolved = resolve(&setup).unwrap();
    assert_eq!(
        resolved.classes.len(),
        n + 1,
        "one class per radius and the wall"
    );
    assert!(resolved.dynamic_pairs.is_some());

    let dir = tempfile::tempdir().unwrap();
    let with_contacts = YadeOptions {
        contacts_every_exchange: Some(true),
        ..opts.clone()
    };
    let mut yade = YadeDem::start_with(&setup, dir.path(), &with_contacts).unwrap();
    let mut native = NativeDem::new(setup.clone());
    let zero = vec![Vector3::zeros(); n];
    let (mut dpos, mut dvel, mut vmax, mut dforce, mut fmax) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut peak_contacts = 0;
    let mut pairs = std::collections::BTreeSet::new();
    for _ in 0..12 {
        yade.advance(50, &zero).unwrap();
        native.advance(50, &zero).unwrap();
        for i in 0..n {
            dpos = dpos.max((yade.positions()[i] - native.positions()[i]).norm());
            dvel = dvel.max((yade.velocities()[i] - native.velocities()[i]).norm());
            vmax = vmax.max(native.velocities()[i].norm());
        }
        let (fy, fnat) = (forces(&yade), forces(&native));
        let only_y: Vec<_> = fy.iter().filter(|(k, _)| !fnat.contains_key(k)).collect();
        let only_n: Vec<_> = fnat.iter().filter(|(k, _)| !fy.contains_key(k)).collect();
        assert!(
            only_y.is_empty() && only_n.is_empty(),
            "the same contacts: only on YADE {only_y:?}, only native {only_n:?}"
        );
        for (k, f) in &fnat {
            let g = fy
                .get(k)
                .unwrap_or_else(|| panic!("contact {k:?} missing on YADE"));
            fmax = fmax.max(f.abs());
            dforce = dforce.max((f - g).abs());
        }
        peak_contacts = peak_contacts.max(fnat.len());
        pairs.extend(fnat.keys().copied());
    }
    yade.finish().unwrap();
    let log = std::fs::read_to_string(dir.path().join("yade.log")).unwrap();
    eprintln!(
        "{n} particles, {} classes, up to {peak_contacts} contacts, {} pairs in contact over \
         600 steps: positions to {dpos:.1e} m, velocities to {:.1e} of {vmax:.3} m/s, forces \
         to {:.1e} of {fmax:.3e} N",
        resolved.classes.len(),
        pairs.len(),
        dvel / vmax,
        dforce / fmax
    );
    for l in log.lines().filter(|l| l.contains("registered")) {
        eprintln!("  {l}");
    }
    assert!(
        pairs.len() > n / 2,
        "a test with collisions: {} pairs seen in contact",
        pairs.len()
    );
    assert!(dpos <= 1e-10 * 0.008, "positions differ by {dpos:e} m");
    assert!(dvel <= 1e-9 * vmax, "velocities differ by {dvel:e} m/s");
    assert!(dforce <= 1e-9 * fmax, "forces differ by {dforce:e} N");

    // Cost of registering the pairs, against one class and a static table (timing is
    // reported, never asserted).
    let direct = assembly(StiffnessRule::Direct {
        kn_pp: 1.5e4,
        ks_pp: 1.0e4,
        kn_pw: 1.5e4,
        ks_pw: 1.0e4,
    });
    let s_static = yade_seconds_per_step(&direct, &opts, 400, 50);
    let s_dynamic = yade_seconds_per_step(&setup, &opts, 400, 50);
    eprintln!(
        "YADE, {n} spheres: {:.3} ms per step with a static table (direct rule), {:.3} ms \
         with the pairs registered while running (macro-micro, {n} classes): ratio {:.2}",
        1e3 * s_static,
        1e3 * s_dynamic,
        s_dynamic / s_static
    );
}
