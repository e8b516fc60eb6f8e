//! An engine stopped with SIGSTOP in the middle of a run: `yadefoam run upward_seepage
//! --set run.stall_timeout=3` with the YADE worker (`--dem yade --cfd native`) or
//! porousIcoFoam (`--dem native --cfd openfoam`) is started as a child of the test; once
//! settling is under way (settling.csv has rows) the engine, found by PID among the
//! descendants of `yadefoam` in /proc, gets SIGSTOP. Then:
//!
//! * `yadefoam` exits with a non-zero status no sooner than the floor and within the
//!   floor (3 s) plus a margin of 7 s for the 50× term of the deadline (the first DEM step
//!   of YADE takes up to ~70 ms, 3.5 s; a fluid step of this mesh ~50 ms at most, 2.5 s),
//!   the liveness poll (0.2 s), the kill and the run's shutdown;
//! * its stderr names the engine and its pid, says it sent nothing for at least the floor,
//!   gives the deadline (and for OpenFOAM the fluid step awaited), says its state is
//!   `stopped` and that it was killed, and quotes the last lines of its log;
//! * the engine is gone (killed and reaped, no orphan: the test process is a subreaper
//!   and nothing is left below it);
//! * `summary.json` says "failed" with the same message, and every settling row written
//!   before the stop is complete, finite and in order.
//!
//! tests/fault_injection.rs stops, kills and corrupts both engines at seeded random
//! moments; this file checks the message of a stall in full. Needs YADE and OpenFOAM
//! (scripts/install-externals.sh); with CI=true they must be there, otherwise the test
//! prints SKIPPED and returns.

mod common;
mod orchestrator_common;

use std::sync::Mutex;
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use orchestrator_common::*;

/// One scenario at a time.
static SERIAL: Mutex<()> = Mutex::new(());

/// `run.stall_timeout` of the run [s].
const FLOOR_S: u64 = 3;
/// From the SIGSTOP to the exit of `yadefoam`: the floor and a margin (module docs).
const EXIT_LIMIT: Duration = Duration::from_secs(FLOOR_S + 7);
/// Settling rows to wait for before the stop ("a few steps").
const ROWS_BEFORE_STOP: usize = 100;
/// Time allowed for the start and the first rows.
const START_TIMEOUT: Duration = Duration::from_secs(300);

/// The engine a scenario stops.
struct Victim {
    /// Its program name in messages.
    program: &'static str,
    /// `--dem` and `--cfd`.
    engines: [&'static str; 2],
    /// Which descendant of `yadefoam` it is.
    is: fn(&Proc) -> bool,
    /// Text its stall message must hold besides the common parts.
    wants: &'static [&'static str],
    /// Its log in the run folder, whose last lines stderr must quote.
    log: Option<&'static str>,
}

#[test]
fn a_stopped_yade_worker_is_reported_and_killed_within_the_stall_timeout() {
    if !common::yade() {
        eprintln!("SKIPPED: ***** child_stall (YADE) did NOT run (YADE missing) *****");
        return;
    }
    stall(&Victim {
        program: "yade-worker",
        engines: ["yade", "native"],
        is: |p| p.cmdline.contains("yade_worker.py"),
        wants: &["yade-worker: scene: 100 particles"],
        log: None,
    });
}

#[test]
fn a_stopped_porous_ico_foam_is_reported_and_killed_within_the_stall_timeout() {
    if !common::openfoam() {
        eprintln!("SKIPPED: ***** child_stall (OpenFOAM) did NOT run (OpenFOAM missing) *****");
        return;
    }
    stall(&Victim {
        program: "porousIcoFoam",
        engines: ["native", "openfoam"],
        is: |p| p.comm == "porousIcoFoam" && p.cmdline.contains("openfoam-settle"),
        wants: &[" while waiting for the OUTPUT frame of fluid step "],
        log: Some("openfoam-settle/log.porousIcoFoam"),
    });
}

