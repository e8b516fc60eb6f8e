//! The YADE DEM backend: a [`DemBackend`] that runs the scene in the real YADE 2023,
//! used as a Python library by a worker process (yade_scripts/worker.py, embedded in this
//! binary and written to the run folder at start).
//!
//! Owns: checking that a [`DemSetup`] can be represented exactly in YADE, resolving the
//! contact parameters per contact class with the same [`StiffnessRule::pair`] the native
//! engine uses (so YADE's contact stiffness is bit-identical), starting the worker with
//! its scene JSON, and one binary STEP/STATE round trip per [`DemBackend::advance`]
//! (layouts in [`frames`]). The mapping of every model onto YADE engines is documented in
//! yade_scripts/README.md. To support a new model: add its data to [`Resolved`] (or read
//! it from the setup in the worker), build it in the worker, and lift its check in
//! [`check_supported`].
//!
//! The worker opens no network port (the `yade` launcher, which opens two, is never
//! used), runs single-threaded by default so that its force sums are reproducible, and
//! is killed with its process group when this value is dropped.

pub mod frames;

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use nalgebra::Vector3;
use serde::Serialize;

use super::process::{ChildProcess, SpawnOptions, StdoutUse, INSTALL_HINT};
use super::{BackendError, ContactForce, DemBackend, DemStats};
use crate::dem::setup::{DampingMass, DemSetup, StiffnessRule, WallShape};

/// The worker script, written into the run folder at start.
pub const WORKER_SCRIPT: &str = include_str!("../../../yade_scripts/worker.py");

/// Name of the worker in errors.
pub const PROGRAM: &str = "yade-worker";

/// Default interpreter: Debian's Python, which has YADE's modules (a pyenv `python3`
/// on PATH does not).
pub const DEFAULT_PYTHON: &str = "/usr/bin/python3";
/// Default folder of YADE's Python package (Debian's yade-double build).
pub const DEFAULT_YADE_PY: &str = "/usr/lib/x86_64-linux-gnu/yade-double/py";

/// Most contact classes (distinct particle material/radius combinations) the YADE
/// backend accepts; every pair of classes is one entry of YADE's MatchMaker tables.
pub const MAX_CLASSES: usize = 200;

/// Worker exit status: YADE cannot be imported.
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

/// Everything the worker needs besides the setup itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Resolved {
    /// Particle classes first, then one class per wall material.
    pub classes: Vec<ClassSpec>,
    pub particle_class: Vec<usize>,
    pub wall_class: Vec<usize>,
    pub pairs: Vec<PairSpec>,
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
        match w.shape {
            WallShape::Plane { normal, .. } => {
                if normal.iter().filter(|c| **c != 0.0).count() != 1 {
                    return Err(unsupported(format!(
                        "wall {k}: a plane with normal ({}, {}, {}) that is not along an axis",
                        normal.x, normal.y, normal.z
                    )));
                }
            }
            WallShape::Box { min, max } => {
                if (0..3).any(|a| max[a] <= min[a]) {
                    return Err(BackendError::Other(format!("wall {k}: empty box")));
                }
            }
        }
    }
    Ok(())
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
    if nparticle_classes > MAX_CLASSES {
        return Err(unsupported(format!(
            "a scene with {nparticle_classes} distinct particle material/radius classes under the \
             macro-micro stiffness rule (polydisperse; at most {MAX_CLASSES})"
        )));
    }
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
    let mut pairs = Vec::new();
    for a in 0..nparticle_classes {
        let (ra, ma) = (class_radius[a], &setup.materials[classes[a].material]);
        for b in a..nparticle_classes {
            let (rb, mb) = (class_radius[b], &setup.materials[classes[b].material]);
            let p = setup
                .stiffness
                .pair(ra, ma, Some((rb, mb)), None, setup.friction_pp);
            pairs.push(PairSpec {
                a,
                b,
                kn: p.kn,
                ks: p.ks,
                friction: p.friction,
            });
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
            ..SpawnOptions::default()
        };
        let mut child = ChildProcess::spawn(PROGRAM, cmd, &spawn)?;
        let mut ready = [0u8; frames::READY_LEN];
        if let Err(e) = child.read_exact(&mut ready) {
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

    /// One STEP round trip; updates the state (and the contact cache when asked).
    fn exchange(
        child: &mut ChildProcess,
        nsteps: u64,
        forces: Option<&[Vector3<f64>]>,
        want_contacts: bool,
        n: usize,
        positions: &mut [Vector3<f64>],
        velocities: &mut [Vector3<f64>],
    ) -> Result<(frames::StateHead, DemStats, Option<Vec<ContactForce>>), BackendError> {
        child.write_all(&frames::encode_step(nsteps, forces, want_contacts))?;
        let mut head = [0u8; frames::STATE_HEAD_LEN];
        child.read_exact(&mut head)?;
        let head = frames::decode_state_head(&head).map_err(|e| protocol(e.0))?;
        if head.particles as usize != n {
            return Err(protocol(format!(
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
        let contacts = if want_contacts {
            let mut k = [0u8; 8];
            child.read_exact(&mut k)?;
            let nc = u64::from_le_bytes(k) as usize;
            if nc != stats.contacts {
                return Err(protocol(format!(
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
        Ok((head, stats, contacts))
    }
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
        let (head, stats, contacts) = Self::exchange(
            self.child.get_mut(),
            steps,
            forces,
            self.contacts_every_exchange.get(),
            self.n,
            &mut self.positions,
            &mut self.velocities,
        )?;
        self.iter = head.iter;
        self.time = head.time;
        self.stats = stats;
        *self.contacts.get_mut() = contacts;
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
        match Self::exchange(&mut child, 0, None, true, self.n, &mut pos, &mut vel) {
            Ok((_, _, Some(c))) => {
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
            walls: vec![Wall {
                shape: WallShape::Plane {
                    point: Vector3::zeros(),
                    normal: Vector3::new(0.0, 0.0, 1.0),
                },
                material: 0,
            }],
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
    fn macro_micro_classes_by_radius_and_polydisperse_limit() {
        let rule = StiffnessRule::MacroMicro {
            alpha: 2.5,
            beta: 2.0,
            gamma: 2.65,
        };
        let r = resolve(&setup(rule, &[0.1, 0.2, 0.1, 0.2])).unwrap();
        assert_eq!(r.particle_class, vec![0, 1, 0, 1]);
        let radii: Vec<f64> = (0..MAX_CLASSES + 1)
            .map(|i| 0.1 + 1e-4 * i as f64)
            .collect();
        let err = resolve(&setup(rule, &radii)).unwrap_err().to_string();
        assert!(err.contains("not supported by the YADE backend"), "{err}");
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
