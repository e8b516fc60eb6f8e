//! Deadlines of the waits for a child ([`ReplyClock`]) and the state of a process that
//! missed one ([`process_state`]).
//!
//! Every wait of the driver for a child (the bytes of a reply, or a request the child has
//! to take from its pipe) has a deadline. For a reply to a request it is
//! `max(floor, STALL_FACTOR × slowest × work)`: `floor` is the case's `run.stall_timeout`,
//! `slowest` the longest reply time measured so far for this child per unit of `work` (a
//! request of the YADE worker advancing 100 DEM steps is 100 units; a fluid step, a zero-step
//! exchange or any other request is one), `work` that of the request awaited. A reply time
//! is measured from the start of the request's write to the completion of each read of its
//! reply (a reply read in several parts counts up to its last part), so it includes the
//! pipe transfer and the driver's decoding between the parts: a little more than the
//! child's compute time, which errs on the long side. Start-up waits (module imports, mesh
//! reading) are not measured and have their own deadline, `max(floor, start-up limit)`.

use std::time::{Duration, Instant};

/// Default of `run.stall_timeout`, the floor of every deadline [s].
pub const DEFAULT_STALL_TIMEOUT: Duration =
    Duration::from_secs(crate::case::coupled::DEFAULT_STALL_TIMEOUT_S);

/// Factor between the deadline of a reply and the slowest reply (per unit of work) so far.
/// A step may legitimately take longer than every earlier one (a burst of contacts in the
/// DEM, a pressure solve needing many more iterations, a time folder being written, a
/// machine busy with other jobs); 50× leaves that headroom while a stalled child is still
/// noticed within a minute or so, and the floor covers the cases without a measurement
/// (the first steps, whose caches are cold).
pub const STALL_FACTOR: u32 = 50;

/// What the driver waits for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wait {
    /// The child to take a request from its input pipe (a full pipe).
    Send,
    /// A reply to the last request.
    Reply,
    /// A frame during start-up, allowed this long (at least the floor); not measured.
    Startup(Duration),
}

/// A wait under way or last begun.
#[derive(Debug, Clone, Copy)]
struct Pending {
    what: Wait,
    started: Instant,
    limit: Duration,
    /// Work of the request it belongs to (1 for start-up).
    work: u64,
}

/// Deadlines of one child's waits from its measured reply times (module documentation).
#[derive(Debug, Clone)]
pub(super) struct ReplyClock {
    floor: Duration,
    /// Slowest reply so far per unit of work.
    slowest: Duration,
    /// Start of the last request's write and its work (at least 1).
    request: Option<(Instant, u64)>,
    wait: Option<Pending>,
}

impl ReplyClock {
    pub(super) fn new(floor: Duration) -> Self {
        ReplyClock {
            floor,
            slowest: Duration::ZERO,
            request: None,
            wait: None,
        }
    }

    pub(super) fn floor(&self) -> Duration {
        self.floor
    }

    pub(super) fn set_floor(&mut self, floor: Duration) {
        self.floor = floor;
    }

    /// The slowest reply per unit of work measured so far.
    pub(super) fn slowest(&self) -> Duration {
        self.slowest
    }

    /// A request of `work` units is being sent now.
    pub(super) fn request_sent(&mut self, work: u64) {
        self.request = Some((Instant::now(), work.max(1)));
    }

    /// How long a wait for `what` may take.
    pub(super) fn limit(&self, what: Wait) -> Duration {
        match what {
            Wait::Startup(t) => self.floor.max(t),
            Wait::Send | Wait::Reply => {
                let work = self.request.map_or(1, |r| r.1);
                let scaled = self.slowest.as_secs_f64() * f64::from(STALL_FACTOR) * work as f64;
                let scaled = Duration::try_from_secs_f64(scaled).unwrap_or(Duration::MAX);
                self.floor.max(scaled)
            }
        }
    }

    /// Begin a wait for `what` now; its deadline (`None`: too far to represent).
    pub(super) fn begin(&mut self, what: Wait) -> Option<Instant> {
        let started = Instant::now();
        let limit = self.limit(what);
        let work = match what {
            Wait::Startup(_) => 1,
            _ => self.request.map_or(1, |r| r.1),
        };
        self.wait = Some(Pending {
            what,
            started,
            limit,
            work,
        });
        started.checked_add(limit)
    }

