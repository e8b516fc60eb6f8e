//! OpenFOAM fluid backend: the project's `porousIcoFoam` (OpenFOAM v1912, built by
//! `scripts/install-externals.sh` into `.externals/bin/`) driven one PISO step at a time.
//!
//! [`OpenFoamBackend::start`] renders the case folder from the `box` template
//! ([`render`]), runs `blockMesh`, creates two FIFOs (`<case>/fifo/input`, `<case>/fifo/output`)
//! with `mkfifo`, starts `porousIcoFoam -case <case> -fifo <case>/fifo` and reads its MESH
//! frame; each [`CfdBackend::step`] sends one INPUT frame and reads one OUTPUT frame
//! ([`frames`], layout in `openfoam_solver/porousIcoFoam/FRAMES.md`). The solver also writes
//! normal time folders at the case's write interval, so ParaView can open `<case>`.
//!
//! Units: the frames carry the kinematic pressure p/ρ_f; this module converts to and from Pa
//! (SPEC §1.3). The solver (and blockMesh) run under [`ChildProcess`] like every engine
//! process: own process group, log written by the process itself into `log.<program>` (its
//! last lines read back for errors), killed and reaped on drop. Frame reads go through [`ChannelReader`], which
//! checks that the solver is still alive, so a crashed solver gives an error with the end of
//! its log instead of a hang. Every frame read and write has a deadline (the MESH frame
//! [`OpenFoamBackend::STARTUP_TIMEOUT`], at least `run.stall_timeout`; an OUTPUT frame
//! `max(run.stall_timeout, 50 × the slowest fluid step so far)`, measured from the INPUT
//! frame's write to the OUTPUT frame's end; a checkpoint's SNAP frame, the reply to SAVE,
//! the same; `backends::process` `stall.rs`): a solver that
//! misses it (stopped, looping) is reported with its state and the end of its log, and
//! killed. Dropping a running backend first offers the solver an END
//! frame (so the last time folder is written) and kills it if it does not exit promptly.
//!
//! To support a new boundary condition or option, extend [`render::FoamCase`] and the
//! template; the exchange itself needs no change.

pub mod case_folder;
pub mod frames;
pub mod mesh_edit;
pub mod render;

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::AsFd;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use self::frames::{FrameError, InputFrame, MeshFrame, OutputFrame};
use self::render::FoamCase;
use super::process::{
    describe_status, make_fifo, open_fifo_reader, set_nonblocking, ChannelWriter, ChildProcess,
    SpawnOptions, StdoutUse, Wait, DEFAULT_STALL_TIMEOUT,
};
use super::{BackendError, CellLayout, CfdBackend, FluidInput, FluidOutput};

/// Opens a FIFO's write end once the supervised reader has opened it.
pub use super::process::open_fifo_writer;
/// Reader of a FIFO written by a supervised process (the solver's output pipe); also takes
/// a bare `std::process::Child`.
pub use super::process::ChannelReader as ChildPipeReader;

const PROGRAM: &str = "porousIcoFoam";
/// Lines of the solver log quoted in an error.
const LOG_TAIL_LINES: usize = 25;

/// Where the OpenFOAM programs are.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenFoamPrograms {
    /// The project's solver.
    pub solver: PathBuf,
    /// Debian's `blockMesh`.
    pub block_mesh: PathBuf,
    /// OpenFOAM installation (`WM_PROJECT_DIR`, needed to find `etc/controlDict`).
    pub wm_project_dir: PathBuf,
}

fn find_in_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

