//! The YADE DEM backend: a [`DemBackend`] that runs the scene in the real YADE 2023,
//! used as a Python library by a worker process (yade_scripts/worker.py, embedded in this
//! binary and written to the run folder at start).
//!
//! Owns: checking that a [`DemSetup`] can be represented exactly in YADE, resolving the
//! contact parameters per contact class with the same [`StiffnessRule::pair`] the native
//! engine uses (so YADE's contact stiffness is bit-identical; tabulated at start up to
//! [`MAX_STATIC_CLASSES`], registered while running beyond, [`DynamicPairs`]), mapping
//! every wall onto YADE bodies ([`wall_bodies`]), starting the worker with its scene
//! JSON, and one binary STEP/STATE round trip per [`DemBackend::advance`] (a WALL round
//! trip per [`DemBackend::set_wall_enabled`]; layouts in [`frames`]). The mapping of every model onto YADE engines is documented in
//! yade_scripts/README.md. To support a new model: add its data to [`Resolved`] (or read
//! it from the setup in the worker), build it in the worker, and lift its check in
//! [`check_supported`].
//!
//! The worker opens no network port (the `yade` launcher, which opens two, is never
//! used), runs single-threaded by default so that its force sums are reproducible, and
//! is killed with its process group when this value is dropped, or when it misses the
//! deadline of a reply: [`YadeOptions::stall_timeout`] (`run.stall_timeout`) or 50 × its
//! slowest DEM step so far times the steps asked, whichever is longer (the READY frame:
//! [`READY_TIMEOUT`], at least the stall timeout); see `backends::process` `stall.rs`.

pub mod frames;

use std::cell::{Cell, OnceCell, RefCell};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::process::{ChildProcess, SpawnOptions, StdoutUse, DEFAULT_STALL_TIMEOUT, INSTALL_HINT};
use super::{BackendError, ContactForce, DemBackend, DemStats};
use crate::dem::setup::{BoxFace, DampingMass, DemSetup, StiffnessRule, WallShape};

/// The worker script, written into the run folder at start.
pub const WORKER_SCRIPT: &str = include_str!("../../../yade_scripts/worker.py");

/// Name of the worker in errors.
pub const PROGRAM: &str = "yade-worker";

/// Default interpreter: Debian's Python, which has YADE's modules (a pyenv `python3`
/// on PATH does not).
pub const DEFAULT_PYTHON: &str = "/usr/bin/python3";
/// Default folder of YADE's Python package (Debian's yade-double build).
pub const DEFAULT_YADE_PY: &str = "/usr/lib/x86_64-linux-gnu/yade-double/py";

/// Most particle contact classes (distinct material/radius combinations) whose
/// particle–particle pairs are all tabulated at start in YADE's MatchMaker tables (one
/// entry per pair of classes). Beyond it (a polydisperse assembly under a radius-dependent
/// stiffness rule) the worker registers the pairs that may touch as they come within
/// reach ([`DynamicPairs`]); there is no limit on the number of classes.
pub const MAX_STATIC_CLASSES: usize = 200;

/// Time allowed from the worker's start to its READY frame (Python start-up, importing
/// YADE, building the scene), at least [`YadeOptions::stall_timeout`].
pub const READY_TIMEOUT: Duration = Duration::from_secs(120);

/// Worker exit status: YADE cannot be imported.
/// Most contact records a STATE frame may announce per particle (a sphere among equal
/// spheres touches at most 12, and walls and polydispersity add a few tens): more is a
/// damaged frame.
pub const MAX_CONTACTS_PER_PARTICLE: u64 = 1000;

/// Most bytes per particle (and per wall body) a SAVD frame may announce: a body and
/// its share of the interactions take a few hundred bytes in YADE's binary scene.
pub const MAX_CHECKPOINT_BYTES_PER_BODY: u64 = 1 << 16;
/// Time allowed for the worker to serialise or load its scene (SAVE, LOAD).
pub const CHECKPOINT_TIMEOUT: Duration = Duration::from_secs(120);
/// Format of [`YadeCheckpoint`].
const CHECKPOINT_FORMAT: u32 = 1;

const EXIT_UNAVAILABLE: i32 = 3;
/// Worker exit status: the scene uses something YADE cannot represent.
const EXIT_UNSUPPORTED: i32 = 4;

/// Who evaluates the viscous contact dashpot (SPEC §3.4) in a YADE run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum YadeDashpot {
    /// The worker adds F_d = −c v_n inside each step, exactly as the native engine
    /// (no tension clamp unless asked): equal to the native result to rounding, but a
    /// few µs of Python per contact and step.
    #[default]
    Driver,
    /// YADE's own `Law2_ScGeom_FrictViscoPhys_CundallStrackVisco` (C++): fast, but it
    /// multiplies the sphere–sphere normal velocity by (r_a + r_b)/(r_a + r_b − δ), so
    /// the dashpot is stronger by δ/(2r) relative (walls are exact). Equivalent mass
    /// only, no tension clamp option, no tangential dashpot.
    FrictVisco,
}

/// How to run the worker.
#[derive(Debug, Clone, PartialEq)]
pub struct YadeOptions {
    /// Python interpreter that can import YADE. Env `YADEFOAM_PYTHON`.
    pub python: PathBuf,
    /// YADE's Python package folder. Env `YADEFOAM_YADE_PY`.
    pub yade_py: PathBuf,
    /// OpenMP threads of YADE. 1 keeps the force summation order fixed (needed for
    /// digit-level agreement with the native engine). Env `YADEFOAM_YADE_THREADS`.
    pub threads: usize,
    /// Ask for the contact list with every exchange. `None` (default): not until
    /// [`DemBackend::contact_forces`] is first called (that call makes an extra zero-step
    /// exchange), then with every exchange; so a coupled run, which never asks for it,
    /// does not pay for building and decoding the list each step.
    pub contacts_every_exchange: Option<bool>,
    /// Keep the full worker log in `yade.log` of the run folder.
    pub log_file: bool,
    /// Dashpot implementation. Env `YADEFOAM_YADE_DASHPOT` = `driver` | `frict_visco`.
    pub dashpot: YadeDashpot,
    /// How long the worker (for its next command) and the driver (for the worker's state)
    /// poll their pipe before they block: a coupled run's `run.spin_wait` under
    /// `run.lock_step = "spin"` (`backends::placement`); zero otherwise.
    pub spin_wait: Duration,
    /// Floor of the deadline of every reply of the worker (`run.stall_timeout`, default
    /// 60 s): a STEP of k DEM steps is awaited max(stall_timeout, 50 × k × the slowest
    /// time per step so far); a worker that misses it is reported and killed.
    pub stall_timeout: Duration,
}

