//! Seeded, reproducible fault injection into the engine processes of a coupled run.
//!
//! Every trial starts `yadefoam run upward_seepage --set run.stall_timeout=2` (a
//! 100-sphere column, settled loosely: ~2,100 steps, a second or two) as a child of this test
//! with one engine combination, waits until `settling.csv` of the run folder has a drawn
//! number of rows, and then injects one fault into one engine process (the victim), found
//! by PID among the children of `yadefoam` in /proc:
//!
//! | fault     | how                                                                      |
//! |-----------|--------------------------------------------------------------------------|
//! | `kill`    | SIGKILL                                                                  |
//! | `stall`   | SIGSTOP (the process stays alive but sends nothing)                      |
//! | `segv`    | SIGSEGV (a crash)                                                        |
//! | `term`    | SIGTERM (a crash)                                                        |
//! | `garbage` | the magic of the victim's next reply frame is replaced by `JUNK`         |
//! | `torn`    | the victim sends only the first half of its next reply frame and exits 0 |
//!
//! Corruption (`garbage`, `torn`) needs no change of src/: the trial points the documented
//! program variables at a small Python stand-in written by this test. For the YADE worker,
//! `$YADEFOAM_PYTHON` is [`YADE_SHIM`], which runs the real worker script inside itself
//! (same process, same PID) with `os.write` wrapped; for porousIcoFoam,
//! `$YADEFOAM_POROUS_ICO_FOAM` is [`FOAM_PROXY`], which starts the real solver on FIFOs of
//! its own and copies the frames between them and the driver's FIFOs. SIGUSR1 to the
//! stand-in arms `garbage`, SIGUSR2 arms `torn`; both act on the next STAT (YADE) or
//! OUTPUT (porousIcoFoam) frame. Kill and crash trials run the real programs directly.
//!
//! Trials: each (victim, fault) pair occurs [`ROUNDS`] times (2 victims × 6 faults × 2 =
//! 24 trials); a ChaCha8 stream seeded with [`DEFAULT_SEED`] (or `$YADEFOAM_FAULT_SEED`,
//! decimal or 0x-hex) draws for each the engine combination among those that run the
//! victim (`--dem yade --cfd native` or `--dem yade --cfd openfoam` for the YADE worker,
//! `--dem native --cfd openfoam` or `--dem yade --cfd openfoam` for porousIcoFoam, the
//! settling stage's solver), the moment ([`ROWS`] rows of `settling.csv`), and then the
//! order of the trials. The same seed gives the same trials; every failure message names
//! the seed and the trial, and `YADEFOAM_FAULT_SEED=<seed> YADEFOAM_FAULT_TRIAL=<k>` runs
//! trial k alone. (Only the row count at the fault may differ by a few rows between
//! replays: the test polls the file.)
//!
//! Checks of every trial:
//!
//! * `yadefoam` exits with a non-zero status within the limit of the fault
//!   ([`EXIT_LIMIT_CRASH`], [`EXIT_LIMIT_STALL`], [`EXIT_LIMIT_CORRUPT`]; a stall not
//!   before the floor [`FLOOR_S`]);
//! * its `error:` line on stderr names the victim's program and the cause (the signal;
//!   "sent nothing for … its state is `stopped` — killed"; "protocol error"; "exited with
//!   status 0" after a torn frame), and so does the `error` of `summary.json`, whose
//!   `status` is `"failed"`;
//! * the victim PID is gone, and no descendant of the test remains (the test is a child
//!   subreaper, so an orphan would be re-parented to it; the one allowance: the real solver
//!   below the proxy of a corruption trial, killed with the proxy's process group, may be
//!   re-parented to the test as a dying zombie and is reaped, as init would);
//! * every CSV file of the run folder ends with a complete row, every row has the header's
//!   field count and finite numbers, times increase where the first column is `t`; the
//!   complete rows of `settling.csv` read at the moment of the fault are unchanged at the
//!   end (no row before the fault lost or rewritten).
//!
//! Resume: a trial on the native DEM (`--dem native --cfd openfoam`; in the first round
//! every fault of porousIcoFoam is drawn there, at [`RESUME_ROWS`] rows or later)
//! checkpoints every 50 fluid steps ([`CADENCE`]); after the checks above `yadefoam resume` continues it from
//! its last checkpoint with the real solver, and the completed run must hold byte for byte
//! the CSV files and results of a clean run of the same command (run once, without
//! faults). A fault before the first checkpoint (fewer than [`RESUME_ROWS`] rows) leaves
//! none, and `resume` must refuse with that reason. Trials on YADE do not checkpoint:
//! each would need a clean YADE run to reach, and tests/checkpoint_resume.rs resumes YADE
//! runs (SIGINT and SIGKILL) already.
//!
//! Not covered: corrupting the driver's frames to the engines (the engines' own checks,
//! not the harness's supervision).
//!
//! The trials run one after another in one test (the descendant checks must not see
//! another trial's processes, and the 2-core machine must not be oversubscribed); a summary
//! table with the time of every trial and kind is printed at the end.
//!
//! Needs YADE and OpenFOAM (scripts/install-externals.sh); with CI=true they must be there,
//! otherwise the test prints SKIPPED and returns.

