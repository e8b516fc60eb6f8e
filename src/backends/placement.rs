//! How the lock-step engines wait for one another and where they run: the `run.lock_step`
//! and `run.spin_wait` keys, resolved into a [`Schedule`], and the CPU [`Placement`] of the
//! orchestrator thread and its external engine processes.
//!
//! The coupled loop is strictly sequential: the orchestrator bins the particles, the fluid
//! engine steps, the DEM engine advances; one of them is busy at a time and the others wait
//! on a pipe for their next frame. How they wait decides what a hand-over costs. Measured on
//! the 2-core machine of this project (a 1-byte pipe round trip between two processes that
//! each compute 100 µs per turn): a process woken on an idle core costs ~43 µs per hand-over,
//! on the core the writer just left ~2 µs, and a process that polls its pipe on its own core
//! ~1 µs. A process that sleeps between its turns also restarts cold (caches, predictors):
//! in the coupled seepage column porousIcoFoam needs ~0.27 ms of CPU per step when it
//! alternates with YADE and ~0.18 ms running alone.
//!
//! * [`LockStep::Spin`] (default): each external engine on its own core, and every waiter
//!   polls its pipe for the next frame, yielding the core between polls, for up to
//!   `run.spin_wait` before it blocks ([`Plan`]). Two pollers never share a core: with two
//!   CPUs and two external engines the orchestrator shares the fluid engine's core, and the
//!   fluid engine blocks there (the orchestrator wakes it on the core it is leaving, which
//!   is cheap, and the orchestrator's polling loop leaves its caches warm). Engines stay hot; a hand-over costs about a
//!   microsecond. It keeps the cores busy while the run lasts, like MPI's busy-polling, but
//!   never competes with other work for long: a yield that keeps a poller off the CPU for
//!   more than 1 ms means another process wants the core, and after three such yields
//!   within 0.1 s that process's pollers block for the next second (`process::SPIN_BACKOFF`; the
//!   worker and the solver do the same). With
//!   fewer than two usable cores it falls back to [`LockStep::OneCore`].
//! * [`LockStep::OneCore`]: the orchestrator and its engines on one core, blocking waits: a
//!   hand-over is a direct switch to the woken process; polite to other jobs.
//! * [`LockStep::Free`]: blocking waits wherever the operating system schedules the
//!   processes; choose it for engines that compute in parallel themselves (YADE with
//!   several OpenMP threads, MPI OpenFOAM).
//!
//! Placement never changes results, and a refusal by the operating system only leaves the
//! processes unplaced. To add a policy, add a variant, its arm in [`Schedule::resolve`]
//! and in [`Placement::place`].

use std::path::Path;
use std::time::Duration;

use nix::sched::{sched_getaffinity, sched_getcpu, sched_setaffinity, CpuSet};
use nix::unistd::Pid;
use serde::Serialize;

pub use crate::case::coupled::{LockStep, DEFAULT_SPIN_WAIT};

/// The waiting policy of one run, resolved once before any engine starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Schedule {
    pub lock_step: LockStep,
    /// How long a waiter polls before it blocks (zero unless [`LockStep::Spin`]).
    pub spin_wait: Duration,
}

impl Schedule {
    /// Blocking waits, no placement (runs without a lock-step loop).
    pub const NONE: Schedule = Schedule {
        lock_step: LockStep::Free,
        spin_wait: Duration::ZERO,
    };

    /// The schedule of `lock_step` and `spin_wait` [s] on the CPUs the calling thread may
    /// use: [`LockStep::Spin`] needs two of them, else it becomes [`LockStep::OneCore`].
    pub fn resolve(lock_step: LockStep, spin_wait: f64) -> Schedule {
        let lock_step = match lock_step {
            LockStep::Spin if allowed_cpus().len() < 2 => LockStep::OneCore,
            other => other,
        };
        let spin_wait = match lock_step {
            LockStep::Spin => Duration::from_secs_f64(spin_wait.max(0.0)),
            _ => Duration::ZERO,
        };
        Schedule {
            lock_step,
            spin_wait,
        }
    }
}

/// Who polls in one run, and for how long before blocking (zero: blocks at once).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Plan {
    /// The DEM engine's process, for its next command.
    pub dem: Duration,
    /// The fluid engine's process, for its next frame.
    pub cfd: Duration,
    /// The orchestrator, for the engines' replies.
    pub driver: Duration,
}

impl Schedule {
    /// The waiting policy of a run's `[run]` section on this machine (resolve it before any
    /// engine starts: the orchestrator's placement narrows the CPUs its thread may use).
    pub fn of_run(run: &crate::case::coupled::RunSection) -> Schedule {
        Schedule::resolve(run.lock_step, run.spin_wait)
    }