impl Default for YadeOptions {
    fn default() -> Self {
        let env =
            |k: &str, d: &str| std::env::var_os(k).map_or_else(|| PathBuf::from(d), PathBuf::from);
        YadeOptions {
            python: env("YADEFOAM_PYTHON", DEFAULT_PYTHON),
            yade_py: env("YADEFOAM_YADE_PY", DEFAULT_YADE_PY),
            threads: std::env::var("YADEFOAM_YADE_THREADS")
                .ok()
                .and_then(|s| s.parse().ok())
                .filter(|&n| n > 0)
                .unwrap_or(1),
            contacts_every_exchange: None,
            log_file: true,
            dashpot: match std::env::var("YADEFOAM_YADE_DASHPOT").as_deref() {
                Ok("frict_visco") => YadeDashpot::FrictVisco,
                _ => YadeDashpot::Driver,
            },
            spin_wait: Duration::ZERO,
            stall_timeout: DEFAULT_STALL_TIMEOUT,
        }
    }
}

/// Check quickly (file tests only) that the interpreter and YADE's package exist.
pub fn check_available(opts: &YadeOptions) -> Result<(), BackendError> {
    super::process::require_executable("python3 for YADE", &opts.python)?;
    let init = opts.yade_py.join("yade").join("__init__.py");
    if !init.is_file() {
        return Err(BackendError::Unavailable {
            program: "YADE".into(),
            reason: format!("{} not found; {INSTALL_HINT}", init.display()),
        });
    }
    Ok(())
}

/// Check by importing it that YADE works with `opts.python` (takes about a second).
pub fn check_import(opts: &YadeOptions) -> Result<(), BackendError> {
    check_available(opts)?;
    let out = Command::new(&opts.python)
        .arg("-c")
        .arg("import sys; sys.path.insert(0, sys.argv[1]); import yade")
        .arg(&opts.yade_py)
        .env("OMP_NUM_THREADS", "1")
        .output()
        .map_err(|e| BackendError::Unavailable {
            program: "YADE".into(),
            reason: format!("cannot run {}: {e}; {INSTALL_HINT}", opts.python.display()),
        })?;
    if out.status.success() {
        Ok(())
    } else {
        Err(BackendError::Unavailable {
            program: "YADE".into(),
            reason: format!(
                "{} cannot import yade from {}: {}; {INSTALL_HINT}",
                opts.python.display(),
                opts.yade_py.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            ),
        })
    }
}

/// One YADE material: a contact class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassSpec {
    /// Index into [`DemSetup::materials`].
    pub material: usize,
    pub density: f64,
    /// Radius of the class when the stiffness rule depends on it.
    pub radius: Option<f64>,
    pub wall: bool,
}

/// Contact parameters of a pair of classes, exactly as the native engine resolves them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairSpec {
    pub a: usize,
    pub b: usize,
    pub kn: f64,
    pub ks: f64,
    pub friction: f64,
}

/// Particle–particle pairs of a radius-dependent stiffness rule registered by the worker
/// while it runs (more than [`MAX_STATIC_CLASSES`] classes).
///
/// One YADE material per class. After each run of YADE's collider (and before its
/// interaction loop, so before any new contact gets its physics) the worker finds every
/// pair of particles whose bounds, grown by the collider's Verlet distance, may overlap
/// (a k-d tree in the max norm over the particle centres) and adds the class pairs not
/// yet known to the `kn`/`ks` MatchMakers, with kn, ks computed by the macro–micro
/// formula of [`StiffnessRule::pair`] vectorised in the same operation order (bit
/// identical: checked at start against `check`, computed here with the Rust function).
/// Unregistered pairs would get kn = NaN, loudly.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicPairs {
    /// Macro–micro constants α, β, γ (SPEC §3.2 (a)).
    pub alpha: f64,
    pub beta: f64,
    pub gamma: f64,
    /// tan φ particle–particle.
    pub friction: f64,
    /// Pairs of particle classes with their native parameters, for the worker's check.
    pub check: Vec<PairSpec>,
}

/// One YADE body of a wall (a wall may be several: the faces of a container).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "body", rename_all = "snake_case")]
pub enum WallBody {
    /// `utils.wall(position, axis, sense)`: an axis-aligned one-sided plane.
    Wall {
        axis: usize,
        sense: i32,
        position: f64,
    },
    /// `utils.facet(vertices)`: a two-sided triangle.
    Facet { vertices: [[f64; 3]; 3] },
    /// `utils.box(center, extents)`, rotated by `angle` about `axis` (zero extent along
    /// its local z for a thin rectangle).
    Box {
        center: [f64; 3],
        extents: [f64; 3],
        axis: [f64; 3],
        angle: f64,
    },
}

/// The YADE bodies of one wall.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WallBodies {
    /// Index into [`DemSetup::walls`].
    pub wall: usize,
    pub bodies: Vec<WallBody>,
}

/// Everything the worker needs besides the setup itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Resolved {
    /// Particle classes first, then one class per wall material.
    pub classes: Vec<ClassSpec>,
    pub particle_class: Vec<usize>,
    pub wall_class: Vec<usize>,
    /// Contact parameters of every tabulated pair of classes (all pairs, or only the
    /// particle–wall ones with [`Resolved::dynamic_pairs`]).
    pub pairs: Vec<PairSpec>,
    /// Particle–particle pairs registered while running, for many classes.
    pub dynamic_pairs: Option<DynamicPairs>,
    /// The YADE bodies of every wall, in wall order (after the particles' bodies).
    pub wall_bodies: Vec<WallBodies>,
    /// Particle masses [kg] ([`DemSetup::mass`]).
    pub masses: Vec<f64>,
    /// Moments of inertia I = (2/5) m r² [kg m²] (SPEC §3.3).
    pub inertia: Vec<f64>,
}