    /// A read of the reply to the last request completed: its time so far counts.
    pub(super) fn reply_read(&mut self) {
        if let Some((sent, work)) = self.request {
            let per_work = sent.elapsed() / u32::try_from(work).unwrap_or(u32::MAX);
            self.slowest = self.slowest.max(per_work);
        }
    }

    /// "sent nothing for 3.0 s (deadline: max(run.stall_timeout = 3 s, 50 × the slowest
    /// step so far 0.0021 s))": what the wait begun last saw, and its deadline.
    pub(super) fn describe_stall(&self) -> String {
        let Some(w) = self.wait else {
            return "stopped answering".into();
        };
        let waited = secs(w.started.elapsed());
        let floor = format!("run.stall_timeout = {} s", self.floor.as_secs_f64());
        let deadline = match w.what {
            Wait::Startup(t) => format!("max({floor}, {} s for start-up)", t.as_secs_f64()),
            Wait::Send | Wait::Reply => {
                let work = if w.work > 1 {
                    format!(" × {} steps of this request", w.work)
                } else {
                    String::new()
                };
                format!(
                    "max({floor}, {STALL_FACTOR} × the slowest step so far {} s{work}) = {} s",
                    secs(self.slowest),
                    secs(w.limit)
                )
            }
        };
        let what = match w.what {
            Wait::Send => "took nothing of its input",
            Wait::Reply | Wait::Startup(_) => "sent nothing",
        };
        format!("{what} for {waited} s (deadline: {deadline})")
    }
}

/// Seconds with three significant digits ("3.00", "0.0123", "120").
fn secs(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s == 0.0 || !s.is_finite() {
        return format!("{s}");
    }
    let decimals = (2 - s.log10().floor() as i32).clamp(0, 9) as usize;
    format!("{s:.decimals$}")
}

/// The scheduling state of a process, from the state letter of `/proc/PID/stat`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProcState {
    /// `R`: running or runnable (a busy loop).
    Running,
    /// `S`: sleeping, waiting for an event (blocked on a pipe, a lock, a timer).
    Sleeping,
    /// `D`: in an uninterruptible wait, usually disk I/O.
    Disk,
    /// `T` or `t`: stopped by a signal (SIGSTOP, SIGTSTP) or by a debugger.
    Stopped,
    /// `Z`: exited, not yet reaped.
    Zombie,
    /// `X`, `I` or another letter: given as read.
    Other(char),
    /// No such process (or /proc is not readable).
    Gone,
}

impl ProcState {
    /// The state from its letter.
    pub fn from_letter(c: char) -> ProcState {
        match c {
            'R' => ProcState::Running,
            'S' => ProcState::Sleeping,
            'D' => ProcState::Disk,
            'T' | 't' => ProcState::Stopped,
            'Z' => ProcState::Zombie,
            c => ProcState::Other(c),
        }
    }
}

impl std::fmt::Display for ProcState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProcState::Running => f.write_str("running"),
            ProcState::Sleeping => f.write_str("sleeping"),
            ProcState::Disk => f.write_str("disk wait"),
            ProcState::Stopped => f.write_str("stopped"),
            ProcState::Zombie => f.write_str("zombie"),
            ProcState::Other(c) => write!(f, "{c}"),
            ProcState::Gone => f.write_str("gone"),
        }
    }
}

/// The state of process `pid` (of its main thread) from `/proc/PID/stat`.
pub fn process_state(pid: u32) -> ProcState {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => parse_stat_state(&stat).unwrap_or(ProcState::Gone),
        Err(_) => ProcState::Gone,
    }
}

