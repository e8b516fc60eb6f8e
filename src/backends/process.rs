//! Supervision of external engine processes (the YADE worker, OpenFOAM solvers).
//!
//! Owns: spawning a child in its own process group, keeping its log output (stderr, and
//! stdout when stdout is a log rather than a frame channel) either in a log file the
//! child writes directly (no pipe, so a chatty engine never wakes the driver; the last
//! lines are read back from the file's end) or, without a log file, drained on threads
//! into a bounded ring of the last lines, reading frames while watching
//! that the child is still alive (from its stdout with [`ChildProcess::read_exact`], or
//! from a FIFO it writes with [`ChannelReader`]; [`open_fifo_writer`] opens a FIFO it
//! reads), and ending it: the whole process group is killed and the child reaped on
//! [`ChildProcess::kill`] and on `Drop`, so no engine process outlives its driver.
//!
//! A failure of the child (EOF or a broken pipe on the frame channel, or the child exiting
//! while a frame is awaited) becomes [`BackendError::ChildFailed`] naming the program, its
//! exit status or signal, and its last output lines. To supervise a new kind of engine,
//! build its [`Command`] and call [`ChildProcess::spawn`] with the [`SpawnOptions`] it
//! needs; nothing here is specific to one engine. Every wait for a frame goes through
//! [`wait_readable`], the one place that polls a channel and checks the writer's liveness.

use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd};
use std::os::unix::fs::OpenOptionsExt;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::signal::{killpg, Signal};
use nix::sys::wait::{waitid, Id, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;

use super::BackendError;

/// Lines kept for error reports by default.
pub const DEFAULT_RING_LINES: usize = 40;

/// How often a blocked frame read checks that the child is still alive.
const LIVENESS_POLL: Duration = Duration::from_millis(200);

/// How long to wait for a child that closed its frame channel to exit before it is
/// reported (and killed) anyway.
const EXIT_GRACE: Duration = Duration::from_secs(3);

/// What the child's stdout is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StdoutUse {
    /// Binary frames to the driver: read with [`ChildProcess::read_exact`].
    Frames,
    /// Log output: drained like stderr.
    Log,
}

/// Options of [`ChildProcess::spawn`].
#[derive(Debug, Clone)]
pub struct SpawnOptions {
    pub stdout: StdoutUse,
    /// Pipe stdin to the driver (frames or commands); otherwise stdin is /dev/null.
    pub stdin: bool,
    /// Full log of the child's log output (created or truncated), written by the child
    /// itself; the last lines of errors are read back from its end.
    pub log_file: Option<PathBuf>,
    /// Number of last log lines kept for error reports.
    pub ring_lines: usize,
    /// How long a frame read polls before it blocks (`backends::placement`).
    pub spin_wait: Duration,
}

impl Default for SpawnOptions {
    fn default() -> Self {
        SpawnOptions {
            stdout: StdoutUse::Frames,
            stdin: true,
            log_file: None,
            ring_lines: DEFAULT_RING_LINES,
            spin_wait: Duration::ZERO,
        }
    }
}

/// Last lines of the child's log output, shared with the drain threads.
#[derive(Debug)]
struct LogRing {
    state: Mutex<RingState>,
    changed: Condvar,
}

#[derive(Debug)]
struct RingState {
    lines: VecDeque<String>,
    capacity: usize,
    /// Drain threads still reading.
    open_streams: usize,
    /// The log file the child writes itself; its end is the source of the last lines.
    log_path: Option<PathBuf>,
}

