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
//! (SPEC §1.3). Reads wait with `poll` and check that the solver is still alive, so a crashed
//! solver gives an error with the end of its log instead of a hang.
//!
//! To support a new boundary condition or option, extend [`render::FoamCase`] and the
//! template; the exchange itself needs no change.

pub mod frames;
pub mod render;

use std::fs::{File, OpenOptions};
use std::io::{self, Read};
use std::os::fd::{AsFd, AsRawFd};
use std::os::unix::fs::OpenOptionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::stat::Mode;

use self::frames::{FrameError, InputFrame, MeshFrame, OutputFrame};
use self::render::FoamCase;
use super::{BackendError, CellLayout, CfdBackend, FluidInput, FluidOutput};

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
        let project_bin = Path::new(env!("CARGO_MANIFEST_DIR")).join(".externals/bin");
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

/// The last `n` lines of a log file (empty if unreadable).
fn log_tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// Renders `case` into `case_dir` (which must be absent or empty) and runs `blockMesh` there;
/// the folder is then ready for `porousIcoFoam -case <case_dir>`.
pub fn prepare_case(
    programs: &OpenFoamPrograms,
    case: &FoamCase,
    case_dir: &Path,
) -> Result<(), BackendError> {
    if case_dir.exists() && std::fs::read_dir(case_dir)?.next().is_some() {
        return Err(BackendError::Other(format!(
            "OpenFOAM case folder {} is not empty",
            case_dir.display()
        )));
    }
    std::fs::create_dir_all(case_dir)?;
    render::render_box_case(case, case_dir).map_err(|e| BackendError::Other(e.to_string()))?;
    let log_path = case_dir.join("log.blockMesh");
    let log = File::create(&log_path)?;
    let status = Command::new(&programs.block_mesh)
        .arg("-case")
        .arg(case_dir)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .status()
        .map_err(|e| BackendError::Unavailable {
            program: programs.block_mesh.display().to_string(),
            reason: e.to_string(),
        })?;
    if !status.success() {
        return Err(BackendError::ChildFailed {
            program: "blockMesh".into(),
            reason: format!("exit status {status}"),
            last_lines: log_tail(&log_path, LOG_TAIL_LINES),
        });
    }
    Ok(())
}

/// `Read` over a FIFO fed by a child process: waits with `poll` and fails (instead of hanging)
/// when the child has exited or the optional deadline has passed. The file may be opened
/// non-blocking before the child has connected.
pub struct ChildPipeReader<'a> {
    pub file: &'a mut File,
    pub child: &'a mut Child,
    pub deadline: Option<Instant>,
}

impl Read for ChildPipeReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            // Poll before reading: a FIFO whose writer has not connected yet reads as EOF,
            // while poll only reports it (POLLHUP) once a writer has come and gone.
            let mut fds = [PollFd::new(self.file.as_fd(), PollFlags::POLLIN)];
            match poll(&mut fds, PollTimeout::from(200u16)) {
                Ok(0) => {
                    if let Some(status) = self.child.try_wait()? {
                        return Err(io::Error::new(
                            io::ErrorKind::BrokenPipe,
                            format!("child process exited ({status})"),
                        ));
                    }
                    if self.deadline.is_some_and(|d| Instant::now() > d) {
                        return Err(io::Error::new(
                            io::ErrorKind::TimedOut,
                            "no data from the child process before the deadline",
                        ));
                    }
                }
                Ok(_) => match self.file.read(buf) {
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => continue,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    other => return other,
                },
                Err(Errno::EINTR) => continue,
                Err(e) => return Err(e.into()),
            }
        }
    }
}