mod common;
mod orchestrator_common;

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::ops::RangeInclusive;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use orchestrator_common::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of the trial plan when `$YADEFOAM_FAULT_SEED` is not set.
const DEFAULT_SEED: u64 = 0x00FA_0175_EED5;
/// Environment variable overriding [`DEFAULT_SEED`] (decimal or 0x-hex).
const SEED_VAR: &str = "YADEFOAM_FAULT_SEED";
/// Environment variable selecting one trial (its number, from 1) to replay alone.
const TRIAL_VAR: &str = "YADEFOAM_FAULT_TRIAL";
/// Each (victim, fault) pair occurs this often: 2 × 6 × 2 = 24 trials (under a minute on
/// an idle 2-core machine, plus the resumed runs, so that a loaded CI runner stays within
/// ~3 min).
const ROUNDS: usize = 2;
/// Checkpoint cadence of the trials on the native DEM (`--checkpoint-every`): every 50
/// fluid steps, so that a fault after [`RESUME_ROWS`] settling rows has a checkpoint
/// before it.
const CADENCE: &str = "0.0005s-sim";
/// A trial on the native DEM faulted after this many settling rows is resumed from its
/// last checkpoint; one faulted earlier must be refused ("no checkpoint").
const RESUME_ROWS: usize = 60;
/// Loading-stage length of every trial [s] (the faults fall in settling; the resumed runs
/// go to the end).
const LOADING: &str = "run.duration=0.01";
/// Settling criteria of every trial: R < 1e-2 and the fluid force below half the buoyant
/// weight end the settling stage after ~2,100 steps (the case's own criteria take ~13,500:
/// the resumed runs and the clean run go through all of it).
const SETTLE_R: &str = "settle.tolerance=1e-2";
const SETTLE_FLUID: &str = "settle.fluid_force_tolerance=0.5";
/// Rows of `settling.csv` before the fault (the settling stage writes several hundred).
const ROWS: RangeInclusive<usize> = 5..=150;
/// `run.stall_timeout` of the runs [s]: the floor of every deadline.
const FLOOR_S: u64 = 2;
/// Time allowed from the start of `yadefoam` to the drawn number of settling rows
/// (measured: 0.15–2.3 s; up to ~3.5 s for YADE with OpenFOAM on a busy machine).
const START_TIMEOUT: Duration = Duration::from_secs(120);
/// From a kill or crash (SIGKILL, SIGSEGV, SIGTERM) to the exit of `yadefoam`: the
/// acceptance limit of the issue (tests/orchestrator_kill.rs). Measured: at most ~0.1 s
/// (the liveness poll is 0.2 s; the other engine gets an END frame and exits at once).
const EXIT_LIMIT_CRASH: Duration = Duration::from_secs(5);
/// From the SIGSTOP to the exit of `yadefoam`, the outer bound: the deadline is
/// max(floor 2 s, 50 × the slowest step so far). Measured, the slowest settling step is
/// ~6 ms (50× = 0.3 s), so the floor governs and `yadefoam` exits 2.0–2.1 s after the
/// SIGSTOP; but YADE's first step can take ~70 ms (tests/child_stall.rs) and a loaded CI
/// runner's steps 150 ms, 7.5 s. Plus [`STALL_SHUTDOWN`]: 10 s, rounded up to 12 s.
/// Within it, the exit must also come within the deadline the message reports plus
/// [`STALL_SHUTDOWN`].
const EXIT_LIMIT_STALL: Duration = Duration::from_secs(12);
/// From a missed deadline to the exit of `yadefoam`: the liveness poll (0.2 s), the kill,
/// the other engine's END frame (its grace is 2 s; it exits at once) and the run's
/// shutdown (measured: < 0.1 s).
const STALL_SHUTDOWN: Duration = Duration::from_millis(2500);
/// From arming a corruption to the exit of `yadefoam`: the next reply frame comes within
/// one step (well under 0.2 s), then as for a crash; the torn frame's child exits at once.
const EXIT_LIMIT_CORRUPT: Duration = Duration::from_secs(5);

/// The YADE interpreter stand-in for corruption trials (`$YADEFOAM_PYTHON`); `{PYTHON}` is
/// the real interpreter.
const YADE_SHIM: &str = r#"#!{PYTHON}
"""Fault-injection shim of tests/fault_injection.rs, used as $YADEFOAM_PYTHON: runs the
YADE worker script as this process's __main__ (YADE runs its commands there) with os.write
wrapped. SIGUSR1: the magic of the next STAT frame becomes b"JUNK". SIGUSR2: only the first
half of the next STAT frame is written, then the process exits with status 0. Any other use
is handed to the real interpreter."""
import os as _fi_os
import signal as _fi_signal
import sys as _fi_sys

_fi_real = _fi_os.environ["YADEFOAM_FAULT_REAL_PYTHON"]
if len(_fi_sys.argv) < 2 or not _fi_sys.argv[1].endswith("yade_worker.py"):
    _fi_os.execv(_fi_real, [_fi_real] + _fi_sys.argv[1:])

