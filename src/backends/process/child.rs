//! [`ChildProcess`]: an engine process in its own process group, its frame channel on stdout,
//! its log output, the deadlines of the waits for it (`stall.rs`), and its end (the whole
//! group killed and the child reaped on [`ChildProcess::kill`], on a missed deadline and on
//! `Drop`).

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::AsFd;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::sys::signal::{killpg, Signal};
use nix::sys::wait::{waitid, Id, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;

use super::channel::{set_nonblocking, ChannelReader, ChannelWriter, Liveness};
use super::log_ring::{spawn_drain, LogRing};
use super::stall::{process_state, ProcState, ReplyClock, Wait, DEFAULT_STALL_TIMEOUT};
use crate::backends::BackendError;

/// Lines kept for error reports by default.
pub const DEFAULT_RING_LINES: usize = 40;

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
    /// Floor of the deadline of every wait for the child (`run.stall_timeout`; `stall.rs`).
    pub stall_timeout: Duration,
}

impl Default for SpawnOptions {
    fn default() -> Self {
        SpawnOptions {
            stdout: StdoutUse::Frames,
            stdin: true,
            log_file: None,
            ring_lines: DEFAULT_RING_LINES,
            spin_wait: Duration::ZERO,
            stall_timeout: DEFAULT_STALL_TIMEOUT,
        }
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
    /// Deadlines of the waits for the child, from its measured reply times.
    clock: ReplyClock,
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
        let stdin = child.stdin.take();
        if let Some(w) = &stdin {
            // Writes wait in `wait_writable`, with a deadline, when the pipe is full.
            set_nonblocking(w.as_fd(), true).map_err(|e| {
                BackendError::Other(format!(
                    "cannot make the stdin pipe of {program} non-blocking: {e}"
                ))
            })?;
        }
        let stdout = child.stdout.take();
        let stderr = child.stderr.take();
        let (frames, log_stdout) = match options.stdout {
            StdoutUse::Frames => (stdout, None),
            StdoutUse::Log => (None, stdout),
        };
        let streams = usize::from(stderr.is_some()) + usize::from(log_stdout.is_some());
        let ring = Arc::new(LogRing::new(
            options.ring_lines,
            streams,
            options.log_file.clone(),
        ));
        let mut drains = Vec::new();
        if let Some(err) = stderr {
            drains.push(spawn_drain(&program, "stderr", err, Arc::clone(&ring)));
        }
        if let Some(out) = log_stdout {
            drains.push(spawn_drain(&program, "stdout", out, Arc::clone(&ring)));
        }
        Ok(ChildProcess {
            program,
            stdin,
            child,
            frames,
            ring,
            drains,
            status: None,
            spin_wait: options.spin_wait,
            clock: ReplyClock::new(options.stall_timeout),
        })
    }

    /// The floor of the deadlines of the waits for the child, from now on.
    pub fn set_stall_timeout(&mut self, floor: Duration) {
        self.clock.set_floor(floor);
    }

    /// The floor of the deadlines of the waits for the child (`run.stall_timeout`).
    pub fn stall_timeout(&self) -> Duration {
        self.clock.floor()
    }

    /// The slowest reply per unit of work measured so far (`stall.rs`).
    pub fn slowest_reply(&self) -> Duration {
        self.clock.slowest()
    }

    /// A request of `work` units (DEM steps of the YADE worker; 1 for anything else) is
    /// being written now, on a channel the caller writes itself (a FIFO): its reply time
    /// is measured from here. [`ChildProcess::write_request`] calls it.
    pub fn request_sent(&mut self, work: u64) {
        self.clock.request_sent(work);
    }

    /// Begin a wait for `what` on a channel the caller reads or writes itself (a FIFO,
    /// through a [`ChannelReader`] or [`ChannelWriter`] with this deadline); `None`: no
    /// deadline (too far to represent). When it passes, report [`ChildProcess::stalled`].
    pub fn begin_wait(&mut self, what: Wait) -> Option<Instant> {
        self.clock.begin(what)
    }

