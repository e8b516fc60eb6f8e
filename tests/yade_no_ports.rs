//! A YADE-backed run must open no network port (the `yade` launcher would open TCP 9000
//! and 21000; the worker imports YADE as a library instead). Checked through
//! /proc/net/{tcp,tcp6,udp,udp6}: no socket of the worker's process group is an inet
//! socket, and no new listening TCP port belongs to it.

mod yade_common;

use std::collections::HashSet;

use yade_common::*;
use yadefoam::backends::yade::YadeDem;
use yadefoam::backends::DemBackend;
use yadefoam::dem::setup::FirstStepMode;

/// (table, local address, inode, state) of every inet socket of the machine.
fn inet_sockets() -> Vec<(String, String, u64, String)> {
    let mut out = Vec::new();
    for table in ["tcp", "tcp6", "udp", "udp6"] {
        let Ok(text) = std::fs::read_to_string(format!("/proc/net/{table}")) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() > 9 {
                out.push((
                    table.to_string(),
                    f[1].to_string(),
                    f[9].parse().unwrap_or(0),
                    f[3].to_string(),
                ));
            }
        }
    }
    out
}

/// Listening TCP sockets (state 0A) as (table, local address).
fn tcp_listeners() -> HashSet<(String, String, u64)> {
    inet_sockets()
        .into_iter()
        .filter(|(t, _, _, st)| t.starts_with("tcp") && st == "0A")
        .map(|(t, a, i, _)| (t, a, i))
        .collect()
}

/// Socket inodes held by the processes of process group `pgid`.
fn group_socket_inodes(pgid: i32) -> HashSet<u64> {
    let mut inodes = HashSet::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let Some((_, rest)) = stat.rsplit_once(')') else {
            continue;
        };
        let pgrp: i32 = rest.split_whitespace().nth(2).unwrap().parse().unwrap();
        if pgrp != pgid {
            continue;
        }
        let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) else {
            continue;
        };
        for fd in fds.flatten() {
            if let Ok(target) = std::fs::read_link(fd.path()) {
                let t = target.to_string_lossy();
                if let Some(ino) = t.strip_prefix("socket:[").and_then(|s| s.strip_suffix(']')) {
                    inodes.insert(ino.parse().unwrap());
                }
            }
        }
    }
    inodes
}

#[test]
fn yade_run_opens_no_port() {
    let Some(opts) = yade_or_skip("yade_run_opens_no_port") else {
        return;
    };
    let before = tcp_listeners();
    let setup = two_spheres(1e-4, FirstStepMode::Yade, damping(0.3, 0.0));
    let dir = tempfile::tempdir().unwrap();
    let mut dem = YadeDem::start_with(&setup, dir.path(), &opts).unwrap();
    dem.advance(500, &[]).unwrap();
    let pgid = dem.worker_pid() as i32;
    let ours = group_socket_inodes(pgid);
    let during = tcp_listeners();
    let new: Vec<_> = during.difference(&before).collect();
    let mine: Vec<_> = new
        .iter()
        .filter(|(_, _, ino)| ours.contains(ino))
        .collect();
    assert!(mine.is_empty(), "the YADE worker listens on {mine:?}");
    let inet: Vec<_> = inet_sockets()
        .into_iter()
        .filter(|(_, _, ino, _)| ours.contains(ino))
        .collect();
    assert!(
        inet.is_empty(),
        "the YADE worker holds inet sockets {inet:?}"
    );
    if !new.is_empty() {
        eprintln!("note: listening ports opened meanwhile by other processes: {new:?}");
    }
    dem.advance(500, &[]).unwrap();
    dem.finish().unwrap();
}

#[test]
fn detector_sees_a_loopback_listener() {
    // Control: the same check must notice a child that listens (on loopback only).
    use yadefoam::backends::process::{ChildProcess, SpawnOptions};
    let Ok(sh) = yadefoam::backends::process::find_program("python3") else {
        eprintln!("SKIPPED: detector_sees_a_loopback_listener: no python3");
        return;
    };
    let before = tcp_listeners();
    let mut cmd = std::process::Command::new(sh);
    cmd.arg("-c").arg(
        "import socket, sys, time\n\
         s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen()\n\
         sys.stdout.write('L'); sys.stdout.flush(); time.sleep(30)\n",
    );
    let mut child = ChildProcess::spawn("listener", cmd, &SpawnOptions::default()).unwrap();
    let mut b = [0u8; 1];
    child.read_exact(&mut b).unwrap();
    let ours = group_socket_inodes(child.pid() as i32);
    let new: Vec<_> = tcp_listeners()
        .difference(&before)
        .filter(|(_, _, ino)| ours.contains(ino))
        .cloned()
        .collect();
    assert_eq!(new.len(), 1, "listener not detected: {new:?}");
    child.kill();
}
