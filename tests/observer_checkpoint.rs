//! Observers continued from a checkpoint write what they write without the interruption.
//!
//! A scripted stage (the particles, contacts and fluid fields of every step are a function
//! of the step alone, as in a deterministic run) is observed once without stopping, and
//! once checkpointed between two steps (`Observer::save`), carried on a few steps, cut
//! off, its folder put back to its state at the checkpoint (files truncated to their
//! length then, later files removed) and continued by freshly built observers
//! (`start` on a resumed stage, `restore`). Right after `restore` the folder must be what
//! it was at the checkpoint, byte for byte (a `.pvd` rewritten as it was); at the end
//! every file and every result must be those of the uninterrupted stage.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde_json::{Map, Value};

use yadefoam::backends::{BackendError, ContactForce, DemBackend, DemStats};
use yadefoam::case::head::HeadLevel;
use yadefoam::case::observe::StageName;
use yadefoam::case::{Case, LoadedCase};
use yadefoam::coupling::CellGrid;
use yadefoam::observe::{build_all, FluidView, Observer, RunInfo, StageInfo, StepView, Verdict};
use yadefoam::output::run_dir::{Reuse, LOCK_FILE};
use yadefoam::output::RunDir;

/// Simulated time of a step [s].
const DT: f64 = 1e-4;
/// Steps carried on after the checkpoint before the cut.
const AFTER: u64 = 3;

/// The DEM state of one step.
struct ScriptedDem {
    time: f64,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    angular: Vec<Vector3<f64>>,
    radii: Vec<f64>,
    stats: DemStats,
    contacts: Vec<ContactForce>,
}

impl DemBackend for ScriptedDem {
    fn name(&self) -> &'static str {
        "scripted"
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps_done(&self) -> u64 {
        0
    }
    fn advance(&mut self, _: u64, _: &[Vector3<f64>]) -> Result<(), BackendError> {
        Ok(())
    }
    fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }
    fn velocities(&self) -> &[Vector3<f64>] {
        &self.velocities
    }
    fn angular_velocities(&self) -> &[Vector3<f64>] {
        &self.angular
    }
    fn radii(&self) -> &[f64] {
        &self.radii
    }
    fn stats(&self) -> DemStats {
        self.stats
    }
    fn contact_forces(&self) -> Vec<ContactForce> {
        self.contacts.clone()
    }
    fn set_wall_enabled(&mut self, _: usize, _: bool) -> Result<(), BackendError> {
        Ok(())
    }
    fn finish(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
}

/// The fluid fields of one step.
struct Fields {
    grid: CellGrid,
    porosity: Vec<f64>,
    velocity: Vec<Vector3<f64>>,
    pressure: Vec<f64>,
    ksl: Vec<f64>,
    forces: Vec<Vector3<f64>>,
}

/// How the scripted particles move.
#[derive(Clone, Copy)]
enum Motion {
    /// Particle 0 falls onto the wall below it and bounces (`free_fall`).
    Bounce,
    /// Every particle rises steadily, with a wobble (grains lifted beside a pile).
    Rise,
}

/// A scripted stage of `case`.
struct Script {
    case: LoadedCase,
    motion: Motion,
    /// Steps of the stage, unless an observer stops it.
    steps: u64,
    /// Steps per level of a head schedule (none: no schedule).
    level_steps: Option<u64>,
}