_fi_armed = []
_fi_signal.signal(_fi_signal.SIGUSR1, lambda *_: _fi_armed.append("garbage"))
_fi_signal.signal(_fi_signal.SIGUSR2, lambda *_: _fi_armed.append("torn"))
_fi_real_write = _fi_os.write


def _fi_note(msg):
    _fi_sys.stderr.write("fault-injection shim: %s\n" % msg)
    _fi_sys.stderr.flush()


def _fi_write(fd, data):
    if _fi_armed and bytes(data[:4]) == b"STAT":
        data = bytes(data)
        if _fi_armed.pop(0) == "garbage":
            _fi_note("STAT frame magic replaced by JUNK")
            data = b"JUNK" + data[4:]
        else:
            half = len(data) // 2
            _fi_note("writing %d of %d bytes of a STAT frame, then exiting 0" % (half, len(data)))
            _fi_real_write(fd, data[:half])
            _fi_os._exit(0)
    return _fi_real_write(fd, data)


_fi_os.write = _fi_write
_fi_sys.argv = _fi_sys.argv[1:]
__file__ = _fi_sys.argv[0]
with open(__file__) as _fi_fh:
    _fi_code = compile(_fi_fh.read(), __file__, "exec")
exec(_fi_code)
"#;

/// The porousIcoFoam stand-in for corruption trials (`$YADEFOAM_POROUS_ICO_FOAM`).
const FOAM_PROXY: &str = r#"#!{PYTHON}
"""Fault-injection proxy of tests/fault_injection.rs, used as $YADEFOAM_POROUS_ICO_FOAM:
starts the real solver (same arguments, same process group, same log) on FIFOs of its own,
<fifo dir>-proxied/, and copies the frames between them and the driver's FIFOs. SIGUSR1:
the magic of the next OUTPUT frame becomes b"JUNK". SIGUSR2: only the first half of the
next OUTPUT frame is forwarded, the solver is killed and the proxy exits with status 0.
Without -fifo the real solver is run in its place."""
import os
import signal
import struct
import subprocess
import sys
import threading

REAL = os.environ["YADEFOAM_FAULT_REAL_SOLVER"]
args = sys.argv[1:]
if "-fifo" not in args:
    os.execv(REAL, [REAL] + args)
at = args.index("-fifo") + 1
outer = args[at]
inner = outer.rstrip("/") + "-proxied"
os.mkdir(inner)
for name in ("input", "output"):
    os.mkfifo(os.path.join(inner, name))
args[at] = inner

armed = []
torn = []
signal.signal(signal.SIGUSR1, lambda *_: armed.append("garbage"))
signal.signal(signal.SIGUSR2, lambda *_: armed.append("torn"))
solver = subprocess.Popen([REAL] + args)


def note(msg):
    sys.stderr.write("fault-injection proxy: %s\n" % msg)
    sys.stderr.flush()


def read_upto(fd, n):
    out = bytearray()
    while len(out) < n:
        b = os.read(fd, n - len(out))
        if not b:
            break
        out += b
    return bytes(out)


def write_all(fd, data):
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def read_snapshot(fd):
    """The rest of a SNAP frame (FRAMES.md): time index, time, then U, p, phi and phi
    between ranks."""
    out = bytearray(read_upto(fd, 16))
    for comps in (3, 1, 1, 1):
        head = read_upto(fd, 8)
        out += head
        (k,) = struct.unpack("<Q", head)
        out += read_upto(fd, 8 * comps * k)
        head = read_upto(fd, 8)
        out += head
        (patches,) = struct.unpack("<Q", head)
        for _ in range(patches):
            head = read_upto(fd, 8)
            out += head
            (k,) = struct.unpack("<Q", head)
            out += read_upto(fd, 8 * comps * k)
    return bytes(out)


def to_solver():
    src = os.open(os.path.join(outer, "input"), os.O_RDONLY)
    dst = os.open(os.path.join(inner, "input"), os.O_WRONLY)
    while True:
        b = os.read(src, 1 << 16)
        if not b:
            break
        write_all(dst, b)
    os.close(dst)


