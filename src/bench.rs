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

/// The packing a DEM benchmark times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Packing {
    /// Spheres of radius 1.00–1.01 mm on a cubic lattice pressed by six walls ([`packing`]).
    Lattice,
    /// Spheres of radius 0.8–1.2 mm placed at random in a box and poured to rest under
    /// gravity ([`random_packing_setup`]).
    Random,
}

/// What `bench dem` times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemBenchOptions {
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    pub packing: Packing,
    /// Threads of the native engine and of YADE's OpenMP.
    pub threads: usize,
    /// Time YADE beside the native engine.
    pub yade: bool,
}

/// Result of the DEM benchmark (the top-level figures are the native engine's).
#[derive(Debug, Clone, Serialize)]
pub struct DemBench {
    pub packing: Packing,
    pub particles: usize,
    /// Threads of both engines.
    pub threads: usize,
    /// Steps of the poured packing's preparation (0 for the lattice).
    pub pour_steps: u64,
    pub settle_steps: u64,
    pub timed_steps: u64,
    pub contacts_per_particle: f64,
    pub wall_time_s: f64,
    /// CPU time of the process over the timed steps, all threads [s]: on one thread,
    /// close to `wall_time_s` on an idle machine and the better figure on a busy one.
    pub cpu_time_s: f64,
    pub particle_steps_per_s: f64,
    /// Neighbour-list builds in all (pour excluded) and during the timed steps.
    pub neighbour_list_builds: u64,
    pub timed_neighbour_list_builds: u64,
    /// Peak heap of the native engine (its scene, state and step scratch) over its
    /// settling and timed steps, per particle [B]; `None` when the program does not
    /// count its heap (`crate::heap`).
    pub native_peak_bytes_per_particle: Option<f64>,
    /// YADE on the same settled packing, or why it was not timed.
    pub yade: YadeOutcome,
    /// native particle-steps/s ÷ YADE particle-steps/s (both on `threads` threads).
    pub speedup_per_core: Option<f64>,
}

impl DemBench {
    /// The one-line summary of `bench dem --json`.
    pub fn summary(&self) -> serde_json::Value {
        let yade = match &self.yade {
            YadeOutcome::Timed(y) => serde_json::json!(y.particle_steps_per_s),
            YadeOutcome::NotTimed { .. } => serde_json::Value::Null,
        };
        serde_json::json!({
            "packing": self.packing,
            "particles": self.particles,
            "threads": self.threads,
            "timed_steps": self.timed_steps,
            "native_particle_steps_per_s": self.particle_steps_per_s,
            "native_cpu_time_s": self.cpu_time_s,
            "yade_particle_steps_per_s": yade,
            "ratio": self.speedup_per_core,
            "native_peak_bytes_per_particle": self.native_peak_bytes_per_particle,
        })
    }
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
    scene(particles, walls)
}

/// The contact model, damping and step of both packings: k_n = k_s = 1000 N/m, friction
/// 30° (particles and walls), YADE's local damping 0.3 on the predicted velocity,
/// Δt = 1e-5 s (0.13 of √(m/k) of the smallest 0.8 mm sphere).
fn scene(particles: Vec<ParticleInit>, walls: Vec<Wall>) -> DemSetup {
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

/// Mean radius of the random packing [m].
const RANDOM_MEAN_RADIUS: f64 = 1.0e-3;

/// Spheres per poured block of the random packing.
const RANDOM_BLOCK: usize = 10_000;

/// A random packing of `n` spheres of radius uniform in [0.8, 1.2] mm with friction 30°
/// in a box of five walls (open at the top), at rest (see [`poured_block`]). Up to
/// 10,000 spheres it is one poured block; larger packings are side-by-side copies of one
/// poured block of 10,000 (the last one cut to the count), so that the preparation costs
/// the same at 1e6 spheres as at 1e4: each block is a random packing (placement order
/// included: neighbours in space are not neighbours in memory), and the seams between
/// blocks, where two flat faces meet, relax in the benchmark's settling steps. Returns
/// the scene and the number of pour steps.
pub fn random_packing_setup(n: usize) -> anyhow::Result<(DemSetup, u64)> {
    anyhow::ensure!(n > 0, "the random packing needs at least one sphere");
    let (block, side, steps) = poured_block(n.min(RANDOM_BLOCK))?;
    let blocks = n.div_ceil(block.len());
    let nx = (blocks as f64).sqrt().ceil() as usize;
    let ny = blocks.div_ceil(nx);
    let mut particles = Vec::with_capacity(n);
    'fill: for j in 0..ny {
        for i in 0..nx {
            let shift = Vector3::new(i as f64 * side, j as f64 * side, 0.0);
            for p in &block {
                if particles.len() == n {
                    break 'fill;
                }
                let mut q = p.clone();
                q.position += shift;
                particles.push(q);
            }
        }
    }
    Ok((
        scene(particles, box_walls(nx as f64 * side, ny as f64 * side)),
        steps,
    ))
}