    /// A read of the reply to the last request completed (on a channel the caller reads
    /// itself): the time since the request counts as a reply time.
    pub fn reply_read(&mut self) {
        self.clock.reply_read();
    }

    /// The error of a child that missed the deadline of the wait begun last: names it, the
    /// time waited, the deadline and the child's scheduling state (`stopped`, `running`, ...,
    /// read before it is killed); its process group is then killed and it is reaped. `waiting_for`
    /// says what the driver waited for, if known ("the OUTPUT frame of fluid step 12").
    pub fn stalled(&mut self, waiting_for: Option<&str>) -> BackendError {
        let pid = self.pid();
        let state = process_state(pid);
        let what = self.clock.describe_stall();
        self.kill();
        let context = waiting_for.map_or_else(String::new, |w| format!(" while waiting for {w}"));
        let hint = match state {
            ProcState::Running | ProcState::Sleeping | ProcState::Disk => {
                " (if it is only slow, raise run.stall_timeout)"
            }
            _ => "",
        };
        BackendError::ChildFailed {
            program: self.program.clone(),
            reason: format!(
                "{} (pid {pid}) {what}{context}; its state is `{state}` — killed{hint}",
                self.program
            ),
            last_lines: self.last_lines(),
        }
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

    /// Write all of `data`, a request of one unit of work, to the child's stdin
    /// ([`ChildProcess::write_request`]).
    pub fn write_all(&mut self, data: &[u8]) -> Result<(), BackendError> {
        self.write_request(data, 1)
    }

    /// Write all of `data`, a request of `work` units (DEM steps of the YADE worker), to
    /// the child's stdin. A pipe that cannot take it all at once is waited on with the
    /// deadline of a reply to this request; a child that misses it is [`stalled`].
    ///
    /// [`stalled`]: ChildProcess::stalled
    pub fn write_request(&mut self, data: &[u8], work: u64) -> Result<(), BackendError> {
        let Some(mut w) = self.stdin.take() else {
            return Err(BackendError::Protocol {
                program: self.program.clone(),
                reason: "stdin of the child is closed".into(),
            });
        };
        self.clock.request_sent(work);
        let deadline = self.clock.begin(Wait::Send);
        let res = ChannelWriter {
            file: &mut w,
            child: self,
            deadline,
        }
        .write_all(data)
        .and_then(|_| w.flush());
        self.stdin = Some(w);
        res.map_err(|e| match e.kind() {
            io::ErrorKind::TimedOut => self.stalled(None),
            _ => self.failure(&format!("writing to its stdin failed: {e}")),
        })
    }

    /// Close the child's stdin (an engine reading commands sees EOF).
    pub fn close_stdin(&mut self) {
        self.stdin = None;
    }

    /// Fill `buf` from the frame channel with (part of) the reply to the last request.
    /// Blocks while the child computes, but notices within the liveness poll interval
    /// (0.2 s) when the child has exited, even if a grandchild still holds the pipe open,
    /// and reports a child that sends nothing before the deadline of a reply
    /// ([`ChildProcess::stalled`]; `stall.rs`). The time since the request counts as a
    /// reply time.
    pub fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), BackendError> {
        self.read_frame(buf, Wait::Reply)
    }

    /// Fill `buf` from the frame channel during start-up (the first frame, before any
    /// request): the deadline is `max(run.stall_timeout, timeout)` and the time does not
    /// count as a reply time.
    pub fn read_exact_within(
        &mut self,
        buf: &mut [u8],
        timeout: Duration,
    ) -> Result<(), BackendError> {
        self.read_frame(buf, Wait::Startup(timeout))
    }