fn unsupported(what: impl std::fmt::Display) -> BackendError {
    BackendError::Other(format!("{what} is not supported by the YADE backend"))
}

/// Reject what the chosen dashpot implementation cannot represent.
pub fn check_dashpot(setup: &DemSetup, dashpot: YadeDashpot) -> Result<(), BackendError> {
    let d = &setup.damping;
    if dashpot == YadeDashpot::FrictVisco && d.viscous_ratio != 0.0 {
        if d.clamp_tension {
            return Err(unsupported("clamp_tension with the frict_visco dashpot"));
        }
        if d.viscous_tangential {
            return Err(unsupported(
                "a tangential dashpot with the frict_visco dashpot",
            ));
        }
        if d.viscous_mass != DampingMass::Equivalent {
            return Err(unsupported(
                "viscous_mass = particle with the frict_visco dashpot",
            ));
        }
    }
    Ok(())
}

/// Reject what the YADE backend cannot represent (see yade_scripts/README.md).
pub fn check_supported(setup: &DemSetup) -> Result<(), BackendError> {
    if !(setup.dt.is_finite() && setup.dt > 0.0) {
        return Err(BackendError::Other(format!(
            "DEM time step {} must be positive",
            setup.dt
        )));
    }
    if let Some(c) = setup.blocked_dofs.chars().find(|c| !"xyzXYZ".contains(*c)) {
        return Err(unsupported(format!(
            "blocked_dofs letter {c:?} (allowed: xyzXYZ)"
        )));
    }
    let nmat = setup.materials.len();
    for (i, p) in setup.particles.iter().enumerate() {
        if p.material >= nmat {
            return Err(BackendError::Other(format!(
                "particle {i} names material {}",
                p.material
            )));
        }
    }
    for (k, w) in setup.walls.iter().enumerate() {
        if w.material >= nmat {
            return Err(BackendError::Other(format!(
                "wall {k} names material {}",
                w.material
            )));
        }
        wall_bodies(k, &w.shape)?;
    }
    Ok(())
}

/// Relative tolerance of the rectangle test of a 4-vertex facet.
const RECTANGLE_TOLERANCE: f64 = 1e-12;

/// The YADE bodies representing wall `k` exactly, or why there are none.
///
/// * `plane` along an axis: a `Wall`. Any other plane is refused.
/// * `facet`: a triangle is one `Facet`; a rectangle a `Box` of zero thickness (exact
///   closest point on the rectangle, two-sided like the native facet). A polygon of
///   more vertices, or a non-rectangular quadrilateral, is refused: YADE's facets are
///   triangles, and a polygon split into triangles pushes a sphere on a seam once per
///   triangle where the native facet pushes once. One-sided facets are refused (YADE's
///   facets are two-sided).
/// * `box` (container): one zero-thickness `Box` per closed face. Outside a closed edge
///   YADE counts both faces a sphere touches, where the native container counts one
///   (its seam rule); inside the container both agree.
/// * `block`: a solid `Box`.
/// * `cylinder`: refused (YADE has no sphere–cylinder-wall contact; a mantle of facets
///   would misplace the wall by up to R(1 − cos π/n) for n facets, far more than the
///   overlaps of a contact, so the forces could not match the native ones).
/// * `spheres`: no wall body; its spheres are fixed sphere bodies among the particles.
pub fn wall_bodies(k: usize, shape: &WallShape) -> Result<Vec<WallBody>, BackendError> {
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let block = |min: Vector3<f64>, max: Vector3<f64>| WallBody::Box {
        center: arr(&((min + max) * 0.5)),
        extents: arr(&((max - min) * 0.5)),
        axis: [0.0, 0.0, 1.0],
        angle: 0.0,
    };
    Ok(match shape {
        WallShape::Plane { point, normal } => {
            let axes: Vec<usize> = (0..3).filter(|&a| normal[a] != 0.0).collect();
            if axes.len() != 1 {
                return Err(unsupported(format!(
                    "wall {k}: a plane with normal ({}, {}, {}) that is not along an axis",
                    normal.x, normal.y, normal.z
                )));
            }
            let ax = axes[0];
            vec![WallBody::Wall {
                axis: ax,
                sense: if normal[ax] > 0.0 { 1 } else { -1 },
                position: point[ax],
            }]
        }
        WallShape::Facet {
            vertices,
            one_sided,
        } => {
            if *one_sided {
                return Err(unsupported(format!(
                    "wall {k}: a one-sided facet (YADE's facets are two-sided)"
                )));
            }
            match vertices.len() {
                3 => vec![WallBody::Facet {
                    vertices: [arr(&vertices[0]), arr(&vertices[1]), arr(&vertices[2])],
                }],
                4 if is_rectangle(vertices) => {
                    let (v0, v1, v3) = (vertices[0], vertices[1], vertices[3]);
                    let (a, b) = (v1 - v0, v3 - v0);
                    let u = a.normalize();
                    let w = (b - u * u.dot(&b)).normalize();
                    let n = u.cross(&w);
                    let rot = nalgebra::Rotation3::from_basis_unchecked(&[u, w, n]);
                    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
                    let (axis, angle) = q
                        .axis_angle()
                        .map_or(([0.0, 0.0, 1.0], 0.0), |(ax, an)| (arr(&ax), an));
                    vec![WallBody::Box {
                        center: arr(&(v0 + (a + b) * 0.5)),
                        extents: [0.5 * a.norm(), 0.5 * b.norm(), 0.0],
                        axis,
                        angle,
                    }]
                }
                m => {
                    return Err(unsupported(format!(
                        "wall {k}: a facet with {m} vertices that is not a triangle or a \
                         rectangle (YADE's facets are triangles, and a polygon split into \
                         triangles pushes a sphere on a seam once per triangle; give the \
                         polygon as triangles, which both engines treat alike, or run it \
                         with --dem native)"
                    )))
                }
            }
        }
        WallShape::Box { min, max, open } => BoxFace::ALL
            .into_iter()
            .filter(|f| !open.contains(f))
            .map(|f| {
                let (a, c) = (
                    f.axis(),
                    if f.is_high() {
                        max[f.axis()]
                    } else {
                        min[f.axis()]
                    },
                );
                let (mut lo, mut hi) = (*min, *max);
                lo[a] = c;
                hi[a] = c;
                block(lo, hi)
            })
            .collect(),
        WallShape::Block { min, max } => {
            if (0..3).any(|a| max[a] <= min[a]) {
                return Err(BackendError::Other(format!("wall {k}: empty block")));
            }
            vec![block(*min, *max)]
        }
        WallShape::Cylinder { .. } => {
            return Err(unsupported(format!(
                "wall {k}: a cylinder (YADE has no sphere–cylinder-wall contact, and a \
                 mantle of facets misplaces the wall by up to R(1 − cos π/n) for n facets, \
                 far more than a contact's overlap, so its forces would not match the \
                 native engine's; run this scene with --dem native)"
            )))
        }
        WallShape::Spheres { .. } => Vec::new(),
    })
}

