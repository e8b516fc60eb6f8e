//! The coupled (FIFO) mode of `porousIcoFoam` through the crate's OpenFOAM backend.
//!
//! * `fifo_mode_matches_file_mode`: the 1D Ergun column of SPEC §4.3 (porosity 0.4764 in the 50
//!   packed cells, particle-free end cells, fixed particles, u* = 0.005 m/s) run for 300 steps
//!   once stand-alone from time folders and once through `OpenFoamBackend` with the same
//!   constant inputs every step: both must give the same fields.
//! * The other tests drive the pipes by hand and check that a closed pipe, a short read and a
//!   bad magic end the solver with its documented message and exit code (FRAMES.md), and that
//!   a solver killed mid-run gives a `ChildFailed` error instead of a hang.
//!
//! Needs `.externals/bin/porousIcoFoam` (scripts/install-externals.sh) and Debian's blockMesh:
//! without them the tests fail when CI=true and otherwise print a SKIPPED message.

mod common;

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use yadefoam::backends::openfoam::frames::{self, InputFrame};
use yadefoam::backends::openfoam::render::{
    CellValues, FoamCase, FoamInitial, FoamNumerics, FoamPatch, PressureBc, VelocityBc,
    WriteControl,
};
use yadefoam::backends::openfoam::{
    open_fifo_writer, prepare_case, ChildPipeReader, OpenFoamBackend, OpenFoamPrograms,
};
use yadefoam::backends::{BackendError, CellLayout, CfdBackend, FluidInput};

const N_PACKED: f64 = 0.4764;
const D: f64 = 1.0e-3;
const MU: f64 = 0.984e-3;
const RHO: f64 = 1000.0;
const U_STAR: f64 = 0.005;
const NZ: usize = 52;
const DT: f64 = 1.0e-5;
const STEPS: u64 = 300;

/// Porosity of the column: particle-free end cells.
fn porosity() -> Vec<f64> {
    (0..NZ)
        .map(|k| if k == 0 || k == NZ - 1 { 1.0 } else { N_PACKED })
        .collect()
}

/// Ksl = β/ρ_f of SPEC §1.4 (Ergun branch, n ≤ 0.8) at the steady slip u*/n; 0 without
/// particles.
fn ksl(n: &[f64]) -> Vec<f64> {
    n.iter()
        .map(|&n| {
            if n >= 1.0 {
                return 0.0;
            }
            let re = RHO * n * D * (U_STAR / n) / MU;
            MU * (1.0 - n) / (D * D * n) * (150.0 * (1.0 - n) + 1.75 * re) / RHO
        })
        .collect()
}

fn column_case(end_time: f64) -> FoamCase {
    let mut patches = [FoamPatch::EMPTY; 6];
    patches[4] = FoamPatch {
        u: VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, U_STAR)),
        p: PressureBc::ZeroGradient,
    };
    patches[5] = FoamPatch {
        u: VelocityBc::ZeroGradient,
        p: PressureBc::FixedValue(0.0),
    };
    let n = porosity();
    FoamCase {
        layout: CellLayout {
            origin: Vector3::new(0.0, 0.0, -0.002),
            spacing: Vector3::new(0.001, 0.001, 0.002),
            dims: [1, 1, NZ],
        },
        density: RHO,
        viscosity: MU,
        numerics: FoamNumerics::default(),
        dt: DT,
        end_time,
        write: WriteControl::TimeStep(100),
        patches,
        parts: vec![],
        baffles: vec![],
        initial: FoamInitial {
            porosity: CellValues::PerCell(n.clone()),
            porosity_old: CellValues::PerCell(n.clone()),
            ksl: CellValues::PerCell(ksl(&n)),
            ..FoamInitial::default()
        },
        log_interval: 50,
        spin_wait: 0.0,
        procs: 1,
        max_velocity: 1e3,
        inlet_schedule: None,
    }
}