/// Opens the write end of a FIFO once its reader (the child) has opened it, checking that the
/// child is alive meanwhile; the returned file does blocking writes.
pub fn open_fifo_writer(path: &Path, child: &mut Child, deadline: Instant) -> io::Result<File> {
    loop {
        match OpenOptions::new()
            .write(true)
            .custom_flags(OFlag::O_NONBLOCK.bits())
            .open(path)
        {
            Ok(f) => {
                let fd = f.as_raw_fd();
                let flags = OFlag::from_bits_truncate(fcntl(fd, FcntlArg::F_GETFL)?);
                fcntl(fd, FcntlArg::F_SETFL(flags & !OFlag::O_NONBLOCK))?;
                return Ok(f);
            }
            // ENXIO: no reader yet.
            Err(e) if e.raw_os_error() == Some(Errno::ENXIO as i32) => {
                if let Some(status) = child.try_wait()? {
                    return Err(io::Error::new(
                        io::ErrorKind::BrokenPipe,
                        format!("child process exited ({status}) before opening the pipe"),
                    ));
                }
                if Instant::now() > deadline {
                    return Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        "the child process did not open the pipe in time",
                    ));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(e),
        }
    }
}

/// A running `porousIcoFoam` in coupled mode.
pub struct OpenFoamBackend {
    layout: CellLayout,
    density: f64,
    max_velocity: f64,
    n_cells: usize,
    case_dir: PathBuf,
    log_path: PathBuf,
    child: Child,
    from_solver: File,
    to_solver: Option<File>,
    mesh: MeshFrame,
    frame: OutputFrame,
    output: FluidOutput,
    finished: bool,
}

impl OpenFoamBackend {
    /// Time allowed from the solver's start to its MESH frame and the opening of its input.
    pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(300);