/// Whether four vertices make a rectangle (a parallelogram with a right angle).
fn is_rectangle(v: &[Vector3<f64>]) -> bool {
    let size = (v[2] - v[0]).norm();
    let (a, b) = (v[1] - v[0], v[3] - v[0]);
    ((v[0] + v[2]) - (v[1] + v[3])).norm() <= RECTANGLE_TOLERANCE * size
        && a.dot(&b).abs() <= RECTANGLE_TOLERANCE * a.norm() * b.norm()
}

/// Contact classes and their pair table (SPEC §3.2 through [`StiffnessRule::pair`]).
pub fn resolve(setup: &DemSetup) -> Result<Resolved, BackendError> {
    check_supported(setup)?;
    let by_radius = matches!(setup.stiffness, StiffnessRule::MacroMicro { .. });
    let mut classes: Vec<ClassSpec> = Vec::new();
    let mut class_radius: Vec<f64> = Vec::new();
    let mut index: HashMap<(usize, u64), usize> = HashMap::new();
    let mut particle_class = Vec::with_capacity(setup.particles.len());
    for p in &setup.particles {
        let key = (p.material, if by_radius { p.radius.to_bits() } else { 0 });
        let next = classes.len();
        let k = *index.entry(key).or_insert(next);
        if k == next {
            classes.push(ClassSpec {
                material: p.material,
                density: setup.materials[p.material].density,
                radius: by_radius.then_some(p.radius),
                wall: false,
            });
            class_radius.push(p.radius);
        }
        particle_class.push(k);
    }
    let nparticle_classes = classes.len();
    let dynamic = nparticle_classes > MAX_STATIC_CLASSES;
    let mut wall_index: HashMap<usize, usize> = HashMap::new();
    let mut wall_class = Vec::with_capacity(setup.walls.len());
    for w in &setup.walls {
        let next = classes.len();
        let k = *wall_index.entry(w.material).or_insert(next);
        if k == next {
            classes.push(ClassSpec {
                material: w.material,
                density: setup.materials[w.material].density,
                radius: None,
                wall: true,
            });
        }
        wall_class.push(k);
    }
    let pp_pair = |a: usize, b: usize| {
        let (ra, ma) = (class_radius[a], &setup.materials[classes[a].material]);
        let (rb, mb) = (class_radius[b], &setup.materials[classes[b].material]);
        let p = setup
            .stiffness
            .pair(ra, ma, Some((rb, mb)), None, setup.friction_pp);
        PairSpec {
            a,
            b,
            kn: p.kn,
            ks: p.ks,
            friction: p.friction,
        }
    };
    let dynamic_pairs = match setup.stiffness {
        StiffnessRule::MacroMicro { alpha, beta, gamma } if dynamic => {
            // A spread of class pairs for the worker's check of its formula.
            let step = (nparticle_classes / 64).max(1);
            let mut check = Vec::new();
            for a in (0..nparticle_classes).step_by(step) {
                for b in (a..nparticle_classes).step_by(step * 7 + 1) {
                    check.push(pp_pair(a, b));
                }
                check.push(pp_pair(a, nparticle_classes - 1));
            }
            Some(DynamicPairs {
                alpha,
                beta,
                gamma,
                friction: setup.friction_pp,
                check,
            })
        }
        _ => None,
    };
    let mut pairs = Vec::new();
    for a in 0..nparticle_classes {
        let (ra, ma) = (class_radius[a], &setup.materials[classes[a].material]);
        if dynamic_pairs.is_none() {
            pairs.extend((a..nparticle_classes).map(|b| pp_pair(a, b)));
        }
        for (w, wc) in classes.iter().enumerate().skip(nparticle_classes) {
            let mw = &setup.materials[wc.material];
            let p = setup
                .stiffness
                .pair(ra, ma, None, Some(mw), setup.friction_pw);
            pairs.push(PairSpec {
                a,
                b: w,
                kn: p.kn,
                ks: p.ks,
                friction: p.friction,
            });
        }
    }
    let wall_bodies = setup
        .walls
        .iter()
        .enumerate()
        .map(|(k, w)| {
            Ok(WallBodies {
                wall: k,
                bodies: wall_bodies(k, &w.shape)?,
            })
        })
        .collect::<Result<Vec<_>, BackendError>>()?;
    let masses: Vec<f64> = (0..setup.particles.len()).map(|i| setup.mass(i)).collect();
    let inertia = setup
        .particles
        .iter()
        .zip(&masses)
        .map(|(p, m)| 0.4 * m * p.radius * p.radius)
        .collect();
    Ok(Resolved {
        classes,
        particle_class,
        wall_class,
        pairs,
        dynamic_pairs,
        wall_bodies,
        masses,
        inertia,
    })
}

#[derive(Serialize)]
struct SceneJson<'a> {
    setup: &'a DemSetup,
    resolved: &'a Resolved,
    options: WorkerOptions,
}

#[derive(Serialize)]
struct WorkerOptions {
    dashpot: YadeDashpot,
    /// Seconds the worker polls stdin for its next frame before it blocks.
    spin_wait_s: f64,
}