    /// The [`Plan`] of a run whose DEM / fluid engine is an external process (or not). Make
    /// it before any engine starts, like [`Schedule::resolve`]. The cores follow the same
    /// rule in [`Placement::place`].
    pub fn plan(&self, dem_external: bool, cfd_external: bool) -> Plan {
        let s = self.spin_wait;
        if s.is_zero() || !(dem_external || cfd_external) {
            return Plan::default();
        }
        // With two CPUs the orchestrator shares the fluid engine's core (see `place`).
        let cfd_shares =
            dem_external && cfd_external && orchestrator_beside_cfd(allowed_cpus().len());
        let on = |b: bool| if b { s } else { Duration::ZERO };
        Plan {
            dem: on(dem_external),
            cfd: on(cfd_external && !cfd_shares),
            driver: s,
        }
    }
}

/// CPUs the orchestrator thread and its engines were put on; dropping it gives the thread
/// its previous CPU set back (the engines end with the run).
#[derive(Debug)]
pub struct Placement {
    saved: CpuSet,
    /// Core of the DEM engine's processes.
    pub dem_cpu: usize,
    /// Core of the fluid engine's processes.
    pub cfd_cpu: usize,
    /// Core of the orchestrator thread.
    pub orchestrator_cpu: usize,
}

impl Placement {
    /// Place the calling thread and the engine processes `dem` and `cfd` (process ids; empty
    /// for an in-process engine) per `schedule`. `None` when nothing is placed: no external
    /// process, [`LockStep::Free`], or the operating system refused.
    pub fn place(schedule: &Schedule, dem: &[u32], cfd: &[u32]) -> Option<Placement> {
        if dem.is_empty() && cfd.is_empty() {
            return None;
        }
        let saved = sched_getaffinity(Pid::from_raw(0)).ok()?;
        // Start from the core the orchestrator runs on, so that concurrent runs spread out.
        let mut cpus = set_members(&saved);
        let here = sched_getcpu().ok()?;
        if let Some(k) = cpus.iter().position(|&c| c == here) {
            cpus.rotate_left(k);
        }
        let cpu = |k: usize| cpus[k.min(cpus.len() - 1)];
        let (dem_cpu, cfd_cpu, orchestrator_cpu) = match schedule.lock_step {
            LockStep::Free => return None,
            LockStep::OneCore => (cpu(0), cpu(0), cpu(0)),
            // Engines on cores of their own; the orchestrator, which computes little, on a
            // third core if there is one, else beside the fluid engine (with an in-process
            // engine: on the core the external one does not use).
            LockStep::Spin => match (dem.is_empty(), cfd.is_empty()) {
                (false, false) if orchestrator_beside_cfd(cpus.len()) => (cpu(0), cpu(1), cpu(1)),
                (false, false) => (cpu(0), cpu(1), cpu(2)),
                (true, false) => (cpu(1), cpu(0), cpu(1)),
                _ => (cpu(0), cpu(1), cpu(1)),
            },
        };
        sched_setaffinity(Pid::from_raw(0), &single(orchestrator_cpu)?).ok()?;
        let placed = Placement {
            saved,
            dem_cpu,
            cfd_cpu,
            orchestrator_cpu,
        };
        dem.iter().for_each(|&p| placed.add_dem(p));
        cfd.iter().for_each(|&p| placed.add_cfd(p));
        Some(placed)
    }

    /// Put a DEM engine process started after [`Placement::place`] on its core.
    pub fn add_dem(&self, pid: u32) {
        confine(pid, self.dem_cpu);
    }

    /// Put a fluid engine process started after [`Placement::place`] (a later stage's
    /// solver) on its core.
    pub fn add_cfd(&self, pid: u32) {
        confine(pid, self.cfd_cpu);
    }
}

impl Drop for Placement {
    fn drop(&mut self) {
        let _ = sched_setaffinity(Pid::from_raw(0), &self.saved);
    }
}

/// With two external engines and fewer than three CPUs the orchestrator shares the fluid
/// engine's core (which then blocks instead of polling: [`Schedule::plan`]).
fn orchestrator_beside_cfd(cpus: usize) -> bool {
    cpus < 3
}

fn single(cpu: usize) -> Option<CpuSet> {
    let mut set = CpuSet::new();
    set.set(cpu).ok()?;
    Some(set)
}

fn set_members(set: &CpuSet) -> Vec<usize> {
    (0..CpuSet::count())
        .filter(|&c| set.is_set(c).unwrap_or(false))
        .collect()
}

