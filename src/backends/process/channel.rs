//! Waiting for a frame on a channel fed by a supervised process (its stdout, or a FIFO it
//! writes): [`wait_readable`], the one place that polls a channel and checks the writer's
//! liveness, and [`ChannelReader`] on top of it.

use std::fs::File;
use std::io::{self, Read};
use std::os::fd::{AsFd, BorrowedFd};
use std::time::{Duration, Instant};

use nix::errno::Errno;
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