/// The YADE DEM engine (see the module documentation).
#[derive(Debug)]
pub struct YadeDem {
    child: RefCell<ChildProcess>,
    n: usize,
    radii: Vec<f64>,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    stats: DemStats,
    iter: u64,
    time: f64,
    /// Angular velocities of the current state, once fetched.
    angular: OnceCell<Vec<Vector3<f64>>>,
    /// Ask for the angular velocities with every exchange (after the first request).
    angular_every_exchange: Cell<bool>,
    /// Kind of each wall (for `set_wall_enabled`).
    wall_kinds: Vec<&'static str>,
    contacts_every_exchange: Cell<bool>,
    /// [`YadeOptions::contacts_every_exchange`] was left to the backend.
    contacts_adaptive: bool,
    /// Contacts of the current state, when fetched.
    contacts: RefCell<Option<Vec<ContactForce>>>,
    /// An error met inside [`DemBackend::contact_forces`], reported by the next call.
    deferred: RefCell<Option<BackendError>>,
    finished: bool,
}

impl YadeDem {
    /// Start the worker on `setup` with default [`YadeOptions`]; `workdir` receives the
    /// worker script, the scene JSON and `yade.log`.
    pub fn start(setup: &DemSetup, workdir: &Path) -> Result<Self, BackendError> {
        Self::start_with(setup, workdir, &YadeOptions::default())
    }

    /// Start the worker with explicit options.
    pub fn start_with(
        setup: &DemSetup,
        workdir: &Path,
        opts: &YadeOptions,
    ) -> Result<Self, BackendError> {
        let resolved = resolve(setup)?;
        check_dashpot(setup, opts.dashpot)?;
        check_available(opts)?;
        std::fs::create_dir_all(workdir)?;
        let script = workdir.join("yade_worker.py");
        std::fs::write(&script, WORKER_SCRIPT)?;
        let scene = workdir.join("yade_scene.json");
        let json = serde_json::to_vec(&SceneJson {
            setup,
            resolved: &resolved,
            options: WorkerOptions {
                dashpot: opts.dashpot,
                spin_wait_s: opts.spin_wait.as_secs_f64(),
            },
        })
        .map_err(|e| BackendError::Other(format!("cannot encode the YADE scene: {e}")))?;
        std::fs::write(&scene, json)?;

        let mut cmd = Command::new(&opts.python);
        cmd.arg(&script)
            .arg(&scene)
            .current_dir(workdir)
            .env("OMP_NUM_THREADS", opts.threads.to_string())
            .env("YADEFOAM_YADE_PY", &opts.yade_py)
            .env("PYTHONDONTWRITEBYTECODE", "1");
        let spawn = SpawnOptions {
            stdout: StdoutUse::Frames,
            stdin: true,
            log_file: opts.log_file.then(|| workdir.join("yade.log")),
            spin_wait: opts.spin_wait,
            stall_timeout: opts.stall_timeout,
            ..SpawnOptions::default()
        };
        let mut child = ChildProcess::spawn(PROGRAM, cmd, &spawn)?;
        let mut ready = [0u8; frames::READY_LEN];
        if let Err(e) = child.read_exact_within(&mut ready, READY_TIMEOUT) {
            return Err(startup_error(&child, e));
        }
        let n = frames::decode_ready(&ready).map_err(|e| protocol(e.0))?;
        if n as usize != setup.particles.len() {
            return Err(protocol(format!(
                "worker built {n} particles, the scene has {}",
                setup.particles.len()
            )));
        }
        let n = n as usize;
        Ok(YadeDem {
            child: RefCell::new(child),
            n,
            radii: setup.particles.iter().map(|p| p.radius).collect(),
            positions: setup.particles.iter().map(|p| p.position).collect(),
            velocities: setup
                .particles
                .iter()
                .map(|p| {
                    if p.fixed {
                        Vector3::zeros()
                    } else {
                        p.velocity
                    }
                })
                .collect(),
            stats: DemStats::default(),
            iter: 0,
            time: 0.0,
            angular: OnceCell::new(),
            angular_every_exchange: Cell::new(false),
            wall_kinds: setup.walls.iter().map(|w| w.shape.kind()).collect(),
            contacts_every_exchange: Cell::new(opts.contacts_every_exchange.unwrap_or(false)),
            contacts_adaptive: opts.contacts_every_exchange.is_none(),
            contacts: RefCell::new(None),
            deferred: RefCell::new(None),
            finished: false,
        })
    }

    /// Process id of the worker (also its process-group id).
    pub fn worker_pid(&self) -> u32 {
        self.child.borrow().pid()
    }

    /// Last lines of the worker's log.
    pub fn last_lines(&self) -> String {
        self.child.borrow().last_lines()
    }

    /// One STEP round trip; updates the state (and returns the contacts and angular
    /// velocities when asked).
    #[allow(clippy::too_many_arguments)]
    fn exchange(
        child: &mut ChildProcess,
        nsteps: u64,
        forces: Option<&[Vector3<f64>]>,
        want_contacts: bool,
        want_angular: bool,
        n: usize,
        positions: &mut [Vector3<f64>],
        velocities: &mut [Vector3<f64>],
    ) -> Result<Exchanged, BackendError> {
        // The deadline of the reply grows with the steps asked (`stall.rs`).
        child.write_request(
            &frames::encode_step(nsteps, forces, want_contacts, want_angular),
            nsteps,
        )?;
        let mut head = [0u8; frames::STATE_HEAD_LEN];
        child.read_exact(&mut head)?;
        let head = frames::decode_state_head(&head).map_err(|e| child.corrupt(e.0))?;
        if head.particles as usize != n {
            return Err(child.corrupt(format!(
                "state of {} particles, expected {n}",
                head.particles
            )));
        }
        // Vectors and statistics in one read.
        let mut buf = vec![0u8; 48 * n + frames::STATE_STATS_LEN];
        child.read_exact(&mut buf)?;
        frames::decode_vectors(&buf[..24 * n], positions);
        frames::decode_vectors(&buf[24 * n..48 * n], velocities);
        let stats = frames::decode_stats(buf[48 * n..].try_into().expect("stats block"));
        let angular = if want_angular {
            let mut ab = vec![0u8; 24 * n];
            child.read_exact(&mut ab)?;
            let mut w = vec![Vector3::zeros(); n];
            frames::decode_vectors(&ab, &mut w);
            Some(w)
        } else {
            None
        };
        let contacts = if want_contacts {
            let mut k = [0u8; 8];
            child.read_exact(&mut k)?;
            let nc = u64::from_le_bytes(k);
            // A count no packing reaches is a damaged frame: refused before its records
            // are allocated.
            if nc > MAX_CONTACTS_PER_PARTICLE * n.max(1) as u64 {
                return Err(child.corrupt(format!(
                    "{nc} contact records for {n} particles (more than \
                     {MAX_CONTACTS_PER_PARTICLE} per particle)"
                )));
            }
            let nc = nc as usize;
            if nc != stats.contacts {
                return Err(child.corrupt(format!(
                    "{nc} contact records for {} contacts",
                    stats.contacts
                )));
            }
            let mut cb = vec![0u8; frames::CONTACT_LEN * nc];
            child.read_exact(&mut cb)?;
            Some(frames::decode_contacts(&cb))
        } else {
            None
        };
        Ok(Exchanged {
            head,
            stats,
            contacts,
            angular,
        })
    }
}

