//! Spin waits: polling a channel without blocking for a bounded time before a reader blocks,
//! and stepping back when the core is contended (see `backends::placement` for when this pays).

use std::os::fd::BorrowedFd;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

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
pub(super) fn spin_until_readable(fd: BorrowedFd<'_>, until: Instant) -> bool {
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