/// Numbers of an ASCII `internalField`.
fn internal_field(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let body = &text[text.find("internalField").expect("internalField") + 13..];
    let body = &body[..body.find(';').unwrap()];
    let spaced = body.replace(['(', ')'], " ");
    let mut t = spaced.split_whitespace();
    assert_eq!(t.next(), Some("nonuniform"), "{}", path.display());
    t.next(); // List<...>
    t.next(); // count
    t.map(|x| x.parse().unwrap()).collect()
}

#[test]
fn fifo_mode_matches_file_mode() {
    let Some(programs) = common::openfoam_programs("fifo_mode_matches_file_mode") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let end_time = STEPS as f64 * DT;

    // Stand-alone run from time folders.
    let file_dir = tmp.path().join("file");
    prepare_case(&programs, &column_case(end_time), &file_dir).unwrap();
    let out = Command::new(&programs.solver)
        .arg("-case")
        .arg(&file_dir)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = file_dir.join("0.003");
    let p_file = internal_field(&last.join("p"));
    let u_file = internal_field(&last.join("U"));

    // Coupled run with the same constant inputs.
    let fifo_dir = tmp.path().join("fifo");
    let case = column_case(end_time);
    let mut backend = OpenFoamBackend::start(&programs, &case, &fifo_dir).unwrap();
    let mesh = backend.mesh().clone();
    assert_eq!(mesh.centres.len(), NZ);
    // Cell order and geometry: index k along z, centres at −1 mm + k·2 mm, 2e-9 m³ cells.
    // 1e-15 m and 1e-12 relative: blockMesh points are exact up to round-off.
    for (k, (c, v)) in mesh.centres.iter().zip(&mesh.volumes).enumerate() {
        assert!(
            (c.z - (-0.001 + 0.002 * k as f64)).abs() < 1e-15,
            "cell {k}: {c:?}"
        );
        assert!((v - 2e-9).abs() < 1e-12 * 2e-9, "cell {k}: volume {v}");
    }
    let n = porosity();
    let k = ksl(&n);
    let up = vec![Vector3::zeros(); NZ];
    let started = Instant::now();
    let mut p_fifo = Vec::new();
    let mut u_fifo = Vec::new();
    for step in 1..=STEPS {
        let out = backend
            .step(&FluidInput {
                step,
                time: step as f64 * DT,
                dt: DT,
                porosity: &n,
                porosity_old: &n,
                ksl: &k,
                particle_velocity: &up,
            })
            .unwrap();
        assert!(
            out.continuity_error < 1e-12,
            "step {step}: {}",
            out.continuity_error
        );
        p_fifo = out.pressure.clone();
        u_fifo = out.velocity.clone();
    }
    let per_step = started.elapsed().as_secs_f64() / STEPS as f64;
    let frame_p = backend.last_frame().pressure.clone();
    backend.finish().unwrap();
    eprintln!(
        "coupled porousIcoFoam: {:.3} ms per exchanged step, bottom p {:.4} Pa",
        1e3 * per_step,
        p_fifo[0]
    );

    // The same discrete equations in the same order: the fields agree to the 15 significant
    // digits of the ASCII time folder (relative 1e-13 of the bottom pressure, and of u*/n).
    let scale_p = p_file[0].abs();
    assert!(scale_p > 0.1, "the column must carry a pressure drop");
    for (c, (a, b)) in p_file.iter().zip(&frame_p).enumerate() {
        assert!(
            (a - b).abs() <= 1e-13 * scale_p,
            "cell {c}: p file {a}, fifo {b}"
        );
        // The backend converts to Pa.
        assert!((p_fifo[c] - RHO * b).abs() <= 1e-12 * RHO * scale_p);
    }
    let scale_u = U_STAR / N_PACKED;
    for (c, u) in u_fifo.iter().enumerate() {
        let file = Vector3::new(u_file[3 * c], u_file[3 * c + 1], u_file[3 * c + 2]);
        assert!(
            (u - file).amax() <= 1e-13 * scale_u,
            "cell {c}: U file {file:?}, fifo {u:?}"
        );
    }
    // Time folders of the coupled run at the write interval (every 100 steps), final included.
    for t in ["0.001", "0.002", "0.003"] {
        assert!(
            fifo_dir.join(t).join("p").is_file(),
            "missing time folder {t}"
        );
    }
    let p_written = internal_field(&fifo_dir.join("0.003/p"));
    assert!((p_written[0] - frame_p[0]).abs() <= 1e-13 * scale_p);
}