/// The scenario of the module documentation for `v`.
fn stall(v: &Victim) {
    // The two scenarios one after the other: the descendant checks must not see each other.
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    become_subreaper();
    let me = std::process::id() as i32;
    let tmp = tempfile::tempdir().unwrap();
    let stall = format!("run.stall_timeout={FLOOR_S}");
    let mut started = StartedRun::start(
        tmp.path(),
        &[
            "--dem",
            v.engines[0],
            "--cfd",
            v.engines[1],
            "--set",
            &stall,
        ],
    );
    let yadefoam = started.pid;
    let run = started.run.clone();
    started.wait_rows("settling.csv", ROWS_BEFORE_STOP, START_TIMEOUT);
    let settling = run.join("settling.csv");
    let tree = descendants(yadefoam);
    let victim = tree
        .iter()
        .find(|p| (v.is)(p))
        .unwrap_or_else(|| panic!("no {} below yadefoam {yadefoam}: {tree:#?}", v.program))
        .pid;
    let rows_at_stop = data_rows(&settling);
    kill(Pid::from_raw(victim), Signal::SIGSTOP).unwrap();
    let t_stop = Instant::now();

    let status = loop {
        if let Some(s) = started.guard.0.try_wait().unwrap() {
            break s;
        }
        if t_stop.elapsed() > EXIT_LIMIT {
            panic!(
                "yadefoam still running {EXIT_LIMIT:?} after SIGSTOP of {} (pid \
                 {victim}); processes: {:#?}\nstderr:\n{}",
                v.program,
                descendants(yadefoam),
                started.stderr()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let took = t_stop.elapsed();
    let err = started.stderr();
    eprintln!(
        "{} (pid {victim}) stopped at {rows_at_stop} settling rows; yadefoam exited {:.3} s \
         after the SIGSTOP with {status}:\n{err}",
        v.program,
        took.as_secs_f64()
    );
    assert!(!status.success(), "yadefoam must fail: {status}\n{err}");
    assert!(
        took >= Duration::from_secs(FLOOR_S),
        "reported before the floor: {took:?}"
    );

    // No orphan: the engine is gone, nothing is left below the test.
    assert!(
        !std::path::Path::new(&format!("/proc/{victim}")).exists(),
        "{} {victim} is still there",
        v.program
    );
    let left = descendants(me);
    assert!(left.is_empty(), "processes left after the exit: {left:#?}");

    // The message: who, how long, the deadline, the state, killed, the last lines.
    let head = format!("{} (pid {victim}) sent nothing for ", v.program);
    let waited: f64 = err
        .split_once(&head)
        .unwrap_or_else(|| panic!("no `{head}` in stderr:\n{err}"))
        .1
        .split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no time waited in:\n{err}"));
    assert!(waited >= FLOOR_S as f64, "waited {waited} s:\n{err}");
    let marker = format!("--- last output of {} ---", v.program);
    let common = [
        format!("(deadline: max(run.stall_timeout = {FLOOR_S} s, 50 × the slowest step so far "),
        "; its state is `stopped` — killed".to_string(),
        marker.clone(),
    ];
    for want in common
        .iter()
        .map(String::as_str)
        .chain(v.wants.iter().copied())
    {
        assert!(err.contains(want), "no `{want}` in stderr:\n{err}");
    }
    if let Some(log) = v.log {
        let quoted = err.split_once(&marker).expect("checked above").1;
        let log = std::fs::read_to_string(run.join(log)).unwrap();
        let last_logged: Vec<&str> = log.lines().filter(|l| !l.trim().is_empty()).collect();
        assert!(!last_logged.is_empty(), "empty log of {}", v.program);
        for line in &last_logged[last_logged.len().saturating_sub(3)..] {
            assert!(
                quoted.contains(line),
                "stderr does not quote the log line {line:?}:\n{quoted}"
            );
        }
    }

    // The run folder: a failed summary with the message, intact rows.
    let summary = summary(&run);
    assert_eq!(summary["status"], "failed", "{summary:#}");
    let error = summary["error"].as_str().unwrap_or_default();
    assert!(
        error.contains(&head) && error.contains("`stopped`"),
        "summary error: {error}"
    );
    let rows = finite_rows(&settling, &SETTLING_HEADER);
    assert!(
        rows.len() >= rows_at_stop,
        "{} rows, {rows_at_stop} at the stop",
        rows.len()
    );
    assert_increasing(&settling, &rows);
    drop(started);
}