impl LogRing {
    /// Take whole lines (`text` ends with a newline or is a stream's unterminated last
    /// line) into the ring.
    fn push_lines(&self, text: &[u8]) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let keep = st.capacity;
        // Only the last `capacity` lines can survive: skip the rest without allocating.
        let body = text.strip_suffix(b"\n").unwrap_or(text);
        let mut lines: Vec<&[u8]> = body.rsplit(|&c| c == b'\n').take(keep).collect();
        lines.reverse();
        for line in lines {
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if st.lines.len() == keep {
                st.lines.pop_front();
            }
            st.lines
                .push_back(String::from_utf8_lossy(line).into_owned());
        }
    }

    fn close_stream(&self) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        st.open_streams = st.open_streams.saturating_sub(1);
        self.changed.notify_all();
    }

    /// Wait until every log stream reached EOF, at most `timeout`.
    fn wait_closed(&self, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        while st.open_streams > 0 {
            let now = Instant::now();
            if now >= deadline {
                return;
            }
            st = match self.changed.wait_timeout(st, deadline - now) {
                Ok((g, _)) => g,
                Err(e) => e.into_inner().0,
            };
        }
    }

    fn text(&self) -> String {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(path) = &st.log_path {
            return tail_lines(path, st.capacity);
        }
        st.lines
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// A supervised child process (see the module documentation).
#[derive(Debug)]
pub struct ChildProcess {
    program: String,
    child: Child,
    stdin: Option<ChildStdin>,
    frames: Option<ChildStdout>,
    ring: Arc<LogRing>,
    drains: Vec<JoinHandle<()>>,
    /// Exit status once the child has been reaped.
    status: Option<ExitStatus>,
    spin_wait: Duration,
}

impl ChildProcess {
    /// Start `command` in a new process group. `program` names it in errors. A program
    /// that cannot be started at all is [`BackendError::Unavailable`].
    pub fn spawn(
        program: impl Into<String>,
        mut command: Command,
        options: &SpawnOptions,
    ) -> Result<Self, BackendError> {
        let program = program.into();
        command
            .stdin(if options.stdin {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .process_group(0);
        // With a log file the child writes its log there itself: no pipe, no drain
        // thread, so a chatty engine never wakes the driver (OpenFOAM flushes every line).
        // The last lines are then read back from the file's end.
        let file = match &options.log_file {
            Some(p) => Some(File::create(p).map_err(|e| {
                BackendError::Other(format!("cannot create log file {}: {e}", p.display()))
            })?),
            None => None,
        };
        let log_to = |what: &str| -> Result<Stdio, BackendError> {
            match &file {
                // Duplicates share the file offset, so stdout and stderr lines append.
                Some(f) => f.try_clone().map(Stdio::from).map_err(|e| {
                    BackendError::Other(format!("cannot attach the log file to {what}: {e}"))
                }),
                None => Ok(Stdio::piped()),
            }
        };
        command.stderr(log_to("stderr")?);
        command.stdout(match options.stdout {
            StdoutUse::Frames => Stdio::piped(),
            StdoutUse::Log => log_to("stdout")?,
        });
        let mut child = command.spawn().map_err(|e| BackendError::Unavailable {
            program: program.clone(),
            reason: format!("cannot start {:?}: {e}", command.get_program()),
        })?;
        let stdout = child.stdout.take();
        let stderr = child.stderr.take();
        let (frames, log_stdout) = match options.stdout {
            StdoutUse::Frames => (stdout, None),
            StdoutUse::Log => (None, stdout),
        };
        let streams = usize::from(stderr.is_some()) + usize::from(log_stdout.is_some());
        let ring = Arc::new(LogRing {
            state: Mutex::new(RingState {
                lines: VecDeque::with_capacity(options.ring_lines.max(1)),
                capacity: options.ring_lines.max(1),
                open_streams: streams,
                log_path: options.log_file.clone(),
            }),
            changed: Condvar::new(),
        });
        let mut drains = Vec::new();
        if let Some(err) = stderr {
            drains.push(spawn_drain(&program, "stderr", err, Arc::clone(&ring)));
        }
        if let Some(out) = log_stdout {
            drains.push(spawn_drain(&program, "stdout", out, Arc::clone(&ring)));
        }
        Ok(ChildProcess {
            program,
            stdin: child.stdin.take(),
            child,
            frames,
            ring,
            drains,
            status: None,
            spin_wait: options.spin_wait,
        })
    }

    /// How long frame reads poll before they block, from now on.
    pub fn set_spin_wait(&mut self, spin_wait: Duration) {
        self.spin_wait = spin_wait;
    }

    /// The program name used in errors.
    pub fn program(&self) -> &str {
        &self.program
    }

    /// Process id (also the process-group id) of the child.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Exit status, once the child has been reaped.
    pub fn exit_status(&self) -> Option<ExitStatus> {
        self.status
    }

    /// The last lines of the child's log output, oldest first.
    pub fn last_lines(&self) -> String {
        self.ring.text()
    }

    /// Write all of `data` to the child's stdin.
    pub fn write_all(&mut self, data: &[u8]) -> Result<(), BackendError> {
        let res = match self.stdin.as_mut() {
            Some(w) => w.write_all(data).and_then(|_| w.flush()),
            None => {
                return Err(BackendError::Protocol {
                    program: self.program.clone(),
                    reason: "stdin of the child is closed".into(),
                })
            }
        };
        res.map_err(|e| self.failure(&format!("writing to its stdin failed: {e}")))
    }

    /// Close the child's stdin (an engine reading commands sees EOF).
    pub fn close_stdin(&mut self) {
        self.stdin = None;
    }

    /// Fill `buf` from the frame channel. Blocks while the child computes, but notices
    /// within [`LIVENESS_POLL`] when the child has exited, even if a grandchild still
    /// holds the pipe open.
    pub fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), BackendError> {
        let Some(mut out) = self.frames.take() else {
            return Err(BackendError::Protocol {
                program: self.program.clone(),
                reason: "the child has no frame channel".into(),
            });
        };
        let res = ChannelReader {
            file: &mut out,
            child: self,
            deadline: None,
        }
        .read_exact(buf);
        self.frames = Some(out);
        res.map_err(|e| {
            let what = match e.kind() {
                io::ErrorKind::UnexpectedEof => {
                    format!(
                        "closed its output while a frame of {} bytes was expected",
                        buf.len()
                    )
                }
                io::ErrorKind::BrokenPipe => "exited while a frame was expected".to_string(),
                _ => format!("reading its stdout failed: {e}"),
            };
            self.failure(&what)
        })
    }

    /// True once the child has exited (it is not reaped, so its process group stays
    /// reserved until [`ChildProcess::kill`] or [`ChildProcess::wait_timeout`]).
    pub fn has_exited(&mut self) -> bool {
        if self.status.is_some() {
            return true;
        }
        let pid = Pid::from_raw(self.child.id() as i32);
        match waitid(
            Id::Pid(pid),
            WaitPidFlag::WEXITED | WaitPidFlag::WNOHANG | WaitPidFlag::WNOWAIT,
        ) {
            Ok(WaitStatus::StillAlive) => false,
            Ok(_) => true,
            // ECHILD: already reaped elsewhere; treat as gone.
            Err(_) => true,
        }
    }

    /// Wait up to `timeout` for the child to exit on its own; reaps it (after killing
    /// what is left of its process group) and returns its status.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<ExitStatus> {
        if let Some(s) = self.status {
            return Some(s);
        }
        let deadline = Instant::now().checked_add(timeout);
        loop {
            if self.has_exited() {
                self.kill_group();
                let status = self.reap();
                self.ring.wait_closed(Duration::from_secs(1));
                return status;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Wait for the child to exit on its own (no time limit), then end what is left of
    /// its process group and reap it.
    pub fn wait(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            let pid = Pid::from_raw(self.child.id() as i32);
            // Block until it exits, without reaping, so the group id stays ours.
            while let Err(Errno::EINTR) =
                waitid(Id::Pid(pid), WaitPidFlag::WEXITED | WaitPidFlag::WNOWAIT)
            {}
            self.kill_group();
        }
        let status = self.reap();
        self.ring.wait_closed(Duration::from_secs(1));
        status
    }

    /// End the child: SIGKILL to its whole process group, then reap it.
    pub fn kill(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.kill_group();
        }
        self.stdin = None;
        let status = self.reap();
        self.ring.wait_closed(Duration::from_millis(500));
        status
    }

    /// Build the [`BackendError::ChildFailed`] of a child that stopped answering:
    /// waits briefly for its exit status (killing it if it does not exit) and for its
    /// last log lines.
    pub fn failure(&mut self, what: &str) -> BackendError {
        let status = match self.wait_timeout(EXIT_GRACE) {
            Some(s) => describe_status(s),
            None => {
                self.kill();
                "did not exit and was killed".to_string()
            }
        };
        self.ring.wait_closed(Duration::from_secs(1));
        BackendError::ChildFailed {
            program: self.program.clone(),
            reason: format!("{what}; {status}"),
            last_lines: self.last_lines(),
        }
    }

    fn kill_group(&mut self) {
        if self.status.is_none() {
            // The child is alive or a zombie, so its process-group id is still ours.
            let _ = killpg(Pid::from_raw(self.child.id() as i32), Signal::SIGKILL);
        }
    }

    fn reap(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.wait().ok();
        }
        self.status
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        self.kill();
        for h in self.drains.drain(..) {
            if h.is_finished() {
                let _ = h.join();
            }
        }
    }
}

/// Bytes read back from the end of a log file for its last lines.
const TAIL_BYTES: u64 = 64 * 1024;

/// The last `n` lines of the file at `path` (at most [`TAIL_BYTES`] of it), oldest first;
/// empty when it cannot be read.
fn tail_lines(path: &Path, n: usize) -> String {
    let Ok(mut f) = File::open(path) else {
        return String::new();
    };
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let start = len.saturating_sub(TAIL_BYTES);
    let mut buf = Vec::new();
    if f.seek(SeekFrom::Start(start)).is_err() || f.read_to_end(&mut buf).is_err() {
        return String::new();
    }
    let text = String::from_utf8_lossy(&buf);
    let mut lines: Vec<&str> = text.lines().collect();
    if start > 0 && !lines.is_empty() {
        // The first line was cut by the window.
        lines.remove(0);
    }
    let from = lines.len().saturating_sub(n);
    lines[from..]
        .iter()
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Size of a drain thread's read buffer; a line longer than this is split.
const DRAIN_BUFFER: usize = 64 * 1024;

fn spawn_drain<R: Read + Send + 'static>(
    program: &str,
    stream: &str,
    mut reader: R,
    ring: Arc<LogRing>,
) -> JoinHandle<()> {
    let name = format!("{program}-{stream}");
    let spawned = std::thread::Builder::new().name(name).spawn({
        let ring = Arc::clone(&ring);
        move || {
            // One read per wake-up, whole lines into the ring.
            let mut buf = vec![0u8; DRAIN_BUFFER];
            let mut filled = 0;
            loop {
                match reader.read(&mut buf[filled..]) {
                    Ok(0) => break,
                    Ok(k) => filled += k,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(_) => break,
                }
                let cut = match buf[..filled].iter().rposition(|&c| c == b'\n') {
                    Some(p) => p + 1,
                    None if filled == buf.len() => filled,
                    None => continue,
                };
                ring.push_lines(&buf[..cut]);
                buf.copy_within(cut..filled, 0);
                filled -= cut;
            }
            if filled > 0 {
                ring.push_lines(&buf[..filled]);
            }
            ring.close_stream();
        }
    });
    match spawned {
        Ok(h) => h,
        Err(_) => {
            // No thread: the stream is not drained; count it closed so waits end.
            ring.close_stream();
            std::thread::spawn(|| {})
        }
    }
}

/// A process that the reader of one of its channels can check for exit without
/// blocking.
pub trait Liveness {
    /// True once the process has exited.
    fn exited(&mut self) -> bool;
    /// How long a reader polls the channel before it blocks (`backends::placement`).
    fn spin_wait(&self) -> Duration {
        Duration::ZERO
    }
}

impl Liveness for ChildProcess {
    fn exited(&mut self) -> bool {
        // Does not reap, so the process group stays reserved for the final kill.
        self.has_exited()
    }
    fn spin_wait(&self) -> Duration {
        self.spin_wait
    }
}

/// A bare `std` child (tests that drive an engine by hand); `try_wait` reaps it.
impl Liveness for std::process::Child {
    fn exited(&mut self) -> bool {
        !matches!(self.try_wait(), Ok(None))
    }
}

/// Why [`wait_readable`] returned without data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NotReadable {
    /// The writer exited and nothing is left to read.
    Exited,
    /// The deadline passed.
    TimedOut,
}