/// CPUs the calling thread may run on.
pub fn allowed_cpus() -> Vec<usize> {
    cpus_of(0)
}

/// Every thread of process `pid` onto `cpu` (threads it starts later inherit it). A process
/// that has already exited is skipped: its supervisor reports its failure.
fn confine(pid: u32, cpu: usize) {
    let Some(set) = single(cpu) else { return };
    for tid in threads_of(pid) {
        let _ = sched_setaffinity(Pid::from_raw(tid as i32), &set);
    }
}

/// Thread ids of process `pid` (just `pid` when /proc cannot be read).
fn threads_of(pid: u32) -> Vec<u32> {
    let dir = Path::new("/proc").join(pid.to_string()).join("task");
    let mut tids: Vec<u32> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    if tids.is_empty() {
        tids.push(pid);
    }
    tids
}

/// The CPUs thread or process `tid` may run on (0: the calling thread).
pub fn cpus_of(tid: u32) -> Vec<usize> {
    sched_getaffinity(Pid::from_raw(tid as i32))
        .map(|s| set_members(&s))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::{Child, Command};

    fn sleeper() -> Child {
        Command::new("sleep").arg("5").spawn().unwrap()
    }

    /// Runs `f` on a fresh thread, so the test harness's thread keeps its CPU set.
    fn on_thread(f: impl FnOnce() + Send + 'static) {
        std::thread::spawn(f).join().unwrap();
    }

    #[test]
    fn one_core_confines_thread_and_engines_and_restores_the_thread() {
        on_thread(|| {
            let before = cpus_of(0);
            let (mut a, mut b) = (sleeper(), sleeper());
            let s = Schedule::resolve(LockStep::OneCore, 1.0);
            assert_eq!(s.spin_wait, Duration::ZERO, "blocking waits");
            let p = Placement::place(&s, &[a.id()], &[b.id()]).expect("placement on Linux");
            let c = p.orchestrator_cpu;
            assert_eq!((p.dem_cpu, p.cfd_cpu), (c, c));
            assert_eq!(cpus_of(0), vec![c]);
            assert_eq!(cpus_of(a.id()), vec![c]);
            assert_eq!(cpus_of(b.id()), vec![c]);
            drop(p);
            assert_eq!(cpus_of(0), before);
            for ch in [&mut a, &mut b] {
                let _ = ch.kill();
                let _ = ch.wait();
            }
        });
    }

    #[test]
    fn spin_gives_each_engine_its_own_core_when_there_are_two() {
        on_thread(|| {
            let s = Schedule::resolve(LockStep::Spin, 2e-3);
            if allowed_cpus().len() < 2 {
                assert_eq!(s.lock_step, LockStep::OneCore);
                assert_eq!(s.spin_wait, Duration::ZERO);
                return;
            }
            assert_eq!(s.spin_wait, Duration::from_millis(2));
            // Who polls: never two pollers on one core.
            let spin = Duration::from_millis(2);
            let plan = s.plan(true, true);
            assert_eq!((plan.dem, plan.driver), (spin, spin));
            let shared = allowed_cpus().len() < 3;
            assert_eq!(plan.cfd, if shared { Duration::ZERO } else { spin });
            assert_eq!(s.plan(false, true).cfd, spin);
            assert_eq!(s.plan(true, false).dem, spin);
            assert_eq!(s.plan(false, false), Plan::default());
            let (mut a, mut b, mut c) = (sleeper(), sleeper(), sleeper());
            let p = Placement::place(&s, &[a.id()], &[b.id()]).unwrap();
            assert_ne!(p.dem_cpu, p.cfd_cpu);
            assert_eq!(cpus_of(a.id()), vec![p.dem_cpu]);
            assert_eq!(cpus_of(b.id()), vec![p.cfd_cpu]);
            assert_eq!(cpus_of(0), vec![p.orchestrator_cpu]);
            // A later stage's solver joins the fluid engine's core.
            p.add_cfd(c.id());
            assert_eq!(cpus_of(c.id()), vec![p.cfd_cpu]);
            drop(p);
            for ch in [&mut a, &mut b, &mut c] {
                let _ = ch.kill();
                let _ = ch.wait();
            }
        });
    }

    #[test]
    fn free_or_no_process_places_nothing() {
        let spin = Schedule::resolve(LockStep::Spin, 1e-3);
        assert!(Placement::place(&spin, &[], &[]).is_none());
        let free = Schedule::resolve(LockStep::Free, 1e-3);
        assert_eq!(free.spin_wait, Duration::ZERO);
        assert_eq!(free.plan(true, true), Plan::default());
        assert!(Placement::place(&free, &[std::process::id()], &[]).is_none());
    }
}