impl Script {
    fn dem(&self, k: u64) -> ScriptedDem {
        let p = &self.case.dem.particles;
        let n = p.len();
        let s = k as f64;
        let (positions, velocities): (Vec<_>, Vec<_>) = p
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let (dz, vz) = match self.motion {
                    Motion::Bounce => {
                        let w = 0.06;
                        let c = (w * s).cos();
                        (
                            -(q.position.z - 0.08) * (1.0 - c.abs()),
                            -(q.position.z - 0.08) * w * (w * s).sin() * c.signum() / DT,
                        )
                    }
                    Motion::Rise => (2.5e-5 * s + 1e-6 * (0.7 * s + i as f64).sin(), 2.5e-5 / DT),
                };
                (
                    q.position + Vector3::new(0.0, 0.0, dz),
                    Vector3::new(1e-3 * (s + i as f64).cos(), 0.0, vz),
                )
            })
            .unzip();
        let mut contacts: Vec<ContactForce> = (0..n.saturating_sub(1))
            .step_by(7)
            .map(|i| ContactForce {
                a: i,
                b: i + 1,
                normal_force: 1e-3 * (1.0 + (0.3 * s + i as f64).sin()),
            })
            .collect();
        if positions[0].z < 0.1 {
            // Touching the first wall.
            contacts.push(ContactForce {
                a: 0,
                b: n,
                normal_force: 10.0 * (0.1 - positions[0].z),
            });
        }
        let max_contact_force = if (k / 4) % 3 == 0 {
            0.0
        } else {
            contacts.iter().map(|c| c.normal_force).fold(0.0, f64::max)
        };
        ScriptedDem {
            time: 0.5 + s * DT,
            angular: (0..n)
                .map(|i| Vector3::new(0.0, 0.1 * (s - i as f64), 0.0))
                .collect(),
            radii: p.iter().map(|q| q.radius).collect(),
            stats: DemStats {
                max_contact_force,
                max_unbalanced_force: 1e-4 * (1.0 + s),
                contacts: contacts.len(),
                kinetic_energy: 1e-6 * s,
            },
            positions,
            velocities,
            contacts,
        }
    }

    fn fluid(&self, k: u64) -> Option<Fields> {
        let m = &self.case.coupled.as_ref()?.mesh;
        let dims = [m.cells[0], m.cells[1], m.cells[2]];
        let grid = CellGrid {
            origin: Vector3::new(m.origin[0], m.origin[1], m.origin[2]),
            spacing: Vector3::from_fn(|a, _| m.lengths[a] / dims[a] as f64),
            dims,
        };
        let cells = dims.iter().product::<usize>();
        let s = k as f64;
        let wave = |c: usize, f: f64| (f * s + c as f64).sin();
        Some(Fields {
            porosity: (0..cells).map(|c| 0.42 + 0.03 * wave(c, 0.1)).collect(),
            velocity: (0..cells)
                .map(|c| Vector3::new(1e-4 * wave(c, 0.2), 0.0, 1e-3 * (1.0 + wave(c, 0.3))))
                .collect(),
            pressure: (0..cells)
                .map(|c| 300.0 * (1.0 - grid.ijk(c)[2] as f64 / dims[2] as f64) + wave(c, 0.5))
                .collect(),
            ksl: (0..cells)
                .map(|c| 2e3 * (1.0 + 0.1 * wave(c, 0.4)))
                .collect(),
            forces: (0..self.case.dem.particles.len())
                .map(|i| Vector3::new(0.0, 0.0, 1e-5 * (1.0 + wave(i, 0.6))))
                .collect(),
            grid,
        })
    }

    fn level(&self, index: usize) -> Option<HeadLevel> {
        self.level_steps?;
        Some(HeadLevel {
            index,
            pressure: 200.0 + 50.0 * index as f64,
        })
    }
}

fn fluid_view(f: &Fields) -> FluidView<'_> {
    FluidView {
        grid: &f.grid,
        porosity: &f.porosity,
        velocity: &f.velocity,
        pressure: &f.pressure,
        ksl: &f.ksl,
        particle_forces: &f.forces,
        continuity_error: 1e-9,
        max_courant: 0.1,
    }
}

/// Every entry under `dir` but the lock: a file's bytes, or `None` for a folder.
type Snapshot = BTreeMap<PathBuf, Option<Vec<u8>>>;

