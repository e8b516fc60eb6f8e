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
//! while a frame is awaited) becomes `BackendError::ChildFailed` naming the program, its
//! exit status or signal, and its last output lines. Every wait for a child has a
//! deadline, `max(run.stall_timeout, STALL_FACTOR × its slowest reply so far)` (per unit
//! of work; start-up frames get a start-up limit instead; `stall.rs`): a child that misses
//! it (stopped by SIGSTOP, caught in a loop, deadlocked) is reported by
//! [`ChildProcess::stalled`] with the time waited, the deadline, its state from
//! `/proc/PID/stat` (`stopped`, `running`, ...) and its last lines, and its process group
//! is killed. To supervise a new kind of engine,
//! build its `Command` and call [`ChildProcess::spawn`] with the [`SpawnOptions`] it needs;
//! nothing here is specific to one engine. Every wait for a frame goes through
//! [`wait_readable`], the one place that polls a channel and checks the writer's liveness.
//!
//! Files: `child.rs` (the child process), `log_ring.rs` (its last log lines), `channel.rs`
//! (waiting for a frame, or for a full pipe to take a request), `stall.rs` (the deadlines
//! of those waits, and the state of a process), `spin.rs` (polling before blocking),
//! `fifo.rs` (FIFOs) and `programs.rs` (finding the external programs).

mod channel;
mod child;
mod fifo;
mod log_ring;
mod programs;
mod spin;
mod stall;

pub use channel::{
    set_nonblocking, wait_readable, wait_writable, ChannelReader, ChannelWriter, Liveness,
    NotReadable,
};
pub use child::{describe_status, ChildProcess, SpawnOptions, StdoutUse, DEFAULT_RING_LINES};
pub use fifo::{make_fifo, open_fifo_reader, open_fifo_writer};
pub use programs::{find_program, require_executable, INSTALL_HINT};
pub use spin::{SPIN_BACKOFF, SPIN_STRIKES, SPIN_STRIKE_WINDOW, YIELD_CONTENDED};
pub use stall::{process_state, ProcState, Wait, DEFAULT_STALL_TIMEOUT, STALL_FACTOR};