/// A solver started by hand in fifo mode, after its MESH frame.
struct RawSolver {
    child: std::process::Child,
    from: File,
    to: Option<File>,
    ncells: usize,
}

fn start_raw(programs: &OpenFoamPrograms, dir: &Path) -> RawSolver {
    prepare_case(programs, &column_case(1.0), dir).unwrap();
    let fifo = dir.join("fifo");
    std::fs::create_dir_all(&fifo).unwrap();
    for f in ["input", "output"] {
        nix::unistd::mkfifo(&fifo.join(f), nix::sys::stat::Mode::S_IRWXU).unwrap();
    }
    let mut from = OpenOptions::new()
        .read(true)
        .custom_flags(nix::fcntl::OFlag::O_NONBLOCK.bits())
        .open(fifo.join("output"))
        .unwrap();
    let mut child = Command::new(&programs.solver)
        .arg("-case")
        .arg(dir)
        .arg("-fifo")
        .arg(&fifo)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mesh = frames::read_mesh(&mut ChildPipeReader {
        file: &mut from,
        child: &mut child,
        deadline: Some(deadline),
    })
    .unwrap();
    let to = open_fifo_writer(&fifo.join("input"), &mut child, deadline).unwrap();
    RawSolver {
        child,
        from,
        to: Some(to),
        ncells: mesh.volumes.len(),
    }
}

impl RawSolver {
    /// Closes our ends, waits (at most 60 s, then kills) and returns (exit code, stderr).
    fn exit(mut self) -> (Option<i32>, String) {
        self.to = None;
        let until = Instant::now() + Duration::from_secs(60);
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > until {
                let _ = self.child.kill();
                break self.child.wait().unwrap();
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        drop(self.from);
        (status.code(), err)
    }
}

#[test]
fn closed_pipe_without_end_exits_2() {
    let Some(programs) = common::openfoam_programs("closed_pipe_without_end_exits_2") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let solver = start_raw(&programs, tmp.path());
    assert_eq!(solver.ncells, NZ);
    let (code, err) = solver.exit();
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("coupling error: input pipe") && err.contains("without an END"),
        "{err}"
    );
}

#[test]
fn short_read_exits_2() {
    let Some(programs) = common::openfoam_programs("short_read_exits_2") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut solver = start_raw(&programs, tmp.path());
    let n = porosity();
    let k = ksl(&n);
    let up = vec![Vector3::zeros(); NZ];
    let mut frame = Vec::new();
    frames::write_input(
        &mut frame,
        &InputFrame {
            step: 1,
            time: DT,
            dt: DT,
            n: &n,
            n_old: &n,
            ksl: &k,
            up: &up,
        },
    )
    .unwrap();
    let to = solver.to.as_mut().unwrap();
    to.write_all(&frame[..frame.len() / 2]).unwrap();
    let (code, err) = solver.exit();
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("coupling error: short read"), "{err}");
}

#[test]
fn bad_magic_exits_3() {
    let Some(programs) = common::openfoam_programs("bad_magic_exits_3") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut solver = start_raw(&programs, tmp.path());
    solver.to.as_mut().unwrap().write_all(b"XXXXXXXX").unwrap();
    let (code, err) = solver.exit();
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("coupling error: bad frame magic 0x58585858"),
        "{err}"
    );
}

