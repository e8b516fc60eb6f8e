//! Benchmarks behind `yadefoam bench` (and `benches/`): native DEM particle-steps per
//! second on a settled, frictional, polydisperse packing.

use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::dem::setup::*;
use crate::dem::NativeDem;

/// Result of the DEM benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct DemBench {
    pub particles: usize,
    pub settle_steps: u64,
    pub timed_steps: u64,
    pub contacts_per_particle: f64,
    pub wall_time_s: f64,
    pub particle_steps_per_s: f64,
    pub neighbour_list_builds: u64,
}

/// A packing of `n` polydisperse spheres (radius 1.00–1.01 mm, friction 30°) on a cubic
/// lattice of 2 mm spacing, confined by six walls: every sphere presses on its lattice
/// neighbours and the walls (≈ 6 contacts per particle), so after a short settling under
/// gravity with local damping it is a static, frictional, jammed packing.
pub fn packing(n: usize) -> NativeDem {
    let side = (n as f64).cbrt().ceil() as usize;
    let r = 1.0e-3;
    let spacing = 2.0 * r;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let mut particles = Vec::with_capacity(n);
    let layers = n.div_ceil(side * side);
    'outer: for k in 0..layers {
        for j in 0..side {
            for i in 0..side {
                if particles.len() == n {
                    break 'outer;
                }
                particles.push(ParticleInit {
                    position: Vector3::new(
                        (i as f64 + 0.5) * spacing,
                        (j as f64 + 0.5) * spacing,
                        (k as f64 + 0.5) * spacing,
                    ),
                    velocity: Vector3::zeros(),
                    radius: r * (1.0 + 0.01 * rng.gen::<f64>()),
                    material: 0,
                    fixed: false,
                });
            }
        }
    }
    let l = side as f64 * spacing;
    let h = layers as f64 * spacing;
    let plane = |p: [f64; 3], n: [f64; 3]| Wall {
        shape: WallShape::Plane {
            point: Vector3::new(p[0], p[1], p[2]),
            normal: Vector3::new(n[0], n[1], n[2]),
        },
        material: 0,
    };
    let walls = vec![
        plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        plane([0.0, 0.0, h], [0.0, 0.0, -1.0]),
        plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        plane([l, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        plane([0.0, l, 0.0], [0.0, -1.0, 0.0]),
    ];
    let kn = 1.0e3;
    let setup = DemSetup {
        dt: 1.0e-5,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        first_step: FirstStepMode::Leapfrog,
        blocked_dofs: String::new(),
        materials: vec![Material {
            name: "grain".into(),
            density: 2650.0,
            young: 0.0,
            poisson: 0.0,
            kn,
            ks: kn,
        }],
        particles,
        walls,
        stiffness: StiffnessRule::Direct {
            kn_pp: kn,
            ks_pp: kn,
            kn_pw: kn,
            ks_pw: kn,
        },
        friction_pp: 30f64.to_radians().tan(),
        friction_pw: 30f64.to_radians().tan(),
        damping: DampingSetup {
            local_alpha: 0.3,
            ..Default::default()
        },
    };
    NativeDem::new(setup)
}

/// Settle a packing of `n` spheres, then time `steps` steps.
pub fn dem_packing(n: usize, steps: u64) -> anyhow::Result<DemBench> {
    let mut dem = packing(n);
    let settle = 1000;
    for _ in 0..settle {
        dem.step();
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        dem.step();
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(DemBench {
        particles: n,
        settle_steps: settle,
        timed_steps: steps,
        contacts_per_particle: 2.0 * dem.state.contacts.len() as f64 / n as f64
            + dem.state.wall_contacts.len() as f64 / n as f64,
        wall_time_s: wall,
        particle_steps_per_s: n as f64 * steps as f64 / wall,
        neighbour_list_builds: dem.neighbour_list_builds(),
    })
}