def to_driver():
    dst = os.open(os.path.join(outer, "output"), os.O_WRONLY)
    src = os.open(os.path.join(inner, "output"), os.O_RDONLY)
    head = read_upto(src, 12)
    write_all(dst, head)
    if len(head) < 12:
        return
    (n,) = struct.unpack("<Q", head[4:12])
    mesh = read_upto(src, 32 * n)
    write_all(dst, mesh)
    if len(mesh) < 32 * n:
        return
    size = 44 + 56 * n
    while True:
        magic = read_upto(src, 4)
        if magic == b"SNAP":
            # The reply to a checkpoint's SAVE frame: forwarded whole, never corrupted.
            write_all(dst, magic + read_snapshot(src))
            continue
        frame = magic + read_upto(src, size - 4) if len(magic) == 4 else magic
        if len(frame) == size and armed:
            how = armed.pop(0)
            if how == "garbage":
                note("OUTPUT frame magic replaced by JUNK")
                frame = b"JUNK" + frame[4:]
            else:
                note("forwarding %d of %d bytes of an OUTPUT frame, then exiting 0" % (size // 2, size))
                write_all(dst, frame[: size // 2])
                torn.append(True)
                solver.kill()
                return
        write_all(dst, frame)
        if len(frame) < size:
            return


threading.Thread(target=to_solver, daemon=True).start()
forward = threading.Thread(target=to_driver, daemon=True)
forward.start()
rc = solver.wait()
if torn:
    os._exit(0)
forward.join(1.0)
if rc < 0:
    signal.signal(-rc, signal.SIG_DFL)
    os.kill(os.getpid(), -rc)
os._exit(rc)
"#;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Engines {
    YadeNative,
    NativeOpenfoam,
    YadeOpenfoam,
}

impl Engines {
    fn dem_cfd(self) -> (&'static str, &'static str) {
        match self {
            Engines::YadeNative => ("yade", "native"),
            Engines::NativeOpenfoam => ("native", "openfoam"),
            Engines::YadeOpenfoam => ("yade", "openfoam"),
        }
    }

    /// The combinations that run `victim`.
    fn running(victim: Victim) -> [Engines; 2] {
        match victim {
            Victim::YadeWorker => [Engines::YadeNative, Engines::YadeOpenfoam],
            Victim::PorousIcoFoam => [Engines::NativeOpenfoam, Engines::YadeOpenfoam],
        }
    }
}

impl fmt::Display for Engines {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let (dem, cfd) = self.dem_cfd();
        write!(f, "--dem {dem} --cfd {cfd}")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Fault {
    Kill,
    Stall,
    Segv,
    Term,
    Garbage,
    Torn,
}

const FAULTS: [Fault; 6] = [
    Fault::Kill,
    Fault::Stall,
    Fault::Segv,
    Fault::Term,
    Fault::Garbage,
    Fault::Torn,
];

impl Fault {
    fn signal(self) -> Signal {
        match self {
            Fault::Kill => Signal::SIGKILL,
            Fault::Stall => Signal::SIGSTOP,
            Fault::Segv => Signal::SIGSEGV,
            Fault::Term => Signal::SIGTERM,
            Fault::Garbage => Signal::SIGUSR1,
            Fault::Torn => Signal::SIGUSR2,
        }
    }

    fn corrupts(self) -> bool {
        matches!(self, Fault::Garbage | Fault::Torn)
    }

    fn exit_limit(self) -> Duration {
        match self {
            Fault::Kill | Fault::Segv | Fault::Term => EXIT_LIMIT_CRASH,
            Fault::Stall => EXIT_LIMIT_STALL,
            Fault::Garbage | Fault::Torn => EXIT_LIMIT_CORRUPT,
        }
    }

    /// What the `error` of the run must say besides the program name.
    fn causes(self, program: &str, pid: i32) -> Vec<String> {
        match self {
            Fault::Kill => vec![format!("{program} failed"), "(SIGKILL)".into()],
            Fault::Segv => vec![format!("{program} failed"), "(SIGSEGV)".into()],
            Fault::Term => vec![format!("{program} failed"), "(SIGTERM)".into()],
            Fault::Stall => vec![
                format!("{program} (pid {pid}) sent nothing for "),
                format!("(deadline: max(run.stall_timeout = {FLOOR_S} s, 50 × the slowest step"),
                "its state is `stopped` — killed".into(),
            ],
            Fault::Garbage => vec![format!("protocol error with {program}"), "; killed".into()],
            Fault::Torn => vec![format!("{program} failed"), "exited with status 0".into()],
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let s = match self {
            Fault::Kill => "kill",
            Fault::Stall => "stall",
            Fault::Segv => "segv",
            Fault::Term => "term",
            Fault::Garbage => "garbage",
            Fault::Torn => "torn",
        };
        f.pad(s)
    }
}

/// One drawn trial.
#[derive(Debug, Clone, Copy)]
struct Trial {
    /// Number from 1 in the order of the run.
    number: usize,
    engines: Engines,
    victim: Victim,
    fault: Fault,
    /// Settling rows before the fault.
    rows: usize,
}

impl fmt::Display for Trial {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} of {} after {} settling rows, {}",
            self.fault,
            self.victim.program(),
            self.rows,
            self.engines
        )
    }
}

/// The trials of `seed`: every (victim, fault) pair [`ROUNDS`] times with drawn engines and
/// moment, in a drawn order.
fn plan(seed: u64) -> Vec<Trial> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut trials = Vec::new();
    for round in 0..ROUNDS {
        for victim in [Victim::YadeWorker, Victim::PorousIcoFoam] {
            for fault in FAULTS {
                let mut engines = *Engines::running(victim).choose(&mut rng).expect("two");
                let mut rows = rng.gen_range(ROWS);
                // Every fault of porousIcoFoam once on the native DEM late enough to be
                // resumed from a checkpoint.
                if round == 0 && victim == Victim::PorousIcoFoam {
                    engines = Engines::NativeOpenfoam;
                    rows = rows.max(RESUME_ROWS);
                }
                trials.push(Trial {
                    number: 0,
                    engines,
                    victim,
                    fault,
                    rows,
                });
            }
        }
    }
    trials.shuffle(&mut rng);
    for (k, t) in trials.iter_mut().enumerate() {
        t.number = k + 1;
    }
    trials
}

fn seed() -> u64 {
    match std::env::var(SEED_VAR) {
        Ok(s) => {
            let s = s.trim();
            let parsed = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
                Some(hex) => u64::from_str_radix(hex, 16),
                None => s.parse(),
            };
            parsed.unwrap_or_else(|e| panic!("${SEED_VAR} = {s:?}: {e}"))
        }
        Err(_) => DEFAULT_SEED,
    }
}