impl From<NotReadable> for io::Error {
    fn from(e: NotReadable) -> io::Error {
        match e {
            NotReadable::Exited => io::Error::new(
                io::ErrorKind::BrokenPipe,
                "the process exited while a frame was expected",
            ),
            NotReadable::TimedOut => io::Error::new(
                io::ErrorKind::TimedOut,
                "no data from the process before the deadline",
            ),
        }
    }
}

/// A yield that kept the caller off the CPU this long means another process wanted the core.
/// Measured here: an uncontended yield returns within a few microseconds, with rare
/// 0.1–0.4 ms hiccups of the virtual machine; on a core another job computes on, a yield
/// takes 2–4 ms (that job's time slice).
pub const YIELD_CONTENDED: Duration = Duration::from_millis(1);

/// After [`SPIN_STRIKES`] contended yields within [`SPIN_STRIKE_WINDOW`], every waiter of
/// this process blocks at once for this long, then tries polling again. A yielding poller on
/// a contended core waits a whole time slice of the other process for the CPU
/// (milliseconds), so polling then costs far more than blocking; contention from other jobs
/// usually lasts, hence the pause. A single slow step of an engine sharing the core (a time
/// folder being written) or a hiccup of the machine is not contention, hence the strikes.
pub const SPIN_BACKOFF: Duration = Duration::from_secs(1);