    /// Renders `case` into `case_dir` (absent or empty), runs blockMesh, starts the solver in
    /// coupled mode and reads its MESH frame, which must match `case.layout`.
    pub fn start(
        programs: &OpenFoamPrograms,
        case: &FoamCase,
        case_dir: &Path,
    ) -> Result<OpenFoamBackend, BackendError> {
        prepare_case(programs, case, case_dir)?;
        let case_dir = case_dir.canonicalize()?;
        let fifo_dir = case_dir.join("fifo");
        std::fs::create_dir_all(&fifo_dir)?;
        let input = fifo_dir.join("input");
        let output = fifo_dir.join("output");
        for p in [&input, &output] {
            nix::unistd::mkfifo(p, Mode::S_IRUSR | Mode::S_IWUSR)
                .map_err(|e| BackendError::Other(format!("mkfifo {}: {e}", p.display())))?;
        }
        // Open our read end before the solver starts, non-blocking (no writer yet).
        let from_solver = OpenOptions::new()
            .read(true)
            .custom_flags(OFlag::O_NONBLOCK.bits())
            .open(&output)?;
        let log_path = case_dir.join("log.porousIcoFoam");
        let log = File::create(&log_path)?;
        let child = Command::new(&programs.solver)
            .arg("-case")
            .arg(&case_dir)
            .arg("-fifo")
            .arg(&fifo_dir)
            .env("WM_PROJECT_DIR", &programs.wm_project_dir)
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            // Own process group, so that a terminal's Ctrl-C reaches the driver, which then
            // ends the solver (by closing the pipes, or by PID in Drop).
            .process_group(0)
            .spawn()
            .map_err(|e| BackendError::Unavailable {
                program: programs.solver.display().to_string(),
                reason: e.to_string(),
            })?;
        let n_cells = case.n_cells();
        let mut backend = OpenFoamBackend {
            layout: case.layout.clone(),
            density: case.density,
            max_velocity: case.max_velocity,
            n_cells,
            case_dir,
            log_path,
            child,
            from_solver,
            to_solver: None,
            mesh: MeshFrame {
                centres: vec![],
                volumes: vec![],
            },
            frame: OutputFrame::default(),
            output: FluidOutput::default(),
            finished: false,
        };
        let deadline = Instant::now() + Self::STARTUP_TIMEOUT;
        let mesh = {
            let mut r = ChildPipeReader {
                file: &mut backend.from_solver,
                child: &mut backend.child,
                deadline: Some(deadline),
            };
            frames::read_mesh(&mut r)
        };
        backend.mesh = mesh.map_err(|e| backend.failure(e))?;
        backend.check_mesh()?;
        let writer = open_fifo_writer(&input, &mut backend.child, deadline)
            .map_err(|e| backend.failure_io(e))?;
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

    /// Process id of the solver (for supervision).
    pub fn solver_pid(&self) -> u32 {
        self.child.id()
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

    /// Waits briefly for the solver to exit after a pipe failure and reports its status and log.
    fn child_failed(&mut self, reason: String) -> BackendError {
        let status = self.wait_for_exit(Duration::from_secs(5));
        let status = match status {
            Some(s) => format!("exit status {s}"),
            None => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                "killed (no exit after the pipe failure)".to_string()
            }
        };
        self.finished = true;
        BackendError::ChildFailed {
            program: PROGRAM.into(),
            reason: format!("{reason}; {status}"),
            last_lines: log_tail(&self.log_path, LOG_TAIL_LINES),
        }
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

    fn wait_for_exit(&mut self, limit: Duration) -> Option<ExitStatus> {
        let until = Instant::now() + limit;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(s),
                Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(10)),
                _ => return None,
            }
        }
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
        let sent = match self.to_solver.as_mut() {
            Some(w) => frames::write_input(w, &frame),
            None => Err(io::Error::new(
                io::ErrorKind::BrokenPipe,
                "input pipe closed",
            )),
        };
        if let Err(e) = sent {
            return Err(self.child_failed(format!("sending step {}: {e}", input.step)));
        }
        let got = {
            let mut r = ChildPipeReader {
                file: &mut self.from_solver,
                child: &mut self.child,
                deadline: None,
            };
            frames::read_output(&mut r, Some(self.n_cells), &mut self.frame)
        };
        if let Err(e) = got {
            return Err(self.failure(e));
        }
        if self.frame.step != input.step {
            return Err(self.protocol(format!(
                "OUTPUT frame for step {}, expected {}",
                self.frame.step, input.step
            )));
        }
        let f = &self.frame;
        let finite = f.pressure.iter().all(|v| v.is_finite())
            && f.velocity.iter().all(|v| v.iter().all(|c| c.is_finite()))
            && f.pressure_gradient
                .iter()
                .all(|v| v.iter().all(|c| c.is_finite()));
        if !finite {
            return Err(BackendError::Diverged {
                step: input.step,
                detail: format!("non-finite U or p from {PROGRAM}"),
            });
        }
        if let Some((cell, u)) = f
            .velocity
            .iter()
            .enumerate()
            .find(|(_, u)| u.norm() > self.max_velocity)
        {
            return Err(BackendError::Diverged {
                step: input.step,
                detail: format!(
                    "|U| = {:e} m/s in cell {cell} exceeds {:e} m/s",
                    u.norm(),
                    self.max_velocity
                ),
            });
        }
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

    fn finish(&mut self) -> Result<(), BackendError> {
        if self.finished {
            return Ok(());
        }
        let sent = match self.to_solver.as_mut() {
            Some(w) => frames::write_end(w),
            None => Ok(()),
        };
        // Closing our ends lets the solver see EOF should it read again.
        self.to_solver = None;
        if let Err(e) = sent {
            return Err(self.child_failed(format!("sending END: {e}")));
        }
        // Writing the last time folder takes a moment on big meshes.
        match self.wait_for_exit(Duration::from_secs(120)) {
            Some(s) if s.success() => {
                self.finished = true;
                Ok(())
            }
            Some(s) => {
                self.finished = true;
                Err(BackendError::ChildFailed {
                    program: PROGRAM.into(),
                    reason: format!("exit status {s} after END"),
                    last_lines: log_tail(&self.log_path, LOG_TAIL_LINES),
                })
            }
            None => Err(self.child_failed("no exit within 120 s after END".into())),
        }
    }
}

impl Drop for OpenFoamBackend {
    fn drop(&mut self) {
        if !self.finished {
            // Ends only our own child, by PID.
            if let Ok(None) = self.child.try_wait() {
                let _ = self.child.kill();
            }
            let _ = self.child.wait();
        }
    }
}