fn snapshot(dir: &Path) -> Snapshot {
    fn walk(root: &Path, dir: &Path, out: &mut Snapshot) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            if rel == Path::new(LOCK_FILE) {
                continue;
            }
            if p.is_dir() {
                out.insert(rel, None);
                walk(root, &p, out);
            } else {
                out.insert(rel, Some(std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Snapshot::new();
    walk(dir, dir, &mut out);
    out
}

/// Put `dir` back as a resume finds it: every file of `snap` truncated to its length
/// then, every later entry removed.
fn cut_back(dir: &Path, snap: &Snapshot) {
    for (rel, now) in snapshot(dir).into_iter().rev() {
        let p = dir.join(&rel);
        match (snap.get(&rel), now) {
            (None, None) => std::fs::remove_dir_all(&p).unwrap(),
            (None, Some(_)) => std::fs::remove_file(&p).unwrap(),
            (Some(Some(then)), Some(_)) => std::fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .unwrap()
                .set_len(then.len() as u64)
                .unwrap(),
            _ => {}
        }
    }
}

fn names(s: &Snapshot) -> Vec<String> {
    s.keys().map(|p| p.display().to_string()).collect()
}

/// Observe the stage of `script` into `dir`; with `checkpoint` = Some(k), checkpointed
/// after step k (0: before the first) and resumed as described at the top. Returns the
/// results of the stage.
fn observe(script: &Script, dir: &Path, checkpoint: Option<u64>) -> Map<String, Value> {
    let run = RunInfo::new(&script.case);
    let out = RunDir::create(Some(dir), "checkpoint", Reuse::Replace).unwrap();
    let build = || -> Vec<Box<dyn Observer>> {
        build_all(&run, &out)
            .into_iter()
            .filter(|o| o.stage() == StageName::Run)
            .collect()
    };
    let dem0 = script.dem(0);
    let top = (0..dem0.positions.len())
        .max_by(|&a, &b| dem0.positions[a].z.total_cmp(&dem0.positions[b].z))
        .unwrap();
    let mut info = StageInfo {
        stage: StageName::Run,
        top_particle: top,
        top_z0: dem0.positions[top].z,
        t0: dem0.time,
        step_dt: DT,
        level: script.level(0),
        level_t0: 0.0,
        resumed: false,
    };
    let view = |info: &StageInfo, k: u64, f: &mut dyn FnMut(&StepView)| {
        let dem = script.dem(k);
        let fluid = script.fluid(k);
        let v = StepView {
            run: &run,
            stage: info,
            step: k,
            t: k as f64 * DT,
            dem: &dem,
            fluid: fluid.as_ref().map(fluid_view),
        };
        f(&v);
    };
    let mut observers = build();
    view(&info, 0, &mut |v| {
        for o in observers.iter_mut() {
            o.start(v).unwrap();
        }
    });
    let mut saved: Option<(u64, Vec<Vec<u8>>, Snapshot, StageInfo)> = None;
    let mut resumed = false;
    let mut ended = false;
    let mut k = 0;
    loop {
        // Between step k and the next.
        if checkpoint == Some(k) && saved.is_none() && !ended {
            let states = observers.iter().map(|o| o.save().unwrap()).collect();
            saved = Some((k, states, snapshot(dir), info));
        }
        let end = ended || k == script.steps;
        if let (Some((c, states, snap, at)), false) = (&saved, resumed) {
            if end || k == c + AFTER {
                // Cut off, and resumed from the checkpoint by fresh observers.
                drop(std::mem::take(&mut observers));
                cut_back(dir, snap);
                info = *at;
                info.resumed = true;
                k = *c;
                observers = build();
                view(&info, k, &mut |v| {
                    for (o, s) in observers.iter_mut().zip(states) {
                        o.start(v).unwrap();
                        o.restore(v, s).unwrap();
                    }
                });
                let now = snapshot(dir);
                assert_eq!(names(&now), names(snap), "after restore at step {c}");
                for (rel, then) in snap {
                    assert!(
                        now[rel] == *then,
                        "{} after restore at step {c}",
                        rel.display()
                    );
                }
                resumed = true;
                ended = false;
                continue;
            }
        }
        if end {
            break;
        }
        k += 1;
        view(&info, k, &mut |v| {
            for o in observers.iter_mut() {
                if let Verdict::Stop(_) = o.observe(v).unwrap() {
                    ended = true;
                }
            }
        });
        if ended {
            continue;
        }
        if let (Some(steps), Some(level)) = (script.level_steps, info.level) {
            if k % steps == 0 {
                view(&info, k, &mut |v| {
                    for o in observers.iter_mut() {
                        o.level_end(v, level, k % (2 * steps) == 0).unwrap();
                    }
                });
                info.level = script.level(level.index + 1);
                info.level_t0 = k as f64 * DT;
            }
        }
    }
    let mut results = Map::new();
    view(&info, k, &mut |v| {
        for o in observers.iter_mut() {
            o.finish(v, &mut results).unwrap();
        }
    });
    results
}

/// The uninterrupted stage and one resumed after each step of `checkpoints` write the
/// same files and results.
fn check_resumed_runs(script: &Script, checkpoints: &[u64], expect_files: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let results = observe(script, &whole, None);
    let files = snapshot(&whole);
    for f in expect_files {
        assert!(
            files.contains_key(Path::new(f)),
            "{f} in {:?}",
            names(&files)
        );
    }
    for &c in checkpoints {
        let dir = tmp.path().join(format!("resumed_{c}"));
        let r = observe(script, &dir, Some(c));
        let got = snapshot(&dir);
        assert_eq!(names(&got), names(&files), "resumed after step {c}");
        for (rel, want) in &files {
            assert!(
                got[rel] == *want,
                "{} differs when resumed after step {c}",
                rel.display()
            );
        }
        assert_eq!(r, results, "results when resumed after step {c}");
    }
}

fn load(case: &str, extra: &str, sets: &[&str]) -> LoadedCase {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("reference/{case}/case.toml"));
    let text = std::fs::read_to_string(&path).unwrap() + extra;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Case::from_str(&text, &path, &sets).unwrap()
}

/// A dry run: the trajectory and bounce of a falling sphere, its wall contact, a series
/// and ParaView frames with the walls.
#[test]
fn dry_observers_resumed_after_any_step_write_what_they_would_have() {
    let extra = r#"
[observe.contacts]
kind = "contact_forces"
pairs = [[0, "wall:0"]]
[observe.series]
interval = 3
[observe.vtk]
interval = 4
"#;
    let script = Script {
        case: load("free_fall", extra, &[]),
        motion: Motion::Bounce,
        steps: 60,
        level_steps: None,
    };
    check_resumed_runs(
        &script,
        &[0, 1, 4, 5, 23, 59, 60],
        &[
            "trajectory.csv",
            "contacts.csv",
            "series.csv",
            "walls.vtp",
            "run_particles.pvd",
            "run_particles/run_particles_000015.vtp",
        ],
    );
}

/// The sheet pile under a head schedule: every coupled observer, ParaView frames of the
/// particles and the fluid, the exit gradient level by level until the grains beside the
/// pile are lifted and the stage stops (inside a level).
#[test]
fn coupled_observers_resumed_after_any_step_write_what_they_would_have() {
    let extra = r#"
[observe.pressure]
kind = "profile"
field = "pressure"
times = [3.0e-4, 1.2e-3, 1.25e-3, 2.05e-3, 9.0]
[observe.final_porosity]
kind = "profile"
field = "porosity"
at_stage_end = true
[observe.quick]
hold_time = 2.5e-4
stop = false
[observe.section]
kind = "cross_section"
field = "superficial_velocity_vertical"
axis = "x"
times = [0.0, 7.0e-4, 3.3e-3]
[observe.bed]
interval = 2
[observe.trajectory]
[observe.contacts]
kind = "contact_forces"
pairs = [[0, 1], [7, 8]]
"#;
    let script = Script {
        case: load("sheet_pile", extra, &["observe.vtk.interval=5"]),
        motion: Motion::Rise,
        steps: 60,
        level_steps: Some(7),
    };
    check_resumed_runs(
        &script,
        &[0, 1, 5, 6, 7, 8, 14, 20, 35, 38],
        &[
            "flow_vs_exit_gradient.csv",
            "head_field_0.csv",
            "head_contacts_4.csv",
            "head_particles_5.csv",
            "pressure.csv",
            "final_porosity.csv",
            "section.csv",
            "bed.csv",
            "outflow.csv",
            "series.csv",
            "trajectory.csv",
            "contacts.csv",
            "run_fluid.pvd",
            "run_fluid/run_fluid_000008.vtr",
            "run_particles/run_particles_000008.vtp",
        ],
    );
}