/// Contended yields within [`SPIN_STRIKE_WINDOW`] that suspend polling.
pub const SPIN_STRIKES: u32 = 3;

/// See [`SPIN_STRIKES`].
pub const SPIN_STRIKE_WINDOW: Duration = Duration::from_millis(100);

/// Until when polling is suspended (see [`SPIN_BACKOFF`]), in nanoseconds since
/// [`spin_epoch`].
static SPIN_SUSPENDED_UNTIL: AtomicU64 = AtomicU64::new(0);

/// Start of the current strike window [ns since [`spin_epoch`]] and its strikes.
static SPIN_WINDOW_START: AtomicU64 = AtomicU64::new(0);
static SPIN_WINDOW_STRIKES: AtomicU32 = AtomicU32::new(0);

/// Counts a contended yield at `now`; true when polling is to be suspended.
fn strike(now: Instant) -> bool {
    let t = nanos_since_epoch(now);
    let start = SPIN_WINDOW_START.load(Ordering::Relaxed);
    if t.saturating_sub(start) > SPIN_STRIKE_WINDOW.as_nanos() as u64 {
        SPIN_WINDOW_START.store(t, Ordering::Relaxed);
        SPIN_WINDOW_STRIKES.store(1, Ordering::Relaxed);
        return SPIN_STRIKES <= 1;
    }
    if SPIN_WINDOW_STRIKES.fetch_add(1, Ordering::Relaxed) + 1 >= SPIN_STRIKES {
        SPIN_WINDOW_STRIKES.store(0, Ordering::Relaxed);
        return true;
    }
    false
}