impl OpenFoamPrograms {
    /// Finds the programs: the solver from `$YADEFOAM_POROUS_ICO_FOAM`, else
    /// `<project>/.externals/bin/porousIcoFoam`, else `PATH`; `blockMesh` from `PATH`;
    /// `WM_PROJECT_DIR` from the environment, else `/usr/share/openfoam`.
    pub fn locate() -> Result<OpenFoamPrograms, BackendError> {
        let unavailable = |program: &str, reason: String| BackendError::Unavailable {
            program: program.to_string(),
            reason,
        };
        let project_bin = crate::reference::externals_bin()
            .unwrap_or_else(|| PathBuf::from("<project>/.externals/bin"));
        let solver = std::env::var_os("YADEFOAM_POROUS_ICO_FOAM")
            .map(PathBuf::from)
            .filter(|p| p.is_file())
            .or_else(|| Some(project_bin.join(PROGRAM)).filter(|p| p.is_file()))
            .or_else(|| find_in_path(PROGRAM))
            .ok_or_else(|| {
                unavailable(
                    PROGRAM,
                    format!(
                        "not in $YADEFOAM_POROUS_ICO_FOAM, {} or PATH; run \
                         scripts/install-externals.sh",
                        project_bin.display()
                    ),
                )
            })?;
        let block_mesh = find_in_path("blockMesh").ok_or_else(|| {
            unavailable(
                "blockMesh",
                "not in PATH; install the Debian package openfoam".into(),
            )
        })?;
        let wm_project_dir = std::env::var_os("WM_PROJECT_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("/usr/share/openfoam"));
        if !wm_project_dir.join("etc/controlDict").is_file() {
            return Err(unavailable(
                "OpenFOAM",
                format!("no etc/controlDict in {}", wm_project_dir.display()),
            ));
        }
        Ok(OpenFoamPrograms {
            solver,
            block_mesh,
            wm_project_dir,
        })
    }
}

/// How to run the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenFoamOptions {
    /// Floor of the deadline of every frame read and write (`run.stall_timeout`): an
    /// OUTPUT frame is awaited `max(stall_timeout, 50 × the slowest fluid step so far)`.
    pub stall_timeout: Duration,
}

impl Default for OpenFoamOptions {
    fn default() -> Self {
        OpenFoamOptions {
            stall_timeout: DEFAULT_STALL_TIMEOUT,
        }
    }
}

/// Time allowed to blockMesh.
const BLOCK_MESH_TIMEOUT: Duration = Duration::from_secs(300);
/// Time the solver gets to exit after an END frame sent while dropping the backend.
const DROP_GRACE: Duration = Duration::from_secs(2);

/// The last `n` lines of a log file (empty if unreadable).
fn log_tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

fn log_options(log: PathBuf) -> SpawnOptions {
    SpawnOptions {
        stdout: StdoutUse::Log,
        stdin: false,
        log_file: Some(log),
        ring_lines: LOG_TAIL_LINES,
        spin_wait: Duration::ZERO,
        stall_timeout: DEFAULT_STALL_TIMEOUT,
    }
}

/// Renders `case` into `case_dir` (absent, empty, or a case folder of this project, which is
/// replaced: [`case_folder::claim`]), runs `blockMesh` there and makes the parts and baffles
/// ([`mesh_edit::apply`]); the folder is then ready for `porousIcoFoam -case <case_dir>`.
pub fn prepare_case(
    programs: &OpenFoamPrograms,
    case: &FoamCase,
    case_dir: &Path,
) -> Result<(), BackendError> {
    case_folder::claim(case_dir)?;
    render::render_box_case(case, case_dir).map_err(|e| BackendError::Other(e.to_string()))?;
    let mut cmd = Command::new(&programs.block_mesh);
    cmd.arg("-case")
        .arg(case_dir)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir);
    let mut child = ChildProcess::spawn(
        "blockMesh",
        cmd,
        &log_options(case_dir.join("log.blockMesh")),
    )?;
    match child.wait_timeout(BLOCK_MESH_TIMEOUT) {
        Some(s) if s.success() => mesh_edit::apply(programs, case, case_dir),
        Some(s) => Err(BackendError::ChildFailed {
            program: "blockMesh".into(),
            reason: describe_status(s),
            last_lines: child.last_lines(),
        }),
        None => {
            child.kill();
            Err(BackendError::ChildFailed {
                program: "blockMesh".into(),
                reason: format!("no exit within {} s; killed", BLOCK_MESH_TIMEOUT.as_secs()),
                last_lines: child.last_lines(),
            })
        }
    }
}

