//! A column of 100 spheres in YADE with a different upward external force on every
//! sphere (the coupling channel). It starts at the static overlaps of that loading and
//! is damped, so the contact forces must stay at the static values
//! F(k−1, k) = Σ_{j≥k} (m g − f_j) (F(0, wall) for k = 0): any mix-up in the
//! per-particle force layout of the STEP frame or in the contact list of the STATE frame
//! would move the column to another equilibrium, off by a fraction of the loads.
//! The test also measures the cost of one DEM step and of one exchange (STEP/STATE round
//! trip) for 100 particles and prints them.

mod yade_common;

use std::time::Instant;

use nalgebra::Vector3;
use yade_common::*;
use yadefoam::backends::yade::{YadeDem, YadeOptions};
use yadefoam::backends::DemBackend;
use yadefoam::dem::setup::{DemSetup, FirstStepMode, ParticleInit, StiffnessRule, Wall, WallShape};

const N: usize = 100;
/// SPEC §4.3 column: d = 1 mm, 2650 kg/m³ (m = 1.3875e-6 kg), k = 100 N/m.
const R: f64 = 0.5e-3;
const KN: f64 = 100.0;

/// Net downward load of sphere i [N].
fn load(m: f64, lift: &[f64], i: usize) -> f64 {
    m * G - lift[i]
}

fn column(viscous: f64, local: f64, lift: &[f64]) -> DemSetup {
    let m = 2650.0 * yadefoam::dem::setup::sphere_volume(R);
    // static overlaps from the bottom up: δ = F/k
    let mut z = Vec::with_capacity(N);
    let mut below: f64 = (0..N).map(|j| load(m, lift, j)).sum();
    let mut zk = R - below / KN;
    for i in 0..N {
        if i > 0 {
            below -= load(m, lift, i - 1);
            zk += 2.0 * R - below / KN;
        }
        z.push(zk);
    }
    DemSetup {
        dt: 2e-5,
        gravity: Vector3::new(0.0, 0.0, -G),
        first_step: FirstStepMode::Yade,
        blocked_dofs: "xyXYZ".into(),
        materials: vec![material("sand", 2650.0, 0.0)],
        particles: (0..N)
            .map(|i| ParticleInit {
                position: Vector3::new(0.0, 0.0, z[i]),
                velocity: Vector3::zeros(),
                radius: R,
                material: 0,
                fixed: false,
                tag: 0,
            })
            .collect(),
        walls: vec![Wall::new(
            WallShape::Plane {
                point: Vector3::zeros(),
                normal: Vector3::new(0.0, 0.0, 1.0),
            },
            0,
        )],
        stiffness: StiffnessRule::Direct {
            kn_pp: KN,
            ks_pp: KN,
            kn_pw: KN,
            ks_pw: KN,
        },
        friction_pp: 0.0,
        friction_pw: 0.0,
        damping: damping(viscous, local),
        generation: Vec::new(),
    }
}

/// Mean wall time of `f` over `reps` calls, the best of three rounds (the machine is
/// shared, so the minimum is the least disturbed figure).
fn time_per<F: FnMut()>(reps: u32, mut f: F) -> f64 {
    (0..3)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..reps {
                f();
            }
            t0.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn column_settles_to_static_forces_and_exchange_cost() {
    let Some(opts) = yade_or_skip("column_settles_to_static_forces_and_exchange_cost") else {
        return;
    };
    let m = 2650.0 * yadefoam::dem::setup::sphere_volume(R);
    // upward force on sphere i: 0.5 (i / N) m g
    let lift: Vec<f64> = (0..N).map(|i| 0.5 * i as f64 / N as f64 * m * G).collect();
    let setup = column(1.0, 0.7, &lift);
    assert_eq!(setup.mass(0), m);
    let forces: Vec<_> = lift.iter().map(|f| Vector3::new(0.0, 0.0, *f)).collect();
    let dir = tempfile::tempdir().unwrap();
    let mut dem = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    dem.advance(2_000, &forces).unwrap();
    let contacts = dem.contact_forces();
    assert_eq!(
        contacts.len(),
        N,
        "one wall contact and N-1 sphere contacts"
    );
    let scale = N as f64 * m * G;
    let mut worst = 0.0f64;
    for c in &contacts {
        let first = if c.b == N {
            assert_eq!(c.a, 0, "wall contact {c:?}");
            0
        } else {
            assert_eq!(c.b, c.a + 1, "chain contact {c:?}");
            c.b
        };
        let want: f64 = (first..N).map(|j| load(m, &lift, j)).sum();
        worst = worst.max((c.normal_force - want).abs() / scale);
    }
    // The start is static up to the rounding of the overlaps (~1e-16 m against
    // δ ~ 1e-7..1e-5 m): forces must stay static to 1e-9 of the column weight, while a
    // misplaced force of the smallest lift (0.005 m g) would be 5e-5 of it.
    assert!(
        worst < 1e-9,
        "contact forces off the static values by {worst:e} of the weight"
    );
    let s = dem.stats();
    assert!(
        s.ratio() < 1e-9,
        "unbalanced/contact force ratio {}",
        s.ratio()
    );

    // Costs: a long batch gives the step cost; single-step exchanges add the round trip.
    let per_step = time_per(1, || dem.advance(2_000, &forces).unwrap()) / 2_000.0;
    let per_exchange_1 = time_per(1_000, || dem.advance(1, &forces).unwrap()) - per_step;
    dem.finish().unwrap();

    // Without the driver-side dashpot: local damping on the predicted velocity (YADE's
    // NewtonIntegrator, no in-step Python), then on the lagged velocity (in-step Python).
    let opts2 = YadeOptions {
        contacts_every_exchange: Some(false),
        ..opts
    };
    let mut costs = Vec::new();
    for lagged in [false, true] {
        let mut setup2 = column(0.0, 0.7, &lift);
        if lagged {
            setup2.damping.local_velocity = yadefoam::dem::setup::LocalDampingVelocity::Lagged;
        }
        let dir2 = tempfile::tempdir().unwrap();
        let mut dem2 = YadeDem::start_with(&setup2, dir2.path(), &opts2).unwrap();
        dem2.advance(1_000, &forces).unwrap();
        let steps = if lagged { 2_000 } else { 20_000 };
        let per_step2 = time_per(1, || dem2.advance(steps, &forces).unwrap()) / steps as f64;
        let per_exchange_2 = time_per(1_000, || dem2.advance(1, &forces).unwrap()) - per_step2;
        dem2.finish().unwrap();
        costs.push((per_step2, per_exchange_2));
    }
    eprintln!(
        "YADE, {N} spheres, {} contacts: step {:.1} µs with the driver dashpot, {:.1} µs with \
         predicted local damping only, {:.1} µs with lagged local damping; exchange (forces + \
         state + contact list) {:.1} µs, (forces + state) {:.1} µs",
        contacts.len(),
        per_step * 1e6,
        costs[0].0 * 1e6,
        costs[1].0 * 1e6,
        per_exchange_1 * 1e6,
        costs[0].1 * 1e6
    );
}