fn spin_epoch() -> Instant {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    *EPOCH.get_or_init(Instant::now)
}

fn nanos_since_epoch(t: Instant) -> u64 {
    t.saturating_duration_since(spin_epoch()).as_nanos() as u64
}

/// Poll `fd` without blocking, yielding the CPU between polls, until it is readable (true),
/// `until` has passed or a yield shows that the core is contended (false: the caller
/// blocks; see [`SPIN_BACKOFF`]). See `backends::placement` for when this pays.
fn spin_until_readable(fd: BorrowedFd<'_>, until: Instant) -> bool {
    let readable = || {
        let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
        poll(&mut fds, PollTimeout::ZERO).is_ok_and(|n| n > 0)
    };
    if nanos_since_epoch(Instant::now()) < SPIN_SUSPENDED_UNTIL.load(Ordering::Relaxed) {
        return readable();
    }
    loop {
        if readable() {
            return true;
        }
        let before = Instant::now();
        if before >= until {
            return false;
        }
        std::thread::yield_now();
        let after = Instant::now();
        if after - before > YIELD_CONTENDED {
            if strike(after) {
                let resume = nanos_since_epoch(after + SPIN_BACKOFF);
                SPIN_SUSPENDED_UNTIL.store(resume, Ordering::Relaxed);
            }
            return readable();
        }
    }
}