/// `mpirun -np <procs> … porousIcoFoam -parallel` (the solver's arguments follow), run on
/// the local machine:
///
/// * `--oversubscribe`: more ranks than cores is allowed (a 2-core machine also runs the
///   driver and the DEM engine);
/// * `--bind-to none`: the ranks are not pinned to cores, so they share the cores with the
///   other engines as the placement plan assumes (`backends::placement`);
/// * `mpi_yield_when_idle`: a rank waiting for the master (which waits for the driver)
///   yields its core instead of polling at full speed;
/// * `btl_vader_single_copy_mechanism none`: shared-memory transfers without cross-memory
///   attach, which containers often forbid;
/// * as root (a CI machine), Open MPI's refusal to run as root is lifted.
///
/// Open MPI puts each rank in a process group of its own; [`ChildProcess`] ends the
/// ranks with `mpirun` (it kills the descendants of the processes it started).
fn parallel_command(programs: &OpenFoamPrograms, procs: usize) -> Result<Command, BackendError> {
    let mpirun = find_in_path("mpirun").ok_or_else(|| BackendError::Unavailable {
        program: "mpirun".into(),
        reason: "not in PATH; install the Debian package openmpi-bin (OpenFOAM depends on it)"
            .into(),
    })?;
    let mut cmd = Command::new(mpirun);
    cmd.arg("-np")
        .arg(procs.to_string())
        .args(["--oversubscribe", "--bind-to", "none"])
        .arg(&programs.solver)
        .arg("-parallel")
        .env("OMPI_MCA_mpi_yield_when_idle", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none");
    if nix::unistd::geteuid().is_root() {
        cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    }
    Ok(cmd)
}

/// The command that starts the solver of `case` (its arguments follow): the solver itself,
/// or, on `case.procs` > 1 ranks, `mpirun` over it after `decomposePar` has split the case
/// folder `case_dir` (made by [`prepare_case`]) into the ranks' `processor*/` folders.
pub fn solver_command(
    programs: &OpenFoamPrograms,
    case: &FoamCase,
    case_dir: &Path,
) -> Result<Command, BackendError> {
    if case.procs > 1 {
        mesh_edit::run_utility(programs, "decomposePar", &["-force"], case_dir)?;
        parallel_command(programs, case.procs)
    } else {
        Ok(Command::new(&programs.solver))
    }
}

/// Joins the time folders of a parallel run's ranks into `case_dir` (`reconstructPar`).
pub fn reconstruct(programs: &OpenFoamPrograms, case_dir: &Path) -> Result<(), BackendError> {
    mesh_edit::run_utility(programs, "reconstructPar", &[], case_dir)
}

/// A running `porousIcoFoam` in coupled mode.
pub struct OpenFoamBackend {
    layout: CellLayout,
    density: f64,
    max_velocity: f64,
    n_cells: usize,
    case_dir: PathBuf,
    child: ChildProcess,
    from_solver: File,
    to_solver: Option<File>,
    mesh: MeshFrame,
    frame: OutputFrame,
    /// Bytes of the OUTPUT frame being read.
    frame_bytes: Vec<u8>,
    output: FluidOutput,
    finished: bool,
    /// Ranks of the solver (1: serial).
    procs: usize,
    /// For the reconstruction of a parallel run's time folders.
    programs: OpenFoamPrograms,
}

impl OpenFoamBackend {
    /// Time allowed from the solver's start to its MESH frame and the opening of its input
    /// (at least `run.stall_timeout`).
    pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(300);

    /// Renders `case` into `case_dir` (absent or empty), runs blockMesh, starts the solver in
    /// coupled mode and reads its MESH frame, which must match `case.layout`; default
    /// [`OpenFoamOptions`].
    pub fn start(
        programs: &OpenFoamPrograms,
        case: &FoamCase,
        case_dir: &Path,
    ) -> Result<OpenFoamBackend, BackendError> {
        Self::start_with(programs, case, case_dir, &OpenFoamOptions::default())
    }

    /// [`OpenFoamBackend::start`] with explicit options.
    pub fn start_with(
        programs: &OpenFoamPrograms,
        case: &FoamCase,
        case_dir: &Path,
        opts: &OpenFoamOptions,
    ) -> Result<OpenFoamBackend, BackendError> {
        prepare_case(programs, case, case_dir)?;
        let case_dir = case_dir.canonicalize()?;
        let fifo_dir = case_dir.join("fifo");
        std::fs::create_dir_all(&fifo_dir)?;
        let input = fifo_dir.join("input");
        let output = fifo_dir.join("output");
        make_fifo(&input)?;
        make_fifo(&output)?;
        // Open our read end before the solver starts, non-blocking (no writer yet).
        let from_solver = open_fifo_reader(&output)?;
        let mut cmd = solver_command(programs, case, &case_dir)?;
        cmd.arg("-case")
            .arg(&case_dir)
            .arg("-fifo")
            .arg(&fifo_dir)
            .env("WM_PROJECT_DIR", &programs.wm_project_dir);
        let child = ChildProcess::spawn(
            PROGRAM,
            cmd,
            &SpawnOptions {
                spin_wait: Duration::from_secs_f64(case.spin_wait),
                stall_timeout: opts.stall_timeout,
                ..log_options(case_dir.join(format!("log.{PROGRAM}")))
            },
        )?;
        let n_cells = case.n_cells();
        let mut backend = OpenFoamBackend {
            layout: case.layout.clone(),
            density: case.density,
            max_velocity: case.max_velocity,
            n_cells,
            case_dir,
            child,
            from_solver,
            to_solver: None,
            mesh: MeshFrame {
                centres: vec![],
                volumes: vec![],
            },
            frame: OutputFrame::default(),
            frame_bytes: Vec::new(),
            output: FluidOutput::default(),
            finished: false,
            procs: case.procs,
            programs: programs.clone(),
        };
        let deadline = backend
            .child
            .begin_wait(Wait::Startup(Self::STARTUP_TIMEOUT));
        let mesh = {
            let mut r = ChildPipeReader {
                file: &mut backend.from_solver,
                child: &mut backend.child,
                deadline,
            };
            frames::read_mesh(&mut r)
        };
        backend.mesh = match mesh {
            Ok(m) => m,
            Err(e) if timed_out(&e) => return Err(backend.stalled(Some("its MESH frame"))),
            Err(e) => return Err(backend.failure(e)),
        };
        backend.check_mesh()?;
        // A deadline too far to represent: a century.
        let far = || Instant::now() + Duration::from_secs(100 * 365 * 86_400);
        let writer =
            match open_fifo_writer(&input, &mut backend.child, deadline.unwrap_or_else(far)) {
                Ok(w) => w,
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                    return Err(backend.stalled(Some("it to open its input FIFO")))
                }
                Err(e) => return Err(backend.failure_io(e)),
            };
        // Writes wait with a deadline when the FIFO is full (ChannelWriter).
        set_nonblocking(writer.as_fd(), true)?;
        backend.to_solver = Some(writer);
        Ok(backend)
    }

    /// The case folder (time folders, logs).
    pub fn case_dir(&self) -> &Path {
        &self.case_dir
    }

    /// The mesh as the solver reported it.
    pub fn mesh(&self) -> &MeshFrame {
        &self.mesh
    }

    /// How long the driver polls the solver's OUTPUT frames before it blocks (by default the
    /// case's `spin_wait`, the solver's own poll time; `backends::placement::Plan`).
    pub fn set_driver_spin(&mut self, spin: Duration) {
        self.child.set_spin_wait(spin);
    }

    /// Process id of the solver (for supervision).
    pub fn solver_pid(&self) -> u32 {
        self.child.pid()
    }

    /// The last lines of the solver's log.
    pub fn last_lines(&self) -> String {
        self.child.last_lines()
    }

    /// The last OUTPUT frame in the solver's kinematic units.
    pub fn last_frame(&self) -> &OutputFrame {
        &self.frame
    }

    /// The MESH frame must be the layout's cells in the layout's order.
    fn check_mesh(&self) -> Result<(), BackendError> {
        let l = &self.layout;
        if self.mesh.centres.len() != self.n_cells {
            return Err(self.protocol(format!(
                "solver mesh has {} cells, the layout {}",
                self.mesh.centres.len(),
                self.n_cells
            )));
        }
        let h = l.spacing;
        let tol = 1e-6 * h.min();
        let cell_volume = h.x * h.y * h.z;
        let [nx, ny, _] = l.dims;
        for (idx, (c, v)) in self.mesh.centres.iter().zip(&self.mesh.volumes).enumerate() {
            let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
            let expect = l.origin
                + nalgebra::Vector3::new(
                    (i as f64 + 0.5) * h.x,
                    (j as f64 + 0.5) * h.y,
                    (k as f64 + 0.5) * h.z,
                );
            if (c - expect).amax() > tol || (v - cell_volume).abs() > 1e-6 * cell_volume {
                return Err(self.protocol(format!(
                    "solver cell {idx} at {c:?} (volume {v:e}), the layout expects {expect:?} \
                     (volume {cell_volume:e})"
                )));
            }
        }
        Ok(())
    }

    fn protocol(&self, reason: String) -> BackendError {
        BackendError::Protocol {
            program: PROGRAM.into(),
            reason,
        }
    }

    /// The error of a solver that sent a corrupt frame (killed, its last lines).
    fn corrupt(&mut self, reason: String) -> BackendError {
        self.finished = true;
        self.to_solver = None;
        self.child.corrupt(reason)
    }

    /// The error of a solver that stopped answering: its exit status (after a short grace,
    /// else it is killed) and the last lines of its log.
    fn child_failed(&mut self, reason: String) -> BackendError {
        self.finished = true;
        self.to_solver = None;
        self.child.failure(&reason)
    }

    fn failure(&mut self, e: FrameError) -> BackendError {
        match e {
            FrameError::Io { .. } | FrameError::Closed { .. } => self.child_failed(e.to_string()),
            other => self.protocol(other.to_string()),
        }
    }

    fn failure_io(&mut self, e: io::Error) -> BackendError {
        self.child_failed(e.to_string())
    }

    /// The error of a solver that missed a deadline (`ChildProcess::stalled`: its state,
    /// killed, its last lines).
    fn stalled(&mut self, waiting_for: Option<&str>) -> BackendError {
        self.finished = true;
        self.to_solver = None;
        self.child.stalled(waiting_for)
    }

    /// Writes a frame to the solver's input FIFO (`write`), waiting with the deadline of
    /// the reply when the FIFO is full.
    fn send(&mut self, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
        let deadline = self.child.begin_wait(Wait::Send);
        match self.to_solver.as_mut() {
            Some(file) => write(&mut ChannelWriter {
                file,
                child: &mut self.child,
                deadline,
            }),
            None => Err(io::Error::new(
                io::ErrorKind::BrokenPipe,
                "input pipe closed",
            )),
        }
    }

    /// Reads one OUTPUT frame with two reads, its fixed header and then the rest (whose
    /// size the header gives), instead of one wait and read per field, and decodes it from
    /// memory. A header that does not announce this mesh's frame is decoded alone, which
    /// reports the bad magic or cell count (waiting for a body that never comes would hang).
    fn read_output_frame(&mut self) -> Result<(), FrameError> {
        /// magic u32, step u64, time f64, ncells u64 (FRAMES.md).
        const HEAD: usize = 28;
        let io = |what: &'static str| {
            move |e: io::Error| {
                if e.kind() == io::ErrorKind::UnexpectedEof {
                    FrameError::Closed { what }
                } else {
                    FrameError::Io { what, source: e }
                }
            }
        };
        // One deadline for the whole frame, which the solver writes at once.
        let deadline = self.child.begin_wait(Wait::Reply);
        let mut r = ChildPipeReader {
            file: &mut self.from_solver,
            child: &mut self.child,
            deadline,
        };
        let buf = &mut self.frame_bytes;
        let total = frames::output_frame_len(self.n_cells);
        buf.resize(total, 0);
        r.read_exact(&mut buf[..HEAD])
            .map_err(io("OUTPUT header"))?;
        let magic = u32::from_le_bytes(buf[..4].try_into().expect("4 bytes"));
        let cells = u64::from_le_bytes(buf[20..28].try_into().expect("8 bytes"));
        if magic != frames::MAGIC_OUTPUT || cells != self.n_cells as u64 {
            return frames::read_output(&mut &buf[..HEAD], Some(self.n_cells), &mut self.frame);
        }
        r.read_exact(&mut buf[HEAD..])
            .map_err(io("OUTPUT fields"))?;
        self.child.reply_read();
        frames::read_output(&mut &buf[..], Some(self.n_cells), &mut self.frame)
    }

    /// The first offending cell of the last OUTPUT frame, in the native solver's order
    /// (velocity over all cells, then pressure, then its gradient): a non-finite value or
    /// |U| above `cfd.max_velocity`. `None` when the frame is sound.
    fn divergence(&self) -> Option<String> {
        let f = &self.frame;
        let [nx, ny, _] = self.layout.dims;
        let cell = |c: usize| crate::cfd::CellId {
            index: c,
            i: c % nx,
            j: (c / nx) % ny,
            k: c / (nx * ny),
        };
        if let Some((c, u)) = f
            .velocity
            .iter()
            .enumerate()
            .find(|(_, u)| !(u.norm() <= self.max_velocity))
        {
            return Some(if u.iter().all(|x| x.is_finite()) {
                format!(
                    "|U| = {:e} m/s above cfd.max_velocity = {:e} m/s in {}",
                    u.norm(),
                    self.max_velocity,
                    cell(c)
                )
            } else {
                format!("U = ({}, {}, {}) m/s in {}", u.x, u.y, u.z, cell(c))
            });
        }
        if let Some(c) = f.pressure.iter().position(|p| !p.is_finite()) {
            return Some(format!(
                "p = {} Pa in {}",
                self.density * f.pressure[c],
                cell(c)
            ));
        }
        if let Some(c) = f
            .pressure_gradient
            .iter()
            .position(|g| !g.iter().all(|x| x.is_finite()))
        {
            let g = f.pressure_gradient[c] * self.density;
            return Some(format!(
                "grad p = ({}, {}, {}) Pa/m in {}",
                g.x,
                g.y,
                g.z,
                cell(c)
            ));
        }
        None
    }

    fn check_input(&self, input: &FluidInput<'_>) -> Result<(), BackendError> {
        let n = self.n_cells;
        let lens = [
            ("porosity", input.porosity.len()),
            ("porosity_old", input.porosity_old.len()),
            ("ksl", input.ksl.len()),
            ("particle_velocity", input.particle_velocity.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(BackendError::Other(format!(
                    "fluid input {name} has {len} values for {n} cells"
                )));
            }
        }
        Ok(())
    }
}