/// The state field of a `/proc/PID/stat` line: `pid (comm) S ...`, where `comm` may
/// contain spaces and parentheses, so the field follows the last `)`.
fn parse_stat_state(stat: &str) -> Option<ProcState> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let letter = rest.split_whitespace().next()?.chars().next()?;
    Some(ProcState::from_letter(letter))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::{Command, Stdio};

    #[test]
    fn deadline_is_the_floor_or_fifty_times_the_slowest_step_per_unit_of_work() {
        let mut c = ReplyClock::new(Duration::from_secs(3));
        assert_eq!(c.limit(Wait::Reply), Duration::from_secs(3));
        assert_eq!(
            c.limit(Wait::Startup(Duration::from_secs(120))),
            Duration::from_secs(120)
        );
        c.slowest = Duration::from_millis(100);
        c.request = Some((Instant::now(), 1));
        assert_eq!(c.limit(Wait::Reply), Duration::from_secs(5));
        c.request_sent(10);
        assert_eq!(c.limit(Wait::Send), Duration::from_secs(50));
        // A measured reply counts per unit of work; slower ones only raise it.
        c.slowest = Duration::ZERO;
        c.request_sent(4);
        std::thread::sleep(Duration::from_millis(40));
        c.reply_read();
        assert!(
            c.slowest() >= Duration::from_millis(10),
            "{:?}",
            c.slowest()
        );
        assert!(c.slowest() < Duration::from_millis(40), "{:?}", c.slowest());
        let before = c.slowest();
        c.request_sent(1000);
        c.reply_read();
        assert_eq!(c.slowest(), before);
        // Start-up is never below the floor.
        c.set_floor(Duration::from_secs(500));
        assert_eq!(
            c.limit(Wait::Startup(Duration::from_secs(120))),
            Duration::from_secs(500)
        );
        // An unrepresentable deadline means none.
        c.set_floor(Duration::MAX);
        assert_eq!(c.begin(Wait::Reply), None);
    }

    #[test]
    fn stall_description_names_the_floor_the_factor_and_the_slowest_step() {
        let mut c = ReplyClock::new(Duration::from_secs(3));
        assert_eq!(c.describe_stall(), "stopped answering");
        c.slowest = Duration::from_micros(2100);
        c.request_sent(1);
        c.begin(Wait::Reply);
        let d = c.describe_stall();
        assert!(d.starts_with("sent nothing for 0.0"), "{d}");
        assert!(
            d.ends_with(
                "(deadline: max(run.stall_timeout = 3 s, 50 × the slowest step so far \
                 0.00210 s) = 3.00 s)"
            ),
            "{d}"
        );
        c.request_sent(100);
        c.begin(Wait::Send);
        let d = c.describe_stall();
        assert!(d.starts_with("took nothing of its input for "), "{d}");
        assert!(d.contains("× 100 steps of this request) = 10.5 s)"), "{d}");
        c.begin(Wait::Startup(Duration::from_secs(120)));
        let d = c.describe_stall();
        assert!(
            d.ends_with("(deadline: max(run.stall_timeout = 3 s, 120 s for start-up))"),
            "{d}"
        );
        assert_eq!(secs(Duration::from_secs(120)), "120");
        assert_eq!(secs(Duration::from_millis(12_345)), "12.3");
    }

    #[test]
    fn proc_state_reads_running_sleeping_stopped_and_zombie() {
        assert_eq!(
            parse_stat_state("42 (a (weird) name) T 1 42 42 0 -1"),
            Some(ProcState::Stopped)
        );
        assert_eq!(parse_stat_state("garbage"), None);
        let mut child = Command::new("sleep")
            .arg("100")
            .stdin(Stdio::null())
            .spawn()
            .unwrap();
        let pid = child.id();
        let wait_for = |want: ProcState| {
            let t0 = Instant::now();
            while process_state(pid) != want {
                assert!(
                    t0.elapsed() < Duration::from_secs(5),
                    "state {} instead of {want}",
                    process_state(pid)
                );
                std::thread::sleep(Duration::from_millis(5));
            }
        };
        wait_for(ProcState::Sleeping);
        let target = nix::unistd::Pid::from_raw(pid as i32);
        nix::sys::signal::kill(target, nix::sys::signal::Signal::SIGSTOP).unwrap();
        wait_for(ProcState::Stopped);
        assert_eq!(ProcState::Stopped.to_string(), "stopped");
        nix::sys::signal::kill(target, nix::sys::signal::Signal::SIGKILL).unwrap();
        wait_for(ProcState::Zombie);
        child.wait().unwrap();
        assert_eq!(process_state(pid), ProcState::Gone);
    }
}