/// Wait until `fd` has data or is at end of file (first polling it for the writer's
/// [`Liveness::spin_wait`], if any), checking every [`LIVENESS_POLL`] that
/// `writer` is still alive and that `deadline` has not passed. A FIFO whose writer has
/// not connected yet is not readable (Linux reports POLLHUP only once a writer has come
/// and gone), so a reader may wait here before the child has opened its end.
pub fn wait_readable<L: Liveness + ?Sized>(
    fd: BorrowedFd<'_>,
    writer: &mut L,
    deadline: Option<Instant>,
) -> io::Result<()> {
    let spin = writer.spin_wait();
    if !spin.is_zero() && spin_until_readable(fd, Instant::now() + spin) {
        return Ok(());
    }
    loop {
        let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
        let timeout = match deadline {
            Some(d) => LIVENESS_POLL.min(d.saturating_duration_since(Instant::now())),
            None => LIVENESS_POLL,
        };
        match poll(&mut fds, PollTimeout::from(timeout.as_millis() as u16)) {
            Ok(n) if n > 0 => return Ok(()),
            Ok(_) | Err(Errno::EINTR) => {}
            Err(e) => return Err(e.into()),
        }
        if writer.exited() {
            // Data written just before the exit is still delivered.
            let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
            if poll(&mut fds, PollTimeout::ZERO).is_ok_and(|n| n > 0) {
                return Ok(());
            }
            return Err(NotReadable::Exited.into());
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(NotReadable::TimedOut.into());
        }
    }
}

/// `Read` over a channel fed by a supervised process (its stdout, or a FIFO it writes):
/// every read waits in [`wait_readable`], so it fails instead of hanging when the
/// process has exited (`BrokenPipe`) or the deadline has passed (`TimedOut`). The file
/// may be non-blocking (a FIFO opened before its writer).
pub struct ChannelReader<'a, C: Liveness + ?Sized = ChildProcess, F: Read + AsFd = File> {
    pub file: &'a mut F,
    pub child: &'a mut C,
    pub deadline: Option<Instant>,
}

impl<C: Liveness + ?Sized, F: Read + AsFd> Read for ChannelReader<'_, C, F> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        loop {
            wait_readable(self.file.as_fd(), self.child, self.deadline)?;
            match self.file.read(buf) {
                Err(e)
                    if e.kind() == io::ErrorKind::WouldBlock
                        || e.kind() == io::ErrorKind::Interrupted => {}
                other => return other,
            }
        }
    }
}

/// Create a FIFO (mode 0600) at `path`.
pub fn make_fifo(path: &Path) -> Result<(), BackendError> {
    nix::unistd::mkfifo(
        path,
        nix::sys::stat::Mode::S_IRUSR | nix::sys::stat::Mode::S_IWUSR,
    )
    .map_err(|e| BackendError::Other(format!("mkfifo {}: {e}", path.display())))
}

/// Open the read end of a FIFO without waiting for a writer (non-blocking; read it
/// through [`ChannelReader`]).
pub fn open_fifo_reader(path: &Path) -> io::Result<File> {
    OpenOptions::new()
        .read(true)
        .custom_flags(OFlag::O_NONBLOCK.bits())
        .open(path)
}

