//! Waiting for a frame on a channel fed by a supervised process (its stdout, or a FIFO it
//! writes): [`wait_readable`], the one place that polls a channel and checks the writer's
//! liveness, and [`ChannelReader`] on top of it; and the other way, waiting until a
//! channel the process reads (its stdin, or a FIFO) takes more bytes: [`wait_writable`]
//! and [`ChannelWriter`], so that a request larger than the pipe's buffer cannot block the
//! driver forever on a process that stopped reading.

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::{AsFd, BorrowedFd};
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

use super::child::ChildProcess;
use super::spin::spin_until_readable;

/// How often a blocked frame read checks that the child is still alive.
pub(super) const LIVENESS_POLL: Duration = Duration::from_millis(200);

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

/// A bare `std` child (tests that drive an engine by hand); `try_wait` reaps it.
impl Liveness for std::process::Child {
    fn exited(&mut self) -> bool {
        !matches!(self.try_wait(), Ok(None))
    }
}

/// The error of a wait given up because SIGINT/SIGTERM arrived (`crate::signals`): the
/// run is being interrupted, and waiting for a stalled child's deadline would delay it.
pub const INTERRUPTED: &str = "interrupted by a signal while waiting for the process";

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

/// Poll timeout of at most [`LIVENESS_POLL`] and not beyond `deadline`.
fn poll_timeout(deadline: Option<Instant>) -> PollTimeout {
    let timeout = match deadline {
        Some(d) => LIVENESS_POLL.min(d.saturating_duration_since(Instant::now())),
        None => LIVENESS_POLL,
    };
    PollTimeout::from(timeout.as_millis() as u16)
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
    match wait_ready(fd, PollFlags::POLLIN, writer, deadline) {
        Ok(()) => Ok(()),
        Err(NotReady::Failed(e)) => Err(e),
        Err(NotReady::Interrupted) => Err(io::Error::other(INTERRUPTED)),
        Err(NotReady::Exited) => {
            // Data written just before the exit is still delivered.
            let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
            if poll(&mut fds, PollTimeout::ZERO).is_ok_and(|n| n > 0) {
                return Ok(());
            }
            Err(NotReadable::Exited.into())
        }
        Err(NotReady::TimedOut) => Err(NotReadable::TimedOut.into()),
    }
}

/// Why [`wait_ready`] gave up.
enum NotReady {
    Failed(io::Error),
    /// SIGINT/SIGTERM is pending (`crate::signals`).
    Interrupted,
    /// The process at the other end has exited.
    Exited,
    TimedOut,
}

/// Poll `fd` for `flags` in slices of at most [`LIVENESS_POLL`] until it is ready,
/// checking between slices for a pending SIGINT/SIGTERM, that `peer` (the process at the
/// other end) is alive, and that `deadline` has not passed.
fn wait_ready<L: Liveness + ?Sized>(
    fd: BorrowedFd<'_>,
    flags: PollFlags,
    peer: &mut L,
    deadline: Option<Instant>,
) -> Result<(), NotReady> {
    loop {
        let mut fds = [PollFd::new(fd, flags)];
        match poll(&mut fds, poll_timeout(deadline)) {
            Ok(n) if n > 0 => return Ok(()),
            Ok(_) | Err(Errno::EINTR) => {}
            Err(e) => return Err(NotReady::Failed(e.into())),
        }
        if crate::signals::waits_give_up() {
            return Err(NotReady::Interrupted);
        }
        if peer.exited() {
            return Err(NotReady::Exited);
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(NotReady::TimedOut);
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

/// Wait until `fd` (the write end of a pipe the process `reader` reads) takes more bytes,
/// or its reader is gone (the write then fails with `BrokenPipe`), checking every
/// [`LIVENESS_POLL`] that `reader` is still alive (`BrokenPipe` when not) and that
/// `deadline` has not passed (`TimedOut`).
pub fn wait_writable<L: Liveness + ?Sized>(
    fd: BorrowedFd<'_>,
    reader: &mut L,
    deadline: Option<Instant>,
) -> io::Result<()> {
    wait_ready(fd, PollFlags::POLLOUT, reader, deadline).map_err(|why| match why {
        NotReady::Failed(e) => e,
        NotReady::Interrupted => io::Error::other(INTERRUPTED),
        NotReady::Exited => io::Error::new(
            io::ErrorKind::BrokenPipe,
            "the process exited while its input was being written",
        ),
        NotReady::TimedOut => io::Error::new(
            io::ErrorKind::TimedOut,
            "the process took no input before the deadline",
        ),
    })
}

/// Make the writes (and reads) of `fd` non-blocking or blocking. Only this end of a pipe
/// changes: the process holds its own end.
pub fn set_nonblocking(fd: BorrowedFd<'_>, nonblocking: bool) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    let raw = fd.as_raw_fd();
    let flags = OFlag::from_bits_truncate(fcntl(raw, FcntlArg::F_GETFL)?);
    let flags = if nonblocking {
        flags | OFlag::O_NONBLOCK
    } else {
        flags & !OFlag::O_NONBLOCK
    };
    fcntl(raw, FcntlArg::F_SETFL(flags))?;
    Ok(())
}

/// `Write` into a channel read by a supervised process (its stdin, or a FIFO it reads),
/// opened non-blocking ([`set_nonblocking`]): a write the pipe cannot take at once waits in
/// [`wait_writable`], so it fails instead of hanging when the process has exited
/// (`BrokenPipe`) or the deadline has passed (`TimedOut`). On a blocking file it is a plain
/// write.
pub struct ChannelWriter<'a, C: Liveness + ?Sized = ChildProcess, F: Write + AsFd = File> {
    pub file: &'a mut F,
    pub child: &'a mut C,
    pub deadline: Option<Instant>,
}

impl<C: Liveness + ?Sized, F: Write + AsFd> Write for ChannelWriter<'_, C, F> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        loop {
            match self.file.write(buf) {
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    wait_writable(self.file.as_fd(), self.child, self.deadline)?;
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                other => return other,
            }
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}