/// A floor at z = 0 and four side walls around [0, lx] × [0, ly].
fn box_walls(lx: f64, ly: f64) -> Vec<Wall> {
    let plane = |p: [f64; 3], n: [f64; 3]| {
        Wall::new(
            WallShape::Plane {
                point: Vector3::new(p[0], p[1], p[2]),
                normal: Vector3::new(n[0], n[1], n[2]),
            },
            0,
        )
    };
    vec![
        plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        plane([lx, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        plane([0.0, ly, 0.0], [0.0, -1.0, 0.0]),
    ]
}

/// A poured block of `n` spheres of radius uniform in [0.8, 1.2] mm with friction 30°
/// (the contact model of [`scene`]): a box of five walls (open at the top) whose
/// footprint makes the settled bed 20 mean diameters deep (a cube for fewer than about
/// 10,000 spheres), filled at random to a solid fraction of 0.25 by random sequential
/// addition (largest first, seed 42), then poured under gravity with stronger damping
/// (0.7) and a 3.5× longer step (0.47 √(m/k) of the smallest sphere), which only
/// prepare the packing; the pour ends when the mean kinetic energy is below 1e-3 m̄ g d̄
/// and R < 0.5 (the benchmark's own 1,000 settling steps follow). Returns the poured
/// spheres, the side of the box and the number of pour steps.
fn poured_block(n: usize) -> anyhow::Result<(Vec<ParticleInit>, f64, u64)> {
    use crate::dem::generate::{self, EnergyTolerance, Obstacles, Order, Placement, Target};
    use crate::dem::geometry::walls::WallSet;
    anyhow::ensure!(n > 0, "the random packing needs at least one sphere");
    let (lo, hi) = (0.8 * RANDOM_MEAN_RADIUS, 1.2 * RANDOM_MEAN_RADIUS);
    // ⟨r³⟩ of the uniform distribution.
    let mean_cube = (hi.powi(4) - lo.powi(4)) / (4.0 * (hi - lo));
    let solids = n as f64 * 4.0 / 3.0 * std::f64::consts::PI * mean_cube;
    let settled = solids / 0.6;
    let depth = 20.0 * 2.0 * RANDOM_MEAN_RADIUS;
    let side = if settled.cbrt() < depth {
        settled.cbrt()
    } else {
        (settled / depth).sqrt()
    };
    // Room for the largest sphere in every direction.
    let side = side.max(4.0 * hi);
    let fill_height = (solids / 0.25 / (side * side)).max(4.0 * hi);
    let region = generate::Region::cuboid(Vector3::zeros(), Vector3::new(side, side, fill_height))
        .map_err(anyhow::Error::msg)?;
    let placed = generate::place(
        &Placement {
            region,
            sizes: generate::SizeDistribution::Uniform { lo, hi },
            target: Target::Count(n),
            order: Order::LargestFirst,
            max_attempts: 10_000,
            material: 0,
            tag: 0,
        },
        Obstacles {
            particles: &[],
            walls: &WallSet::new(&[]),
        },
        42,
    )?;
    let walls = box_walls(side, side);
    let mut particles = placed.particles;
    let mut pour_scene = scene(particles.clone(), walls);
    pour_scene.dt = 3.5e-5;
    pour_scene.damping.local_alpha = 0.7;
    let (positions, report) = generate::pour(
        &pour_scene,
        &vec![true; n],
        &generate::Pour {
            max_time: 2.0,
            min_time: None,
            kinetic_energy: EnergyTolerance::Relative(1e-3),
            force_ratio: 0.5,
        },
    )?;
    for (p, x) in particles.iter_mut().zip(positions) {
        p.position = x;
    }
    Ok((particles, side, report.steps))
}

/// Settle a packing, then time the native engine and (if asked) YADE from the same state.
pub fn dem_packing(o: &DemBenchOptions) -> anyhow::Result<DemBench> {
    anyhow::ensure!(
        (1..=1_000_000).contains(&o.particles),
        "--particles must be in 1..=1000000 (got {})",
        o.particles
    );
    anyhow::ensure!(o.threads >= 1, "--threads must be at least 1");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()?;
    let n = o.particles;
    let baseline = crate::heap::current();
    let (setup, pour_steps) = match o.packing {
        Packing::Lattice => (packing_setup(n), 0),
        Packing::Random => pool.install(|| random_packing_setup(n))?,
    };
    crate::heap::reset_peak();
    let mut dem = NativeDem::new(setup);
    let settle = 1000;
    let (wall, cpu, timed_builds) = pool.install(|| {
        for _ in 0..settle {
            dem.step();
        }
        let builds = dem.neighbour_list_builds();
        let c0 = process_cpu_time();
        let t0 = Instant::now();
        for _ in 0..o.steps {
            dem.step();
        }
        let (wall, cpu) = (t0.elapsed().as_secs_f64(), process_cpu_time() - c0);
        (wall, cpu, dem.neighbour_list_builds() - builds)
    });
    let peak = crate::heap::peak();
    let native_peak_bytes_per_particle =
        crate::heap::installed().then(|| peak.saturating_sub(baseline) as f64 / n as f64);
    let steps = o.steps;
    let yade = if o.yade {
        match time_yade(&dem, steps, o.threads) {
            Ok(t) => YadeOutcome::Timed(t),
            Err(e) => YadeOutcome::NotTimed {
                not_timed: e.to_string(),
            },
        }
    } else {
        YadeOutcome::NotTimed {
            not_timed: "not asked for (--no-yade)".into(),
        }
    };
    let st = &dem.state;
    Ok(DemBench {
        packing: o.packing,
        particles: n,
        threads: o.threads,
        pour_steps,
        settle_steps: settle,
        timed_steps: steps,
        contacts_per_particle: (2 * st.contact_count() + st.wall_contact_count()) as f64 / n as f64,
        wall_time_s: wall,
        cpu_time_s: cpu,
        particle_steps_per_s: n as f64 * steps as f64 / wall,
        neighbour_list_builds: dem.neighbour_list_builds(),
        timed_neighbour_list_builds: timed_builds,
        native_peak_bytes_per_particle,
        speedup_per_core: match &yade {
            YadeOutcome::Timed(y) => Some(n as f64 * steps as f64 / wall / y.particle_steps_per_s),
            YadeOutcome::NotTimed { .. } => None,
        },
        yade,
    })
}

/// CPU time of this process so far [s] (0 if the clock cannot be read).
pub(crate) fn process_cpu_time() -> f64 {
    use nix::time::{clock_gettime, ClockId};
    clock_gettime(ClockId::CLOCK_PROCESS_CPUTIME_ID)
        .map(|t| t.tv_sec() as f64 + 1e-9 * t.tv_nsec() as f64)
        .unwrap_or(0.0)
}

/// YADE (`threads` OpenMP threads) doing `steps` steps from the settled state of `dem`.
fn time_yade(dem: &NativeDem, steps: u64, threads: usize) -> Result<YadeTiming, BackendError> {
    // The engine's scene without its particles (they live in its state), and the
    // particles as they are now (the benchmark's spheres carry no tags).
    let mut setup = dem.setup.clone();
    let p = &dem.state.particles;
    setup.particles = (0..p.len())
        .map(|i| ParticleInit {
            position: p.position[i],
            velocity: p.velocity[i],
            radius: p.radius[i],
            material: p.material[i] as usize,
            fixed: p.fixed[i],
            tag: 0,
        })
        .collect();
    let tmp = tempfile::Builder::new()
        .prefix("yadefoam-bench-dem-")
        .tempdir()?;
    let opts = YadeOptions {
        threads,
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