#[test]
fn killed_solver_gives_child_failed() {
    let Some(programs) = common::openfoam_programs("killed_solver_gives_child_failed") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let case = column_case(1.0);
    let mut backend = OpenFoamBackend::start(&programs, &case, &tmp.path().join("c")).unwrap();
    let n = porosity();
    let k = ksl(&n);
    let up = vec![Vector3::zeros(); NZ];
    let input = |step: u64| FluidInput {
        step,
        time: step as f64 * DT,
        dt: DT,
        porosity: &n,
        porosity_old: &n,
        ksl: &k,
        particle_velocity: &up,
    };
    backend.step(&input(1)).unwrap();
    // Wrong array length: rejected before anything is sent; the solver stays usable.
    let short = vec![1.0; NZ - 1];
    let bad = FluidInput {
        porosity: &short,
        ..input(2)
    };
    assert!(matches!(backend.step(&bad), Err(BackendError::Other(_))));
    backend.step(&input(2)).unwrap();
    // Our own child, ended by its PID.
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(backend.solver_pid() as i32),
        nix::sys::signal::Signal::SIGKILL,
    )
    .unwrap();
    match backend.step(&input(3)) {
        Err(BackendError::ChildFailed { reason, .. }) => {
            assert!(
                reason.contains("signal: 9") || reason.contains("SIGKILL"),
                "{reason}"
            )
        }
        other => panic!("expected ChildFailed, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn box_3d_cell_order_and_conditions() {
    let Some(programs) = common::openfoam_programs("box_3d_cell_order_and_conditions") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    // 3 × 2 × 4 cells: the backend checks the solver's cell centres against
    // index = i + nx·(j + ny·k) at start-up.
    let mut patches = [FoamPatch::WALL; 6];
    patches[0].u = VelocityBc::Slip;
    patches[4] = FoamPatch {
        u: VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, 1e-3)),
        p: PressureBc::ZeroGradient,
    };
    patches[5] = FoamPatch {
        u: VelocityBc::ZeroGradient,
        p: PressureBc::FixedValue(0.0),
    };
    let case = FoamCase {
        layout: CellLayout {
            origin: Vector3::new(-0.01, 0.02, 0.0),
            spacing: Vector3::new(0.002, 0.003, 0.004),
            dims: [3, 2, 4],
        },
        patches,
        initial: FoamInitial::default(),
        write: WriteControl::TimeStep(1000),
        ..column_case(1.0)
    };
    let nc = 24;
    let mut backend = OpenFoamBackend::start(&programs, &case, &tmp.path().join("b")).unwrap();
    assert_eq!(backend.mesh().centres.len(), nc);
    let c5 = backend.mesh().centres[5]; // i = 2, j = 1, k = 0
    assert!(
        (c5 - Vector3::new(-0.005, 0.0245, 0.002)).amax() < 1e-12,
        "{c5:?}"
    );
    // A porous layer k = 1..2 with drag, particle-free elsewhere.
    let n: Vec<f64> = (0..nc)
        .map(|c| if (6..18).contains(&c) { 0.45 } else { 1.0 })
        .collect();
    let k: Vec<f64> = n
        .iter()
        .map(|&x| if x < 1.0 { 100.0 } else { 0.0 })
        .collect();
    let up = vec![Vector3::zeros(); nc];
    let mut last = None;
    for step in 1..=20 {
        let out = backend
            .step(&FluidInput {
                step,
                time: step as f64 * 1e-4,
                dt: 1e-4,
                porosity: &n,
                porosity_old: &n,
                ksl: &k,
                particle_velocity: &up,
            })
            .unwrap();
        // Porous continuity holds to the solver tolerance (1e-10 normalised residual).
        assert!(
            out.continuity_error < 1e-12,
            "step {step}: {}",
            out.continuity_error
        );
        last = Some(out.clone());
    }
    backend.finish().unwrap();
    let out = last.unwrap();
    // Upward seepage: the pressure falls from the bottom row (k = 0) to the top row (k = 3).
    let row_mean = |kk: usize| out.pressure[6 * kk..6 * kk + 6].iter().sum::<f64>() / 6.0;
    assert!(row_mean(0) > row_mean(1) && row_mean(1) > row_mean(2) && row_mean(2) > row_mean(3));
    assert!(row_mean(0) > 0.0);
}