impl CfdBackend for OpenFoamBackend {
    fn name(&self) -> &'static str {
        "openfoam"
    }

    fn processes(&self) -> Vec<u32> {
        if self.finished {
            Vec::new()
        } else {
            vec![self.child.pid()]
        }
    }

    fn layout(&self) -> &CellLayout {
        &self.layout
    }

    fn step(&mut self, input: &FluidInput<'_>) -> Result<&FluidOutput, BackendError> {
        if self.finished {
            return Err(BackendError::Other(format!(
                "{PROGRAM} has already finished"
            )));
        }
        self.check_input(input)?;
        let frame = InputFrame {
            step: input.step,
            time: input.time,
            dt: input.dt,
            n: input.porosity,
            n_old: input.porosity_old,
            ksl: input.ksl,
            up: input.particle_velocity,
        };
        // The fluid step's time is measured from here to the end of its OUTPUT frame.
        self.child.request_sent(1);
        let sent = self.send(|mut w| frames::write_input(&mut w, &frame));
        if let Err(e) = sent {
            if e.kind() == io::ErrorKind::TimedOut {
                let what = format!("it to take the INPUT frame of fluid step {}", input.step);
                return Err(self.stalled(Some(&what)));
            }
            return Err(self.child_failed(format!(
                "sending the INPUT frame of fluid step {}: {e}",
                input.step
            )));
        }
        let got = self.read_output_frame();
        if let Err(e) = got {
            if timed_out(&e) {
                let what = format!("the OUTPUT frame of fluid step {}", input.step);
                return Err(self.stalled(Some(&what)));
            }
            return Err(match e {
                FrameError::Io { .. } | FrameError::Closed { .. } => self.child_failed(format!(
                    "waiting for the OUTPUT frame of fluid step {}: {e}",
                    input.step
                )),
                other => self.corrupt(format!("fluid step {}: {other}", input.step)),
            });
        }
        if self.frame.step != input.step {
            return Err(self.corrupt(format!(
                "OUTPUT frame for step {}, expected {}",
                self.frame.step, input.step
            )));
        }
        if let Some(detail) = self.divergence() {
            return Err(BackendError::Diverged {
                step: input.step,
                detail,
            });
        }
        let f = &self.frame;
        let rho = self.density;
        let out = &mut self.output;
        out.velocity.clone_from(&f.velocity);
        out.pressure.clear();
        out.pressure.extend(f.pressure.iter().map(|p| rho * p));
        out.pressure_gradient.clear();
        out.pressure_gradient
            .extend(f.pressure_gradient.iter().map(|g| g * rho));
        out.continuity_error = f.continuity_error;
        out.max_courant = f.max_courant;
        Ok(&self.output)
    }

    fn save_state(&mut self) -> Result<Vec<u8>, BackendError> {
        if self.finished {
            return Err(BackendError::Other(format!(
                "{PROGRAM} has already finished"
            )));
        }
        // SNAP is a reply like OUTPUT, with a reply's deadline: a solver that stalls while
        // a checkpoint is taken is noticed as in a step (start-up's limit would leave the
        // run waiting for minutes).
        self.child.request_sent(1);
        if let Err(e) = self.send(|mut w| frames::write_save(&mut w)) {
            if e.kind() == io::ErrorKind::TimedOut {
                return Err(self.stalled(Some("it to take the SAVE frame")));
            }
            return Err(self.child_failed(format!("sending the SAVE frame: {e}")));
        }
        let deadline = self.child.begin_wait(Wait::Reply);
        let snap = {
            let mut r = ChildPipeReader {
                file: &mut self.from_solver,
                child: &mut self.child,
                deadline,
            };
            frames::read_snapshot(&mut r, self.n_cells)
        };
        let snap = match snap {
            Ok(s) => s,
            Err(e) if timed_out(&e) => return Err(self.stalled(Some("its SNAP frame"))),
            Err(e @ (FrameError::Io { .. } | FrameError::Closed { .. })) => {
                return Err(self.child_failed(format!("waiting for the SNAP frame: {e}")))
            }
            Err(e) => return Err(self.corrupt(format!("SNAP frame: {e}"))),
        };
        if snap.u.internal.len() != 3 * self.n_cells || snap.p.internal.len() != self.n_cells {
            return Err(self.corrupt(format!(
                "SNAP frame with {} velocity and {} pressure values for {} cells",
                snap.u.internal.len(),
                snap.p.internal.len(),
                self.n_cells
            )));
        }
        rmp_serde::to_vec(&snap).map_err(|e| BackendError::Other(format!("{PROGRAM} state: {e}")))
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), BackendError> {
        let snap: frames::Snapshot = rmp_serde::from_slice(state)
            .map_err(|e| BackendError::Other(format!("{PROGRAM} state: {e}")))?;
        if snap.u.internal.len() != 3 * self.n_cells || snap.p.internal.len() != self.n_cells {
            return Err(BackendError::Other(format!(
                "the checkpointed {PROGRAM} state has {} velocity and {} pressure values; the \
                 mesh has {} cells",
                snap.u.internal.len(),
                snap.p.internal.len(),
                self.n_cells
            )));
        }
        if let Err(e) = self.send(|mut w| frames::write_load(&mut w, &snap)) {
            if e.kind() == io::ErrorKind::TimedOut {
                return Err(self.stalled(Some("it to take the LOAD frame")));
            }
            return Err(self.child_failed(format!("sending the LOAD frame: {e}")));
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), BackendError> {
        if self.finished {
            return Ok(());
        }
        let sent = if self.to_solver.is_some() {
            self.send(|mut w| frames::write_end(&mut w))
        } else {
            Ok(())
        };
        // Closing our ends lets the solver see EOF should it read again.
        self.to_solver = None;
        if let Err(e) = sent {
            return Err(self.child_failed(format!("sending END: {e}")));
        }
        self.finished = true;
        // Writing the last time folder takes a moment on big meshes.
        const LIMIT: Duration = Duration::from_secs(120);
        match self.child.wait_timeout(LIMIT) {
            // The time folders of the ranks (processor*/) joined into the case folder, as
            // a serial run leaves them.
            Some(s) if s.success() && self.procs > 1 => reconstruct(&self.programs, &self.case_dir),
            Some(s) if s.success() => Ok(()),
            Some(s) => Err(BackendError::ChildFailed {
                program: PROGRAM.into(),
                reason: format!("{} after END", describe_status(s)),
                last_lines: self.child.last_lines(),
            }),
            None => {
                self.child.kill();
                Err(BackendError::ChildFailed {
                    program: PROGRAM.into(),
                    reason: format!("no exit within {} s after END; killed", LIMIT.as_secs()),
                    last_lines: self.child.last_lines(),
                })
            }
        }
    }
}

/// A frame read that missed its deadline.
fn timed_out(e: &FrameError) -> bool {
    matches!(e, FrameError::Io { source, .. } if source.kind() == io::ErrorKind::TimedOut)
}

impl Drop for OpenFoamBackend {
    /// A solver still running (the run failed elsewhere) gets END, so that it writes the
    /// state it reached, and [`DROP_GRACE`] to exit; then the [`ChildProcess`] kills what is
    /// left of its process group and reaps it.
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        if let Some(w) = self.to_solver.as_mut() {
            if frames::write_end(w).is_ok() {
                self.to_solver = None;
                self.child.wait_timeout(DROP_GRACE);
            }
        }
        self.to_solver = None;
        self.child.kill();
    }
}