/// Open the write end of a FIFO once its reader (`child`) has opened it, checking that
/// the child is alive and the deadline not passed meanwhile; the returned file does
/// blocking writes.
pub fn open_fifo_writer<C: Liveness + ?Sized>(
    path: &Path,
    child: &mut C,
    deadline: Instant,
) -> io::Result<File> {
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
                if child.exited() {
                    return Err(io::Error::new(
                        io::ErrorKind::BrokenPipe,
                        "the process exited before opening the pipe",
                    ));
                }
                if Instant::now() > deadline {
                    return Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        "the process did not open the pipe in time",
                    ));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(e),
        }
    }
}

/// "exited with status 1", "killed by signal 9 (SIGKILL)".
pub fn describe_status(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        format!("exited with status {code}")
    } else if let Some(sig) = status.signal() {
        match Signal::try_from(sig) {
            Ok(s) => format!("killed by signal {sig} ({})", s.as_str()),
            Err(_) => format!("killed by signal {sig}"),
        }
    } else {
        format!("ended with {status}")
    }
}

/// The hint attached to every missing-engine error.
pub const INSTALL_HINT: &str = "run scripts/install-externals.sh to install YADE and OpenFOAM";

/// Check that `path` is an executable file; otherwise [`BackendError::Unavailable`].
pub fn require_executable(program: &str, path: &Path) -> Result<PathBuf, BackendError> {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() && m.permissions().mode() & 0o111 != 0 => Ok(path.to_path_buf()),
        Ok(_) => Err(BackendError::Unavailable {
            program: program.into(),
            reason: format!(
                "{} is not an executable file; {INSTALL_HINT}",
                path.display()
            ),
        }),
        Err(e) => Err(BackendError::Unavailable {
            program: program.into(),
            reason: format!("{}: {e}; {INSTALL_HINT}", path.display()),
        }),
    }
}

