//! Benchmarks behind `yadefoam bench dem` (and `benches/`): DEM particle-steps per second
//! on a settled, frictional, polydisperse packing, the native engine and YADE side by side
//! in one run, both on one thread from the same settled state (the native engine settles
//! it; YADE starts from its positions and velocities), with the same contact model and
//! YADE's own local damping (on the predicted velocity) in both.

use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::backends::yade::{YadeDem, YadeOptions};
use crate::backends::{BackendError, DemBackend};
use crate::dem::setup::*;
use crate::dem::NativeDem;

/// Result of the DEM benchmark (the top-level figures are the native engine's).
#[derive(Debug, Clone, Serialize)]
pub struct DemBench {
    pub particles: usize,
    pub settle_steps: u64,
    pub timed_steps: u64,
    pub contacts_per_particle: f64,
    pub wall_time_s: f64,
    pub particle_steps_per_s: f64,
    pub neighbour_list_builds: u64,
    /// YADE on the same settled packing, or why it was not timed.
    pub yade: YadeOutcome,
    /// native particle-steps/s ÷ YADE particle-steps/s (both one thread).
    pub speedup_per_core: Option<f64>,
}

/// YADE's timing of the benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct YadeTiming {
    /// OpenMP threads of YADE.
    pub threads: usize,
    pub timed_steps: u64,
    /// Contacts per particle after the timed steps (walls included, as for the native).
    pub contacts_per_particle: f64,
    /// Wall time of one `advance(timed_steps)` (a Python loop of `O.step()`) [s].
    pub wall_time_s: f64,
    pub particle_steps_per_s: f64,
    /// Untimed: worker start, YADE import and scene building [s].
    pub startup_s: f64,
}

/// YADE's part of the benchmark.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum YadeOutcome {
    Timed(YadeTiming),
    NotTimed { not_timed: String },
}

/// A packing of `n` polydisperse spheres (radius 1.00–1.01 mm, friction 30°) on a cubic
/// lattice of 2 mm spacing, confined by six walls: every sphere presses on its lattice
/// neighbours and the walls (≈ 6 contacts per particle), so after a short settling under
/// gravity with local damping it is a static, frictional, jammed packing.
pub fn packing(n: usize) -> NativeDem {
    NativeDem::new(packing_setup(n))
}

/// The setup of [`packing`].
pub fn packing_setup(n: usize) -> DemSetup {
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
                    tag: 0,
                });
            }
        }
    }
    let l = side as f64 * spacing;
    let h = layers as f64 * spacing;
    let plane = |p: [f64; 3], n: [f64; 3]| {
        Wall::new(
            WallShape::Plane {
                point: Vector3::new(p[0], p[1], p[2]),
                normal: Vector3::new(n[0], n[1], n[2]),
            },
            0,
        )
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
    DemSetup {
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
        // YADE's NewtonIntegrator damping (sign of the predicted velocity), which both
        // engines run in compiled code; the lagged variant costs YADE a Python loop.
        damping: DampingSetup {
            local_alpha: 0.3,
            local_velocity: LocalDampingVelocity::Predicted,
            ..Default::default()
        },
        generation: Vec::new(),
    }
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
    let yade = match time_yade(&dem, steps) {
        Ok(t) => YadeOutcome::Timed(t),
        Err(e) => YadeOutcome::NotTimed {
            not_timed: e.to_string(),
        },
    };
    Ok(DemBench {
        particles: n,
        settle_steps: settle,
        timed_steps: steps,
        contacts_per_particle: 2.0 * dem.state.contacts.len() as f64 / n as f64
            + dem.state.wall_contacts.len() as f64 / n as f64,
        wall_time_s: wall,
        particle_steps_per_s: n as f64 * steps as f64 / wall,
        neighbour_list_builds: dem.neighbour_list_builds(),
        speedup_per_core: match &yade {
            YadeOutcome::Timed(y) => Some(n as f64 * steps as f64 / wall / y.particle_steps_per_s),
            YadeOutcome::NotTimed { .. } => None,
        },
        yade,
    })
}

/// YADE (one thread) doing `steps` steps from the settled state of `dem`.
fn time_yade(dem: &NativeDem, steps: u64) -> Result<YadeTiming, BackendError> {
    let mut setup = dem.setup.clone();
    for (i, p) in setup.particles.iter_mut().enumerate() {
        p.position = dem.positions()[i];
        p.velocity = dem.velocities()[i];
    }
    let tmp = tempfile::Builder::new()
        .prefix("yadefoam-bench-dem-")
        .tempdir()?;
    let opts = YadeOptions {
        threads: 1,
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut yade = YadeDem::start_with(&setup, tmp.path(), &opts)?;
    let startup = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    yade.advance(steps, &[])?;
    let wall = t0.elapsed().as_secs_f64();
    let n = setup.particles.len();
    // Counted as for the native engine: a sphere–sphere contact for both spheres.
    let records = yade.contact_forces();
    let pp = records.iter().filter(|c| c.b < n).count();
    let contacts = (2 * pp + (records.len() - pp)) as f64 / n as f64;
    yade.finish()?;
    Ok(YadeTiming {
        threads: opts.threads,
        timed_steps: steps,
        contacts_per_particle: contacts,
        wall_time_s: wall,
        particle_steps_per_s: n as f64 * steps as f64 / wall,
        startup_s: startup,
    })
}