/// The checkpoint of the YADE engine: YADE's own binary serialisation of the scene and
/// the worker's state (SAVE), with what this side keeps of the last STATE frame, so that
/// a resumed run sees the same positions, velocities and statistics before its next step.
#[derive(Serialize, Deserialize)]
struct YadeCheckpoint {
    format: u32,
    iter: u64,
    time: f64,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    angular: Option<Vec<Vector3<f64>>>,
    stats: DemStats,
    angular_every_exchange: bool,
    contacts_every_exchange: bool,
    #[serde(with = "serde_bytes")]
    scene: Vec<u8>,
    #[serde(with = "serde_bytes")]
    worker: Vec<u8>,
}

/// What one STEP round trip brought back.
struct Exchanged {
    head: frames::StateHead,
    stats: DemStats,
    contacts: Option<Vec<ContactForce>>,
    angular: Option<Vec<Vector3<f64>>>,
}

fn protocol(reason: String) -> BackendError {
    BackendError::Protocol {
        program: PROGRAM.into(),
        reason,
    }
}

/// Map a worker that died before READY onto the error its exit status stands for.
fn startup_error(child: &ChildProcess, err: BackendError) -> BackendError {
    let code = child.exit_status().and_then(|s| s.code());
    match code {
        Some(EXIT_UNAVAILABLE) => BackendError::Unavailable {
            program: "YADE".into(),
            reason: format!(
                "the worker cannot import YADE; {INSTALL_HINT}\n{}",
                child.last_lines()
            ),
        },
        Some(EXIT_UNSUPPORTED) => {
            let line = child
                .last_lines()
                .lines()
                .rev()
                .find(|l| l.contains("not supported"))
                .map_or_else(|| "the scene".to_string(), str::to_string);
            BackendError::Other(line)
        }
        _ => err,
    }
}