    fn read_frame(&mut self, buf: &mut [u8], what: Wait) -> Result<(), BackendError> {
        let Some(mut out) = self.frames.take() else {
            return Err(BackendError::Protocol {
                program: self.program.clone(),
                reason: "the child has no frame channel".into(),
            });
        };
        let deadline = self.clock.begin(what);
        let res = ChannelReader {
            file: &mut out,
            child: self,
            deadline,
        }
        .read_exact(buf);
        self.frames = Some(out);
        if res.is_ok() && what == Wait::Reply {
            self.clock.reply_read();
        }
        res.map_err(|e| {
            let what = match e.kind() {
                io::ErrorKind::TimedOut => return self.stalled(None),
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
    /// The error of a child that sent a corrupt frame: killed and reaped now (what follows
    /// in its stream cannot be trusted), with its last lines.
    pub fn corrupt(&mut self, reason: String) -> BackendError {
        self.kill();
        self.ring.wait_closed(Duration::from_secs(1));
        BackendError::Corrupt {
            program: self.program.clone(),
            reason,
            last_lines: self.last_lines(),
        }
    }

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
            // Descendants that left the group (Open MPI gives each rank a group of its
            // own) first, while they are still the child's: killing the child first would
            // hand them to init.
            for pid in descendants(self.child.id()) {
                let _ = nix::sys::signal::kill(Pid::from_raw(pid as i32), Signal::SIGKILL);
            }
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

/// The processes descended from `pid` (children, their children, …) from
/// `/proc/<pid>/task/<tid>/children`; empty where that file does not exist.
fn descendants(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let mut todo = vec![pid];
    while let Some(p) = todo.pop() {
        let Ok(tasks) = std::fs::read_dir(format!("/proc/{p}/task")) else {
            continue;
        };
        for task in tasks.flatten() {
            let Ok(text) = std::fs::read_to_string(task.path().join("children")) else {
                continue;
            };
            for c in text
                .split_whitespace()
                .filter_map(|t| t.parse::<u32>().ok())
            {
                if !out.contains(&c) && out.len() < 4096 {
                    out.push(c);
                    todo.push(c);
                }
            }
        }
    }
    out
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

impl Liveness for ChildProcess {
    fn exited(&mut self) -> bool {
        // Does not reap, so the process group stays reserved for the final kill.
        self.has_exited()
    }
    fn spin_wait(&self) -> Duration {
        self.spin_wait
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::process::{find_program, STALL_FACTOR};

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

    /// A live (not zombie) process of group `pgid` is left, 1 s after the kill: a killed
    /// grandchild is reaped by init (or by no one, in a container), not by us.
    fn group_alive(pgid: u32) -> bool {
        let members = || {
            let mut live = Vec::new();
            for entry in std::fs::read_dir("/proc").unwrap().flatten() {
                let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
                let Some((_, rest)) = stat.rsplit_once(')') else {
                    continue;
                };
                // state ppid pgrp ...
                let f: Vec<&str> = rest.split_whitespace().take(3).collect();
                if f.len() == 3 && f[2] == pgid.to_string() && f[0] != "Z" && f[0] != "X" {
                    live.push(entry.file_name());
                }
            }
            live
        };
        let t0 = Instant::now();
        while !members().is_empty() {
            if t0.elapsed() > Duration::from_secs(1) {
                eprintln!("live in group {pgid}: {:?}", members());
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    fn stall_options(floor_ms: u64) -> SpawnOptions {
        SpawnOptions {
            stall_timeout: Duration::from_millis(floor_ms),
            ..Default::default()
        }
    }

    #[test]
    fn a_child_that_never_answers_misses_the_deadline_and_its_group_is_killed() {
        // The shell's `sleep` never answers: the read gives up at the floor (0.5 s, no
        // reply measured yet) and the whole group (shell and sleep) is killed.
        let mut p = ChildProcess::spawn(
            "demo",
            sh("echo waiting >&2; sleep 100; echo never"),
            &stall_options(500),
        )
        .unwrap();
        let pid = p.pid();
        p.write_all(b"request").unwrap();
        let t0 = Instant::now();
        let mut buf = [0u8; 4];
        let err = p.read_exact(&mut buf).unwrap_err();
        let took = t0.elapsed();
        assert!(
            took >= Duration::from_millis(500) && took < Duration::from_secs(2),
            "{took:?}"
        );
        let BackendError::ChildFailed {
            program,
            reason,
            last_lines,
        } = &err
        else {
            panic!("unexpected {err:?}")
        };
        assert_eq!(program, "demo");
        let head = format!("demo (pid {pid}) sent nothing for 0.");
        assert!(reason.starts_with(&head), "{reason}");
        assert!(
            reason.contains(
                "(deadline: max(run.stall_timeout = 0.5 s, 50 × the slowest step so far 0 s) \
                 = 0.500 s); its state is `sleeping` — killed (if it is only slow, raise \
                 run.stall_timeout)"
            ),
            "{reason}"
        );
        assert_eq!(last_lines, "waiting");
        assert!(p.exit_status().is_some(), "reaped");
        assert!(!group_alive(pid), "the group of {pid} is gone");
        eprintln!("{err}");
    }

    #[test]
    fn a_stopped_child_is_reported_as_stopped_after_fifty_times_its_slowest_reply() {
        // Answers each byte with a byte after 40 ms: after a few replies the deadline is
        // 50 × 40 ms = 2 s > the floor (0.2 s), so a reply of 0.5 s is still awaited; then
        // the child is stopped and reported within the grown deadline.
        let mut p = ChildProcess::spawn(
            "demo",
            sh("while head -c 1 >/dev/null; do sleep 0.04; printf A; done"),
            &stall_options(200),
        )
        .unwrap();
        let mut buf = [0u8; 1];
        for _ in 0..3 {
            p.write_all(b"x").unwrap();
            p.read_exact(&mut buf).unwrap();
        }
        let slowest = p.slowest_reply();
        assert!(
            slowest >= Duration::from_millis(40) && slowest < Duration::from_millis(500),
            "{slowest:?}"
        );
        let pid = p.pid();
        nix::sys::signal::kill(Pid::from_raw(pid as i32), Signal::SIGSTOP).unwrap();
        let t0 = Instant::now();
        p.write_all(b"x").unwrap();
        let err = p.read_exact(&mut buf).unwrap_err();
        let took = t0.elapsed();
        let deadline = (slowest * STALL_FACTOR).max(Duration::from_millis(200));
        assert!(
            took >= deadline && took < deadline + Duration::from_secs(1),
            "{took:?} for a deadline of {deadline:?}"
        );
        let BackendError::ChildFailed { reason, .. } = &err else {
            panic!("unexpected {err:?}")
        };
        assert!(
            reason.contains("its state is `stopped` — killed"),
            "{reason}"
        );
        assert!(
            reason.contains("50 × the slowest step so far 0.0"),
            "{reason}"
        );
        assert!(!reason.contains("raise run.stall_timeout"), "{reason}");
        assert!(!group_alive(pid));
    }

    #[test]
    fn a_request_the_child_never_reads_misses_the_deadline() {
        // More than a pipe holds, to a child that never reads its stdin.
        let mut p = ChildProcess::spawn("demo", sh("sleep 100"), &stall_options(300)).unwrap();
        let pid = p.pid();
        let t0 = Instant::now();
        let err = p.write_request(&vec![0u8; 1 << 20], 7).unwrap_err();
        assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
        let BackendError::ChildFailed { reason, .. } = &err else {
            panic!("unexpected {err:?}")
        };
        assert!(
            reason.contains(") took nothing of its input for 0."),
            "{reason}"
        );
        assert!(reason.contains("× 7 steps of this request"), "{reason}");
        assert!(!group_alive(pid));
    }

    #[test]
    fn startup_reads_get_their_own_limit_and_are_not_measured() {
        let mut p = ChildProcess::spawn(
            "demo",
            sh("sleep 0.3; printf R; sleep 100"),
            &stall_options(100),
        )
        .unwrap();
        let mut buf = [0u8; 1];
        p.read_exact_within(&mut buf, Duration::from_secs(5))
            .unwrap();
        assert_eq!(p.slowest_reply(), Duration::ZERO);
        let err = p
            .read_exact_within(&mut buf, Duration::from_millis(200))
            .unwrap_err();
        let BackendError::ChildFailed { reason, .. } = &err else {
            panic!("unexpected {err:?}")
        };
        assert!(
            reason.contains("(deadline: max(run.stall_timeout = 0.1 s, 0.2 s for start-up))"),
            "{reason}"
        );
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
