//! FIFOs between the driver and an engine: creating them and opening either end without
//! hanging on a peer that never comes.

use std::fs::{File, OpenOptions};
use std::io;
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::fcntl::{fcntl, FcntlArg, OFlag};

use super::channel::Liveness;
use crate::backends::BackendError;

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
