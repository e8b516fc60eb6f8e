//! Acceptance of the orchestrator's supervision: `yadefoam run upward_seepage --dem yade
//! --cfd openfoam` is started as a child of the test; once the loading stage is under way
//! (series.csv has rows) one engine process, found by PID among the descendants of
//! `yadefoam` in /proc, gets SIGKILL. Then:
//!
//! * `yadefoam` exits with a non-zero status within 5 s;
//! * its stderr names the process that died, the signal, and quotes that process's last
//!   output lines (the same lines as the end of its log file in the run folder);
//! * the other engine process has been ended and reaped: the test process (a child
//!   subreaper, so orphans would be re-parented to it) has no descendant left;
//! * `summary.json` says "failed" and names the dead process, and every CSV row written so
//!   far is complete and finite, with increasing times.
//!
//! Needs YADE and OpenFOAM (scripts/install-externals.sh); with CI=true they must be there,
//! otherwise the tests print SKIPPED and return.

mod common;
mod orchestrator_common;

use std::sync::Mutex;
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use orchestrator_common::*;

/// The two scenarios run one after the other: the descendant check must not see the
/// other scenario's processes, and the 2-core machine must not be oversubscribed.
static SERIAL: Mutex<()> = Mutex::new(());

/// Loading rows to wait for before the kill.
const ROWS_BEFORE_KILL: usize = 200;
/// Time allowed for settling and the first loading rows.
const START_TIMEOUT: Duration = Duration::from_secs(900);
/// The acceptance limit from the kill to the exit of `yadefoam`.
const EXIT_LIMIT: Duration = Duration::from_secs(5);

fn available(test: &str) -> bool {
    let ok = common::yade_and_openfoam();
    if !ok {
        eprintln!("SKIPPED: ***** {test} did NOT run (YADE or OpenFOAM missing) *****");
    }
    ok
}

fn kill_during_loading(test: &str, victim: Victim) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !available(test) {
        return;
    }
    become_subreaper();
    let me = std::process::id() as i32;
    assert!(
        descendants(me).is_empty(),
        "processes left from before: {:?}",
        descendants(me)
    );
    let tmp = tempfile::tempdir().unwrap();
    // Loose settling criteria (R < 1e-2, the fluid force below half the buoyant weight):
    // the loading stage starts after ~2,100 steps instead of the case's ~13,500.
    let mut started = StartedRun::start(
        tmp.path(),
        &[
            "--dem",
            "yade",
            "--cfd",
            "openfoam",
            "--set",
            "settle.tolerance=1e-2",
            "--set",
            "settle.fluid_force_tolerance=0.5",
        ],
    );
    let yadefoam = started.pid;
    let run = started.run.clone();
    // Wait for the loading stage.
    let t_start = Instant::now();
    started.wait_rows("series.csv", ROWS_BEFORE_KILL, START_TIMEOUT);
    let series = run.join("series.csv");
    let tree = descendants(yadefoam);
    let target = tree
        .iter()
        .find(|p| victim.matches(p, "openfoam-load"))
        .unwrap_or_else(|| panic!("no {victim:?} below yadefoam {yadefoam}: {tree:#?}"))
        .pid;
    let others: Vec<Proc> = tree.iter().filter(|p| p.pid != target).cloned().collect();
    assert!(
        !others.is_empty(),
        "the other engine runs below yadefoam: {tree:#?}"
    );
    let rows_at_kill = data_rows(&series);
    kill(Pid::from_raw(target), Signal::SIGKILL).unwrap();
    let t_kill = Instant::now();

    let status = loop {
        if let Some(s) = started.guard.0.try_wait().unwrap() {
            break s;
        }
        if t_kill.elapsed() > EXIT_LIMIT {
            panic!(
                "yadefoam still running {EXIT_LIMIT:?} after SIGKILL of {victim:?} (pid {target}); \
                 processes: {:#?}\nstderr:\n{}",
                descendants(yadefoam),
                started.stderr()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let took = t_kill.elapsed();
    let err = started.stderr();
    eprintln!(
        "{victim:?} (pid {target}) killed after {:.1} s at {rows_at_kill} loading rows; \
         yadefoam exited in {:.3} s with {status}",
        t_start.elapsed().as_secs_f64() - took.as_secs_f64(),
        took.as_secs_f64()
    );
    assert!(!status.success(), "yadefoam must fail: {status}\n{err}");

    // Nothing left: no engine, no orphan, no zombie.
    let left = descendants(me);
    assert!(left.is_empty(), "processes left after the exit: {left:#?}");

    // stderr names the dead process, the signal and quotes its last lines.
    let program = victim.program();
    assert!(err.contains(&format!("{program} failed")), "{err}");
    assert!(err.contains("SIGKILL"), "{err}");
    let marker = format!("--- last output of {program} ---");
    let quoted = err
        .split_once(&marker)
        .unwrap_or_else(|| panic!("no `{marker}` in stderr:\n{err}"))
        .1;
    let log = std::fs::read_to_string(victim.log(&run, "openfoam-load")).unwrap();
    let last_logged: Vec<&str> = log.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(!last_logged.is_empty(), "empty log of {program}");
    for line in &last_logged[last_logged.len().saturating_sub(3)..] {
        assert!(
            quoted.contains(line),
            "stderr does not quote the log line {line:?}:\n{quoted}"
        );
    }
    if let Victim::YadeWorker = victim {
        assert!(
            quoted.contains("yade-worker: scene: 100 particles"),
            "{quoted}"
        );
    }

    // The run folder: failed summary, intact rows.
    let summary = summary(&run);
    assert_eq!(summary["status"], "failed", "{summary:#}");
    let error = summary["error"].as_str().unwrap_or_default();
    assert!(error.contains(program), "summary error: {error}");
    let settling = finite_rows(&run.join("settling.csv"), &SETTLING_HEADER);
    assert!(!settling.is_empty());
    assert_increasing(&run.join("settling.csv"), &settling);
    let rows = finite_rows(&series, &SERIES_HEADER);
    assert!(
        rows.len() >= rows_at_kill,
        "{} rows, {rows_at_kill} when killed",
        rows.len()
    );
    assert_increasing(&series, &rows);
    let top = finite_rows(&run.join("top_particle.csv"), &["t", "z"]);
    assert_eq!(
        top.len(),
        rows.len(),
        "top_particle.csv and series.csv rows"
    );
    drop(started);
}

#[test]
fn sigkill_of_the_yade_worker_fails_the_run_cleanly() {
    kill_during_loading(
        "sigkill_of_the_yade_worker_fails_the_run_cleanly",
        Victim::YadeWorker,
    );
}

#[test]
fn sigkill_of_porous_ico_foam_fails_the_run_cleanly() {
    kill_during_loading(
        "sigkill_of_porous_ico_foam_fails_the_run_cleanly",
        Victim::PorousIcoFoam,
    );
}