impl DemBackend for YadeDem {
    fn name(&self) -> &'static str {
        "yade"
    }

    fn processes(&self) -> Vec<u32> {
        if self.finished {
            Vec::new()
        } else {
            vec![self.worker_pid()]
        }
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn steps_done(&self) -> u64 {
        self.iter
    }

    fn advance(
        &mut self,
        steps: u64,
        external_forces: &[Vector3<f64>],
    ) -> Result<(), BackendError> {
        if let Some(e) = self.deferred.borrow_mut().take() {
            return Err(e);
        }
        if self.finished {
            return Err(protocol("advance after finish".into()));
        }
        if !external_forces.is_empty() && external_forces.len() != self.n {
            return Err(BackendError::Other(format!(
                "{} external forces for {} particles",
                external_forces.len(),
                self.n
            )));
        }
        let forces = external_forces
            .iter()
            .any(|f| *f != Vector3::zeros())
            .then_some(external_forces);
        let x = Self::exchange(
            self.child.get_mut(),
            steps,
            forces,
            self.contacts_every_exchange.get(),
            self.angular_every_exchange.get(),
            self.n,
            &mut self.positions,
            &mut self.velocities,
        )?;
        self.iter = x.head.iter;
        self.time = x.head.time;
        self.stats = x.stats;
        *self.contacts.get_mut() = x.contacts;
        self.angular = OnceCell::new();
        if let Some(w) = x.angular {
            let _ = self.angular.set(w);
        }
        Ok(())
    }

    fn angular_velocities(&self) -> &[Vector3<f64>] {
        self.angular.get_or_init(|| {
            let zeros = || vec![Vector3::zeros(); self.n];
            if self.finished {
                return zeros();
            }
            // A zero-step exchange returns the current state with them; a caller that
            // asks once asks again, so from now on every exchange carries them.
            self.angular_every_exchange.set(true);
            let mut pos = vec![Vector3::zeros(); self.n];
            let mut vel = vec![Vector3::zeros(); self.n];
            let mut child = self.child.borrow_mut();
            match Self::exchange(&mut child, 0, None, false, true, self.n, &mut pos, &mut vel) {
                Ok(Exchanged {
                    angular: Some(w), ..
                }) => w,
                Ok(_) => zeros(),
                Err(e) => {
                    *self.deferred.borrow_mut() = Some(e);
                    zeros()
                }
            }
        })
    }

    fn set_wall_enabled(&mut self, wall: usize, enabled: bool) -> Result<(), BackendError> {
        if let Some(e) = self.deferred.get_mut().take() {
            return Err(e);
        }
        match self.wall_kinds.get(wall) {
            None => {
                return Err(BackendError::Other(format!(
                    "wall {wall} does not exist (the scene has {} walls)",
                    self.wall_kinds.len()
                )))
            }
            Some(&"spheres") => {
                return Err(BackendError::Other(format!(
                    "wall {wall} is a wall of fixed spheres, made of particles; it cannot be \
                     disabled"
                )))
            }
            Some(_) => {}
        }
        if self.finished {
            return Err(protocol("set_wall_enabled after finish".into()));
        }
        let child = self.child.get_mut();
        child.write_all(&frames::encode_wall(wall as u64, enabled))?;
        let mut b = [0u8; frames::WALL_DONE_LEN];
        child.read_exact(&mut b)?;
        let status = frames::decode_wall_done(&b).map_err(|e| protocol(e.0))?;
        if status != 0 {
            return Err(protocol(format!("the worker could not change wall {wall}")));
        }
        // The contacts of the current state changed (the wall's are dropped).
        *self.contacts.get_mut() = None;
        Ok(())
    }

    fn can_checkpoint(&self) -> bool {
        true
    }

    fn save_state(&self) -> Result<Vec<u8>, BackendError> {
        if self.finished {
            return Err(protocol("save_state after finish".into()));
        }
        let mut child = self.child.borrow_mut();
        child.write_all(&frames::encode_save())?;
        let mut head = [0u8; frames::SAVED_HEAD_LEN];
        child.read_exact_within(&mut head, CHECKPOINT_TIMEOUT)?;
        let (ls, le) = frames::decode_saved_head(&head).map_err(|e| child.corrupt(e.0))?;
        let bound = MAX_CHECKPOINT_BYTES_PER_BODY * (self.n + self.wall_kinds.len() + 1) as u64;
        if ls.saturating_add(le) > bound {
            return Err(child.corrupt(format!(
                "a checkpoint of {ls} + {le} bytes for {} particles (more than {bound})",
                self.n
            )));
        }
        let mut scene = vec![0u8; ls as usize];
        child.read_exact_within(&mut scene, CHECKPOINT_TIMEOUT)?;
        let mut worker = vec![0u8; le as usize];
        child.read_exact_within(&mut worker, CHECKPOINT_TIMEOUT)?;
        drop(child);
        let cp = YadeCheckpoint {
            format: CHECKPOINT_FORMAT,
            iter: self.iter,
            time: self.time,
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            angular: self.angular.get().cloned(),
            stats: self.stats,
            angular_every_exchange: self.angular_every_exchange.get(),
            contacts_every_exchange: self.contacts_every_exchange.get(),
            scene,
            worker,
        };
        rmp_serde::to_vec(&cp).map_err(|e| BackendError::Other(format!("YADE state: {e}")))
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), BackendError> {
        let cp: YadeCheckpoint = rmp_serde::from_slice(state)
            .map_err(|e| BackendError::Other(format!("the checkpointed YADE state: {e}")))?;
        if cp.format != CHECKPOINT_FORMAT {
            return Err(BackendError::Other(format!(
                "the checkpointed YADE state is of format {}, this program reads {}",
                cp.format, CHECKPOINT_FORMAT
            )));
        }
        if cp.positions.len() != self.n || cp.velocities.len() != self.n {
            return Err(BackendError::Other(format!(
                "the checkpointed YADE state has {} particles; the scene has {}",
                cp.positions.len(),
                self.n
            )));
        }
        if self.finished {
            return Err(protocol("restore_state after finish".into()));
        }
        let child = self.child.get_mut();
        child.write_all(&frames::encode_load(&cp.scene, &cp.worker))?;
        let mut b = [0u8; frames::LOADED_LEN];
        // A worker that cannot load it exits with its traceback, in the error's last lines.
        child.read_exact_within(&mut b, CHECKPOINT_TIMEOUT)?;
        let (iter, time) = frames::decode_loaded(&b).map_err(|e| child.corrupt(e.0))?;
        if iter != cp.iter || time.to_bits() != cp.time.to_bits() {
            return Err(child.corrupt(format!(
                "the loaded scene is at step {iter}, t = {time:e} s; the checkpoint at step {}, \
                 t = {:e} s",
                cp.iter, cp.time
            )));
        }
        self.iter = cp.iter;
        self.time = cp.time;
        self.positions = cp.positions;
        self.velocities = cp.velocities;
        self.stats = cp.stats;
        self.angular = OnceCell::new();
        if let Some(w) = cp.angular {
            let _ = self.angular.set(w);
        }
        self.angular_every_exchange.set(cp.angular_every_exchange);
        self.contacts_every_exchange.set(cp.contacts_every_exchange);
        *self.contacts.get_mut() = None;
        Ok(())
    }

    fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    fn velocities(&self) -> &[Vector3<f64>] {
        &self.velocities
    }

    fn radii(&self) -> &[f64] {
        &self.radii
    }

    fn stats(&self) -> DemStats {
        self.stats
    }

    fn contact_forces(&self) -> Vec<ContactForce> {
        if let Some(c) = self.contacts.borrow().as_ref() {
            return c.clone();
        }
        if self.finished {
            return Vec::new();
        }
        // A zero-step exchange returns the current state with its contacts; a caller
        // that asks once asks again, so from now on every exchange carries them.
        if self.contacts_adaptive {
            self.contacts_every_exchange.set(true);
        }
        let mut pos = vec![Vector3::zeros(); self.n];
        let mut vel = vec![Vector3::zeros(); self.n];
        let mut child = self.child.borrow_mut();
        match Self::exchange(&mut child, 0, None, true, false, self.n, &mut pos, &mut vel) {
            Ok(Exchanged {
                contacts: Some(c), ..
            }) => {
                *self.contacts.borrow_mut() = Some(c.clone());
                c
            }
            Ok(_) => Vec::new(),
            Err(e) => {
                *self.deferred.borrow_mut() = Some(e);
                Vec::new()
            }
        }
    }

    fn finish(&mut self) -> Result<(), BackendError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        let child = self.child.get_mut();
        child.write_all(&frames::encode_quit())?;
        child.close_stdin();
        match child.wait_timeout(Duration::from_secs(10)) {
            Some(s) if s.success() => Ok(()),
            Some(_) => Err(child.failure("failed on quit")),
            None => {
                child.kill();
                Err(BackendError::ChildFailed {
                    program: PROGRAM.into(),
                    reason: "did not exit within 10 s of QUIT and was killed".into(),
                    last_lines: child.last_lines(),
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::setup::{DampingSetup, FirstStepMode, Material, ParticleInit, Wall};

    fn setup(rule: StiffnessRule, radii: &[f64]) -> DemSetup {
        let m = |d: f64| Material {
            name: "m".into(),
            density: d,
            young: 1.6916e6,
            poisson: 0.0,
            kn: 4.0e5,
            ks: 4.0e5,
        };
        DemSetup {
            dt: 1e-3,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            first_step: FirstStepMode::Yade,
            blocked_dofs: "xyXYZ".into(),
            materials: vec![m(2600.0), m(5200.0)],
            particles: radii
                .iter()
                .enumerate()
                .map(|(i, &r)| ParticleInit {
                    position: Vector3::new(0.0, 0.0, i as f64),
                    velocity: Vector3::zeros(),
                    radius: r,
                    material: i % 2,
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
            stiffness: rule,
            friction_pp: 0.5,
            friction_pw: 0.25,
            damping: DampingSetup::default(),
            generation: Vec::new(),
        }
    }

    #[test]
    fn pair_table_uses_the_native_rule_for_every_pair() {
        let s = setup(StiffnessRule::Series, &[0.1, 0.1, 0.1]);
        let r = resolve(&s).unwrap();
        // two particle materials and one wall class
        assert_eq!(r.classes.len(), 3);
        assert_eq!(r.particle_class, vec![0, 1, 0]);
        assert_eq!(r.wall_class, vec![2]);
        for p in &r.pairs {
            let ma = &s.materials[r.classes[p.a].material];
            let mb = &s.materials[r.classes[p.b].material];
            let want = if r.classes[p.b].wall {
                s.stiffness.pair(0.1, ma, None, Some(mb), s.friction_pw)
            } else {
                s.stiffness
                    .pair(0.1, ma, Some((0.1, mb)), None, s.friction_pp)
            };
            assert_eq!((p.kn, p.ks, p.friction), (want.kn, want.ks, want.friction));
        }
        assert_eq!(r.pairs.len(), 3 + 2);
    }

    #[test]
    fn macro_micro_classes_by_radius_and_dynamic_pairs_beyond_the_table() {
        let rule = StiffnessRule::MacroMicro {
            alpha: 2.5,
            beta: 2.0,
            gamma: 2.65,
        };
        let r = resolve(&setup(rule, &[0.1, 0.2, 0.1, 0.2])).unwrap();
        assert_eq!(r.particle_class, vec![0, 1, 0, 1]);
        assert!(r.dynamic_pairs.is_none());
        assert_eq!(r.pairs.len(), 3 + 2);
        let radii: Vec<f64> = (0..5000).map(|i| 0.1 + 1e-5 * i as f64).collect();
        let s = setup(rule, &radii);
        let r = resolve(&s).unwrap();
        let d = r.dynamic_pairs.as_ref().expect("dynamic pairs");
        // only the particle–wall pairs are tabulated
        assert_eq!(r.pairs.len(), 5000);
        assert!(r.pairs.iter().all(|p| r.classes[p.b].wall));
        assert!(d.check.len() > 100);
        for p in &d.check {
            let (ca, cb) = (&r.classes[p.a], &r.classes[p.b]);
            let want = s.stiffness.pair(
                ca.radius.unwrap(),
                &s.materials[ca.material],
                Some((cb.radius.unwrap(), &s.materials[cb.material])),
                None,
                s.friction_pp,
            );
            assert_eq!((p.kn, p.ks), (want.kn, want.ks));
        }
    }

    #[test]
    fn wall_kinds_map_onto_yade_bodies_or_are_refused() {
        let v = Vector3::new;
        let tri = WallShape::Facet {
            vertices: vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
            one_sided: false,
        };
        assert!(matches!(
            wall_bodies(0, &tri).unwrap()[..],
            [WallBody::Facet { .. }]
        ));
        // a tilted rectangle: a thin box whose rotation maps local x, y onto its edges
        let (sn, cs) = 0.3f64.sin_cos();
        let (e1, e2) = (v(2.0 * cs, 0.0, 2.0 * sn), v(0.0, 1.0, 0.0));
        let o = v(1.0, 2.0, 3.0);
        let rect = WallShape::Facet {
            vertices: vec![o, o + e1, o + e1 + e2, o + e2],
            one_sided: false,
        };
        let b = wall_bodies(0, &rect).unwrap();
        let WallBody::Box {
            center,
            extents,
            axis,
            angle,
        } = b[0]
        else {
            panic!("{b:?}")
        };
        assert!((v(center[0], center[1], center[2]) - (o + (e1 + e2) * 0.5)).norm() < 1e-14);
        assert!((extents[0] - 1.0).abs() < 1e-14 && (extents[1] - 0.5).abs() < 1e-14);
        assert_eq!(extents[2], 0.0);
        let q = nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(v(axis[0], axis[1], axis[2])),
            angle,
        );
        assert!((q * v(1.0, 0.0, 0.0) - e1 / 2.0).norm() < 1e-14);
        assert!((q * v(0.0, 1.0, 0.0) - e2).norm() < 1e-14);
        // a container: one body per closed face
        let bx = WallShape::Box {
            min: v(0.0, 0.0, 0.0),
            max: v(1.0, 1.0, 1.0),
            open: vec![crate::dem::setup::BoxFace::Zmax],
        };
        assert_eq!(wall_bodies(0, &bx).unwrap().len(), 5);
        let refused = |shape: WallShape| wall_bodies(2, &shape).unwrap_err().to_string();
        let e = refused(WallShape::Cylinder {
            start: v(0.0, 0.0, 0.0),
            end: v(0.0, 0.0, 1.0),
            radius: 0.5,
            cap_start: true,
            cap_end: false,
        });
        assert!(
            e.contains("wall 2: a cylinder") && e.contains("--dem native"),
            "{e}"
        );
        let e = refused(WallShape::Facet {
            vertices: vec![o, o + e1, o + e1 * 1.5 + e2, o + e2],
            one_sided: false,
        });
        assert!(
            e.contains("4 vertices that is not a triangle or a rectangle"),
            "{e}"
        );
        let e = refused(WallShape::Facet {
            vertices: vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
            one_sided: true,
        });
        assert!(e.contains("one-sided facet"), "{e}");
    }

    #[test]
    fn oblique_plane_is_rejected() {
        let mut s = setup(StiffnessRule::Series, &[0.1]);
        s.walls[0].shape = WallShape::Plane {
            point: Vector3::zeros(),
            normal: Vector3::new(0.0, 1.0, 1.0),
        };
        let err = check_supported(&s).unwrap_err().to_string();
        assert!(err.contains("not supported by the YADE backend"), "{err}");
    }
}
