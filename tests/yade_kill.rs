//! A YADE worker killed with SIGKILL in the middle of a run: the next `advance` must
//! report `ChildFailed` naming the worker, the signal and its last output lines within
//! 5 s, and no child process of the test may remain afterwards.

mod yade_common;

use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use yade_common::*;
use yadefoam::backends::yade::{YadeDem, PROGRAM};
use yadefoam::backends::{BackendError, DemBackend};
use yadefoam::dem::setup::FirstStepMode;

/// Process ids whose parent is this test process (zombies included).
fn children() -> Vec<i32> {
    let me = std::process::id() as i32;
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...; comm may contain spaces, so split after ')'
        let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
            continue;
        };
        let ppid: i32 = rest.split_whitespace().nth(1).unwrap().parse().unwrap();
        if ppid == me {
            out.push(pid);
        }
    }
    out
}

#[test]
fn sigkill_of_the_worker_is_reported_and_cleaned_up() {
    let Some(opts) = yade_or_skip("sigkill_of_the_worker_is_reported_and_cleaned_up") else {
        return;
    };
    let setup = two_spheres(1e-4, FirstStepMode::Yade, damping(0.3, 0.0));
    let dir = tempfile::tempdir().unwrap();
    let mut dem = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    dem.advance(100, &[]).unwrap();
    let pid = dem.worker_pid() as i32;
    assert!(
        children().contains(&pid),
        "the worker is a child of the test"
    );

    kill(Pid::from_raw(pid), Signal::SIGKILL).unwrap();
    let t0 = Instant::now();
    let err = dem.advance(100, &[]).unwrap_err();
    let took = t0.elapsed();
    assert!(
        took < Duration::from_secs(5),
        "failure noticed after {took:?}"
    );
    match &err {
        BackendError::ChildFailed {
            program,
            reason,
            last_lines,
        } => {
            assert_eq!(program, PROGRAM);
            assert!(reason.contains("SIGKILL"), "reason: {reason}");
            assert!(
                last_lines.contains("yade-worker: scene: 2 particles"),
                "last lines: {last_lines}"
            );
        }
        other => panic!("expected ChildFailed, got {other:?}"),
    }
    eprintln!("reported after {took:?}: {err}");
    assert!(
        children().is_empty(),
        "children left after the failure: {:?}",
        children()
    );
    drop(dem);
    assert!(
        children().is_empty(),
        "children left after drop: {:?}",
        children()
    );
}