/// Find `name` on PATH (or take it as a path when it contains a '/').
pub fn find_program(name: &str) -> Result<PathBuf, BackendError> {
    if name.contains('/') {
        return require_executable(name, Path::new(name));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let cand = dir.join(name);
        if require_executable(name, &cand).is_ok() {
            return Ok(cand);
        }
    }
    Err(BackendError::Unavailable {
        program: name.into(),
        reason: format!("not found on PATH; {INSTALL_HINT}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> Command {
        let mut c = Command::new("/bin/sh");
        c.arg("-c").arg(script);
        c
    }

    #[test]
    fn ring_keeps_last_lines_and_failure_names_exit_status() {
        let opts = SpawnOptions {
            ring_lines: 3,
            ..Default::default()
        };
        let mut p = ChildProcess::spawn(
            "demo",
            sh("for i in 1 2 3 4 5; do echo line$i >&2; done; exit 7"),
            &opts,
        )
        .unwrap();
        let mut buf = [0u8; 4];
        let err = p.read_exact(&mut buf).unwrap_err();
        match err {
            BackendError::ChildFailed {
                program,
                reason,
                last_lines,
            } => {
                assert_eq!(program, "demo");
                assert!(reason.contains("exited with status 7"), "{reason}");
                assert_eq!(last_lines, "line3\nline4\nline5");
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn frames_pass_and_log_file_gets_everything() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("child.log");
        let opts = SpawnOptions {
            log_file: Some(log.clone()),
            ..Default::default()
        };
        let mut p = ChildProcess::spawn(
            "demo",
            sh("echo a >&2; echo b >&2; head -c 5 >/dev/null; printf 'HELLO'"),
            &opts,
        )
        .unwrap();
        p.write_all(b"12345").unwrap();
        let mut buf = [0u8; 5];
        p.read_exact(&mut buf).unwrap();
        assert_eq!(&buf, b"HELLO");
        let status = p.wait_timeout(Duration::from_secs(5)).unwrap();
        assert!(status.success());
        p.kill();
        assert_eq!(std::fs::read_to_string(&log).unwrap(), "a\nb\n");
    }

    #[test]
    fn exit_is_noticed_while_a_grandchild_holds_the_pipe() {
        // The shell leaves a sleeping grandchild holding stdout, then is killed: the
        // read must not wait for the grandchild, and kill() ends the whole group.
        let mut p = ChildProcess::spawn(
            "demo",
            sh("sleep 30 & echo started >&2; kill -9 $$"),
            &SpawnOptions::default(),
        )
        .unwrap();
        let t0 = Instant::now();
        let mut buf = [0u8; 1];
        let err = p.read_exact(&mut buf).unwrap_err();
        assert!(t0.elapsed() < Duration::from_secs(5));
        let BackendError::ChildFailed { reason, .. } = err else {
            panic!("unexpected {err:?}")
        };
        assert!(reason.contains("SIGKILL"), "{reason}");
    }

    #[test]
    fn log_mode_drains_stdout_and_wait_returns_the_status() {
        let opts = SpawnOptions {
            stdout: StdoutUse::Log,
            stdin: false,
            ..Default::default()
        };
        let mut p =
            ChildProcess::spawn("demo", sh("echo out; echo err >&2; exit 3"), &opts).unwrap();
        let status = p.wait().unwrap();
        assert_eq!(status.code(), Some(3));
        let lines = p.last_lines();
        assert!(lines.contains("out") && lines.contains("err"), "{lines}");
        assert_eq!(describe_status(status), "exited with status 3");
    }

    #[test]
    fn two_streams_into_one_log_file_keep_lines_whole_and_in_order() {
        // Two streams into one log file, many small writes: every line must arrive
        // whole (never interleaved within a line) and each stream in its order.
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("both.log");
        let opts = SpawnOptions {
            stdout: StdoutUse::Log,
            stdin: false,
            log_file: Some(log.clone()),
            ring_lines: 5,
            ..Default::default()
        };
        let script =
            "i=0; while [ $i -lt 3000 ]; do i=$((i+1)); echo out$i; echo err$i >&2; done; \
                      printf 'no newline'";
        let mut p = ChildProcess::spawn("demo", sh(script), &opts).unwrap();
        assert!(p.wait().unwrap().success());
        let text = std::fs::read_to_string(&log).unwrap();
        let (mut out, mut err) = (0, 0);
        for line in text.lines() {
            if let Some(k) = line.strip_prefix("out") {
                out += 1;
                assert_eq!(k.parse::<usize>().unwrap(), out, "{line}");
            } else if let Some(k) = line.strip_prefix("err") {
                err += 1;
                assert_eq!(k.parse::<usize>().unwrap(), err, "{line}");
            } else {
                assert_eq!(line, "no newline");
            }
        }
        assert_eq!((out, err), (3000, 3000));
        let last = p.last_lines();
        assert_eq!(last.lines().count(), 5, "{last}");
        assert!(
            last.contains("no newline") && last.contains("3000"),
            "{last}"
        );
    }

    #[test]
    fn spinning_reads_get_frames_early_or_late_and_notice_an_exit() {
        // Replies after 50 ms: once within the spin budget (200 ms), once after it (5 ms,
        // then the blocking wait takes over); then the child exits mid-spin.
        for spin_ms in [200, 5] {
            let opts = SpawnOptions {
                spin_wait: Duration::from_millis(spin_ms),
                ..Default::default()
            };
            let mut p = ChildProcess::spawn(
                "demo",
                sh("head -c 1 >/dev/null; sleep 0.05; printf 'AB'; head -c 1 >/dev/null; exit 3"),
                &opts,
            )
            .unwrap();
            p.write_all(b"x").unwrap();
            let mut buf = [0u8; 2];
            p.read_exact(&mut buf).unwrap();
            assert_eq!(&buf, b"AB");
            p.write_all(b"y").unwrap();
            let err = p.read_exact(&mut buf[..1]).unwrap_err();
            let BackendError::ChildFailed { reason, .. } = err else {
                panic!("unexpected {err:?}")
            };
            assert!(reason.contains("status 3"), "{reason}");
        }
    }

    #[test]
    fn missing_program_is_unavailable() {
        let err = ChildProcess::spawn(
            "nothing",
            Command::new("/nonexistent/bin/prog"),
            &SpawnOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(err, BackendError::Unavailable { .. }), "{err:?}");
        assert!(find_program("surely-not-a-program-name").is_err());
        assert!(find_program("sh").is_ok());
    }
}