/// Paths of the corruption stand-ins and the real programs they run.
struct StandIns {
    yade_shim: PathBuf,
    foam_proxy: PathBuf,
    real_python: PathBuf,
    real_solver: PathBuf,
}

impl StandIns {
    fn write(dir: &Path) -> StandIns {
        let real_python = std::env::var_os("YADEFOAM_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(yadefoam::backends::yade::DEFAULT_PYTHON));
        let real_solver = yadefoam::backends::openfoam::OpenFoamPrograms::locate()
            .expect("OpenFOAM was found")
            .solver;
        let python = real_python.to_str().expect("UTF-8 interpreter path");
        let put = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text.replace("{PYTHON}", python)).unwrap();
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
            p
        };
        StandIns {
            yade_shim: put("fault_yade_shim.py", YADE_SHIM),
            foam_proxy: put("fault_foam_proxy.py", FOAM_PROXY),
            real_python,
            real_solver,
        }
    }
}

/// Measured times of one trial.
#[derive(Debug, Clone)]
struct Outcome {
    /// Rows of settling.csv at the fault.
    rows_at_fault: usize,
    /// From the start of `yadefoam` to the fault.
    to_fault: Duration,
    /// From the fault to the exit of `yadefoam`.
    to_exit: Duration,
    /// The whole trial, checks included.
    total: Duration,
    /// The first line of the error (for the report).
    error_head: String,
    /// Resumed to the clean run's result (`Some(true)`), refused for want of a checkpoint
    /// (`Some(false)`), or not a run that checkpoints (`None`).
    resumed: Option<bool>,
}

/// The error line of `yadefoam`'s stderr (`error: run failed; …: <cause>`).
fn error_line(stderr: &str) -> Option<&str> {
    stderr.lines().find(|l| l.starts_with("error:"))
}

/// The time waited and the deadline [s] of a stall message: "sent nothing for 2.00 s
/// (deadline: max(…) = 2.00 s)".
fn stall_times(err: &str) -> Option<(f64, f64)> {
    let rest = err.split_once("sent nothing for ")?.1;
    let waited = rest.split_whitespace().next()?.parse().ok()?;
    let deadline = rest
        .split_once(") = ")?
        .1
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    Some((waited, deadline))
}

/// Strict check of one CSV file: terminated last row, header, every row of the header's
/// width and finite numbers, increasing times when the first column is `t`. Returns the
/// number of rows.
fn check_csv(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.ends_with('\n'),
        "{}: the last row is not terminated (torn write): {:?}",
        path.display(),
        text.lines().last()
    );
    let mut rd = csv::ReaderBuilder::new()
        .flexible(false)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rd
        .headers()
        .unwrap_or_else(|e| panic!("{}: header: {e}", path.display()))
        .iter()
        .map(str::to_string)
        .collect();
    assert!(!header.is_empty(), "{}: empty header", path.display());
    let timed = header[0] == "t";
    let mut last_t = f64::NEG_INFINITY;
    let mut rows = 0;
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.unwrap_or_else(|e| panic!("{} row {}: {e}", path.display(), k + 1));
        assert_eq!(
            rec.len(),
            header.len(),
            "{} row {}: {rec:?}",
            path.display(),
            k + 1
        );
        for field in rec.iter() {
            let v: f64 = field.parse().unwrap_or_else(|e| {
                panic!(
                    "{} row {}: {field:?} ({e}) in {rec:?}",
                    path.display(),
                    k + 1
                )
            });
            assert!(
                v.is_finite(),
                "{} row {}: non-finite {field:?} in {rec:?}",
                path.display(),
                k + 1
            );
        }
        if timed {
            let t: f64 = rec[0].parse().expect("checked");
            assert!(
                t > last_t,
                "{} row {}: t goes from {last_t} to {t}",
                path.display(),
                k + 1
            );
            last_t = t;
        }
        rows += 1;
    }
    rows
}

/// Every `*.csv` below `dir`.
fn csv_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let ft = e.file_type().unwrap();
            if ft.is_dir() {
                todo.push(p);
            } else if ft.is_file() && p.extension().is_some_and(|x| x == "csv") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The complete (newline-terminated) part of a file; empty while it does not exist.
fn complete_lines(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    match text.rfind('\n') {
        Some(end) => text[..=end].to_string(),
        None => String::new(),
    }
}

/// Waits for the exit of `yadefoam` up to `limit` after the fault.
fn wait_exit(guard: &mut KillOnDrop, t_fault: Instant, limit: Duration) -> Option<ExitStatus> {
    loop {
        if let Some(s) = guard.0.try_wait().unwrap() {
            return Some(s);
        }
        if t_fault.elapsed() > limit {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Runs one trial; panics with the reason when a check fails.
/// The command of a trial (or of its clean reference run) on `engines` into `run`.
fn trial_command(engines: Engines, run: &Path, checkpoints: bool) -> Command {
    let (dem, cfd) = engines.dem_cfd();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "upward_seepage", "--dem", dem, "--cfd", cfd, "--set"])
        .arg(format!("run.stall_timeout={FLOOR_S}"))
        .args(["--set", LOADING])
        .args(["--set", SETTLE_R, "--set", SETTLE_FLUID])
        .arg("--out")
        .arg(run)
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    if checkpoints {
        cmd.args(["--checkpoint-every", CADENCE]);
    }
    cmd
}

/// Every CSV file of run folder `dir` with its bytes, and its results (but where the
/// engines ran).
fn run_outputs(dir: &Path) -> (Vec<(PathBuf, Vec<u8>)>, serde_json::Value) {
    let mut files: Vec<(PathBuf, Vec<u8>)> = csv_files(dir)
        .into_iter()
        .map(|p| {
            (
                p.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    let mut results = summary(dir)["results"].clone();
    if let Some(r) = results.as_object_mut() {
        r.remove("lock_step");
    }
    (files, results)
}

/// The clean run every resumed trial must reach (native DEM, porousIcoFoam), run once.
fn clean_run(dir: &Path) -> PathBuf {
    let run = dir.join("clean-native-openfoam");
    if !run.join("summary.json").is_file() {
        let o = trial_command(Engines::NativeOpenfoam, &run, false)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "the clean run failed:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    run
}

/// Resume the faulted run `run` of `trial` (no stand-in: the real solver) and check what
/// it reaches against the clean run; `Some(true)` when it resumed, `Some(false)` when it
/// had no checkpoint (and `resume` said so).
fn resume_trial(trial: &Trial, rows_at_fault: usize, run: &Path, clean: &Path) -> Option<bool> {
    if trial.engines != Engines::NativeOpenfoam {
        return None;
    }
    let had = run.join("checkpoint.bin").is_file();
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("resume")
        .arg(run)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    if !had {
        assert!(
            rows_at_fault < RESUME_ROWS,
            "no checkpoint after {rows_at_fault} rows (cadence {CADENCE})"
        );
        assert_eq!(
            o.status.code(),
            Some(2),
            "resume without a checkpoint:\n{err}"
        );
        assert!(err.contains("has no checkpoint"), "{err}");
        return Some(false);
    }
    assert!(o.status.success(), "resume failed:\n{err}");
    let me = std::process::id() as i32;
    let left = descendants(me);
    assert!(
        left.is_empty(),
        "processes left after the resume: {left:#?}"
    );
    let (files, results) = run_outputs(run);
    let (want_files, want_results) = run_outputs(clean);
    let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&files),
        names(&want_files),
        "the resumed run wrote other files"
    );
    for ((name, got), (_, want)) in files.iter().zip(&want_files) {
        assert!(
            got == want,
            "{}: the resumed run differs from the clean run",
            name.display()
        );
    }
    assert_eq!(
        results, want_results,
        "summary.json results differ from the clean run"
    );
    Some(true)
}

fn run_trial(trial: &Trial, stand_ins: &StandIns, dir: &Path, clean: &Path) -> Outcome {
    let t_start = Instant::now();
    let me = std::process::id() as i32;
    let left = descendants(me);
    assert!(left.is_empty(), "processes left from before: {left:#?}");
    let run = dir.join("run");
    let stderr_path = dir.join("stderr.txt");
    let mut cmd = trial_command(
        trial.engines,
        &run,
        trial.engines == Engines::NativeOpenfoam,
    );
    cmd.env("YADEFOAM_FAULT_REAL_PYTHON", &stand_ins.real_python)
        .env("YADEFOAM_FAULT_REAL_SOLVER", &stand_ins.real_solver)
        .stderr(File::create(&stderr_path).unwrap());
    if trial.fault.corrupts() {
        match trial.victim {
            Victim::YadeWorker => cmd.env("YADEFOAM_PYTHON", &stand_ins.yade_shim),
            Victim::PorousIcoFoam => cmd.env("YADEFOAM_POROUS_ICO_FOAM", &stand_ins.foam_proxy),
        };
    }
    let mut guard = KillOnDrop(cmd.spawn().expect("start yadefoam"));
    let yadefoam = guard.0.id() as i32;
    let stderr = || std::fs::read_to_string(&stderr_path).unwrap_or_default();

    // The moment: the drawn number of settling rows.
    let settling = run.join("settling.csv");
    while data_rows(&settling) < trial.rows {
        if let Some(s) = guard.0.try_wait().unwrap() {
            panic!("yadefoam ended before the fault ({s}):\n{}", stderr());
        }
        assert!(
            t_start.elapsed() < START_TIMEOUT,
            "fewer than {} settling rows after {START_TIMEOUT:?}:\n{}",
            trial.rows,
            stderr()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    let tree = descendants(yadefoam);
    let victim = tree
        .iter()
        .find(|p| p.ppid == yadefoam && trial.victim.matches(p, "openfoam-settle"))
        .unwrap_or_else(|| panic!("no {:?} below yadefoam {yadefoam}: {tree:#?}", trial.victim))
        .clone();
    // The real solver below the proxy, in a corruption trial of porousIcoFoam.
    let below: Vec<i32> = tree
        .iter()
        .filter(|p| p.ppid == victim.pid)
        .map(|p| p.pid)
        .collect();
    let before = complete_lines(&settling);
    let rows_at_fault = before.lines().count().saturating_sub(1);
    kill(Pid::from_raw(victim.pid), trial.fault.signal()).unwrap();
    let t_fault = Instant::now();
    let to_fault = t_fault - t_start;

    let limit = trial.fault.exit_limit();
    let Some(status) = wait_exit(&mut guard, t_fault, limit) else {
        panic!(
            "yadefoam still running {limit:?} after the fault (victim pid {}); processes: \
             {:#?}\nstderr:\n{}",
            victim.pid,
            descendants(yadefoam),
            stderr()
        );
    };
    let to_exit = t_fault.elapsed();
    let err = stderr();
    eprintln!(
        "    victim pid {} at {rows_at_fault} rows ({:.2} s after the start); yadefoam exited \
         {:.3} s after the fault with {status}",
        victim.pid,
        to_fault.as_secs_f64(),
        to_exit.as_secs_f64()
    );
    assert!(!status.success(), "yadefoam must fail: {status}\n{err}");
    if trial.fault == Fault::Stall {
        assert!(
            to_exit >= Duration::from_secs(FLOOR_S),
            "a stall reported before the floor of {FLOOR_S} s: {to_exit:?}\n{err}"
        );
        let (waited, deadline) = stall_times(&err)
            .unwrap_or_else(|| panic!("no time waited and deadline in the stall message:\n{err}"));
        assert!(
            waited >= FLOOR_S as f64 && waited >= deadline - 0.01,
            "reported after {waited} s, before the deadline {deadline} s:\n{err}"
        );
        assert!(
            to_exit <= Duration::from_secs_f64(deadline) + STALL_SHUTDOWN,
            "exited {to_exit:?} after the SIGSTOP, the deadline was {deadline} s:\n{err}"
        );
    }

    // Nothing left: the victim (and a proxied solver) gone, no orphan, no zombie.
    for pid in std::iter::once(victim.pid).chain(below.iter().copied()) {
        // A proxied solver, killed with the proxy's process group, is re-parented to this
        // subreaper when the proxy dies first: reap it (an artefact of the proxy; without
        // it init would). It must be dying already: 1 s at most.
        if pid != victim.pid {
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(1)
                && processes().iter().any(|p| p.pid == pid && p.ppid == me)
            {
                let _ = nix::sys::wait::waitpid(
                    Pid::from_raw(pid),
                    Some(nix::sys::wait::WaitPidFlag::WNOHANG),
                );
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        assert!(
            !Path::new(&format!("/proc/{pid}")).exists(),
            "process {pid} is still there: {:?}",
            processes().into_iter().find(|p| p.pid == pid)
        );
    }
    let left = descendants(me);
    assert!(left.is_empty(), "processes left after the exit: {left:#?}");

    // The message: the error line names the victim's program and the cause.
    let program = trial.victim.program();
    let line = error_line(&err).unwrap_or_else(|| panic!("no `error:` line in stderr:\n{err}"));
    for want in std::iter::once(program.to_string()).chain(trial.fault.causes(program, victim.pid))
    {
        assert!(
            line.contains(&want),
            "no `{want}` in the error line:\n{err}"
        );
    }
    // Every fault, a corrupt frame included: the victim's last output is quoted.
    let marker = format!("--- last output of {program} ---");
    assert!(err.contains(&marker), "no `{marker}` in stderr:\n{err}");

    // The run folder: a failed summary naming the cause, intact rows.
    let summary = summary(&run);
    assert_eq!(summary["status"], "failed", "{summary:#}");
    let error = summary["error"].as_str().unwrap_or_default();
    for want in trial.fault.causes(program, victim.pid) {
        assert!(
            error.contains(&want),
            "no `{want}` in summary error: {error}"
        );
    }
    let files = csv_files(&run);
    assert!(files.contains(&settling), "no settling.csv in {files:?}");
    for f in &files {
        check_csv(f);
    }
    let after = std::fs::read_to_string(&settling).unwrap();
    assert!(
        after.starts_with(&before),
        "settling.csv: the {rows_at_fault} rows written before the fault changed:\nbefore \
         (end): {:?}\nafter (same length): {:?}",
        &before[before.len().saturating_sub(300)..],
        after.get(before.len().saturating_sub(300)..before.len().min(after.len()))
    );
    drop(guard);
    let resumed = resume_trial(trial, rows_at_fault, &run, clean);
    Outcome {
        rows_at_fault,
        to_fault,
        to_exit,
        total: t_start.elapsed(),
        error_head: line.chars().take(200).collect(),
        resumed,
    }
}

/// The message of a caught panic.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "<non-text panic>".into())
}

#[test]
fn seeded_faults_in_the_engine_processes_fail_the_run_cleanly() {
    if !common::yade_and_openfoam() {
        eprintln!("SKIPPED: ***** fault_injection did NOT run (YADE or OpenFOAM missing) *****");
        return;
    }
    become_subreaper();
    let seed = seed();
    let trials = plan(seed);
    let n = trials.len();
    assert!(n >= 20, "at least 20 trials, {n} planned");
    let only: Option<usize> = std::env::var(TRIAL_VAR).ok().map(|s| {
        s.trim()
            .parse()
            .unwrap_or_else(|e| panic!("${TRIAL_VAR} = {s:?}: {e}"))
    });
    let tmp = tempfile::tempdir().unwrap();
    let stand_ins = StandIns::write(tmp.path());
    eprintln!("fault injection: seed {seed:#x} ({seed}), {n} trials (${SEED_VAR} overrides)");

    let t_suite = Instant::now();
    let mut done: Vec<(Trial, Outcome)> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    for trial in trials
        .iter()
        .filter(|t| only.is_none() || only == Some(t.number))
    {
        let replay = format!(
            "seed {seed:#x}, trial {}/{n}: {trial}; replay: {SEED_VAR}={seed:#x} \
             {TRIAL_VAR}={} cargo test --test fault_injection -- --nocapture",
            trial.number, trial.number
        );
        eprintln!("trial {:2}/{n}: {trial}", trial.number);
        let dir = tmp.path().join(format!("trial-{:02}", trial.number));
        std::fs::create_dir_all(&dir).unwrap();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let clean = if trial.engines == Engines::NativeOpenfoam {
                clean_run(tmp.path())
            } else {
                PathBuf::new()
            };
            run_trial(trial, &stand_ins, &dir, &clean)
        })) {
            Ok(outcome) => {
                std::fs::remove_dir_all(&dir).ok();
                done.push((*trial, outcome));
            }
            Err(p) => {
                // The run folder of a failed trial stays (the whole folder is kept below).
                failed.push(format!(
                    "[{replay}] (run folder {}): {}",
                    dir.display(),
                    panic_text(p.as_ref())
                ));
            }
        }
    }
    let total = t_suite.elapsed();

    // The report: every trial, then per fault kind.
    eprintln!(
        "\nfault injection, seed {seed:#x}: {} trials in {:.1} s",
        done.len() + failed.len(),
        total.as_secs_f64()
    );
    eprintln!(" #  fault    victim         engines                      rows  fault@   exit    trial  resume   error");
    for (t, o) in &done {
        eprintln!(
            "{:2}  {:<7}  {:<13}  {:<27} {:4}  {:5.2}s  {:5.3}s  {:5.1}s  {:<7}  {}",
            t.number,
            t.fault,
            t.victim.program(),
            t.engines.to_string(),
            o.rows_at_fault,
            o.to_fault.as_secs_f64(),
            o.to_exit.as_secs_f64(),
            o.total.as_secs_f64(),
            match o.resumed {
                Some(true) => "exact",
                Some(false) => "no cp",
                None => "-",
            },
            o.error_head
        );
    }
    let resumed = done.iter().filter(|(_, o)| o.resumed == Some(true)).count();
    eprintln!("{resumed} trials resumed from their last checkpoint to the clean run's result");
    let mut kinds: BTreeMap<(Fault, Victim), Vec<&Outcome>> = BTreeMap::new();
    for (t, o) in &done {
        kinds.entry((t.fault, t.victim)).or_default().push(o);
    }
    eprintln!("\nper kind: trials, fault-to-exit max, trial time mean / sum");
    for ((fault, victim), os) in &kinds {
        let max_exit = os.iter().map(|o| o.to_exit).max().unwrap_or_default();
        let sum: Duration = os.iter().map(|o| o.total).sum();
        eprintln!(
            "  {fault:<7} {:<13} {}  exit ≤ {:.3} s (limit {} s)  trial {:.1} s mean, {:.1} s total",
            victim.program(),
            os.len(),
            max_exit.as_secs_f64(),
            fault.exit_limit().as_secs(),
            sum.as_secs_f64() / os.len() as f64,
            sum.as_secs_f64()
        );
    }
    if !failed.is_empty() {
        // Keep the folders of the failed trials.
        let kept = tmp.keep();
        panic!(
            "{} of {} fault-injection trials failed (seed {seed:#x}; folders under {}):\n\n{}",
            failed.len(),
            n,
            kept.display(),
            failed.join("\n\n")
        );
    }
}
