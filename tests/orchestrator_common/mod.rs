//! Helpers of the orchestrator tests: the process tree read from /proc, the run folder's
//! CSV files checked for torn or non-finite rows, and a guard that ends a `yadefoam` child
//! (and whatever it started) by PID if a test fails half-way.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Child;

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

/// One process as seen in /proc.
#[derive(Debug, Clone)]
pub struct Proc {
    pub pid: i32,
    pub ppid: i32,
    /// State letter (R, S, Z, ...).
    pub state: char,
    /// `comm` (at most 15 bytes of the program name).
    pub comm: String,
    /// Command line, arguments joined by spaces.
    pub cmdline: String,
}

/// Every process in /proc (processes that vanish while being read are skipped).
pub fn processes() -> Vec<Proc> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").expect("/proc").flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...; comm may contain spaces and parentheses.
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let comm = stat[open + 1..close].to_string();
        let mut rest = stat[close + 1..].split_whitespace();
        let state = rest.next().and_then(|s| s.chars().next()).unwrap_or('?');
        let Some(ppid) = rest.next().and_then(|s| s.parse().ok()) else {
            continue;
        };
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline"))
            .map(|b| {
                b.split(|&c| c == 0)
                    .filter(|s| !s.is_empty())
                    .map(|s| String::from_utf8_lossy(s).into_owned())
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default();
        out.push(Proc {
            pid,
            ppid,
            state,
            comm,
            cmdline,
        });
    }
    out
}

/// All descendants of `root` (children, their children, ...), zombies included.
pub fn descendants(root: i32) -> Vec<Proc> {
    let all = processes();
    let mut children: BTreeMap<i32, Vec<&Proc>> = BTreeMap::new();
    for p in &all {
        children.entry(p.ppid).or_default().push(p);
    }
    let mut out = Vec::new();
    let mut todo = vec![root];
    while let Some(pid) = todo.pop() {
        for c in children.get(&pid).into_iter().flatten() {
            out.push((*c).clone());
            todo.push(c.pid);
        }
    }
    out
}

/// Make this test process the reaper of its orphaned descendants, so that a process a
/// dying `yadefoam` leaves behind stays visible in [`descendants`] of the test.
pub fn become_subreaper() {
    nix::sys::prctl::set_child_subreaper(true).expect("PR_SET_CHILD_SUBREAPER");
}

/// Kills a `yadefoam` child and everything below it by PID when dropped (a failing
/// assertion must not leave engines running).
pub struct KillOnDrop(pub Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            for p in descendants(self.0.id() as i32) {
                let _ = kill(Pid::from_raw(p.pid), Signal::SIGKILL);
            }
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
        // Orphans reparented to this (subreaper) process.
        for p in descendants(std::process::id() as i32) {
            let _ = kill(Pid::from_raw(p.pid), Signal::SIGKILL);
            let _ = nix::sys::wait::waitpid(Pid::from_raw(p.pid), None);
        }
    }
}

/// Number of data rows of a CSV file (0 while it does not exist).
pub fn data_rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Reads a run CSV strictly: the expected header, every row complete (no torn last line,
/// same field count) and every field a finite number. Returns the rows.
pub fn finite_rows(path: &Path, header: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.ends_with('\n'),
        "{}: the last row is not terminated (torn write)",
        path.display()
    );
    let mut rd = csv::ReaderBuilder::new()
        .flexible(false)
        .from_reader(text.as_bytes());
    let got: Vec<String> = rd
        .headers()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .iter()
        .map(str::to_string)
        .collect();
    assert_eq!(got, header, "{}: header", path.display());
    let mut rows = Vec::new();
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.unwrap_or_else(|e| panic!("{} row {}: {e}", path.display(), k + 1));
        let row: Vec<f64> = rec
            .iter()
            .map(|f| {
                f.parse::<f64>()
                    .unwrap_or_else(|e| panic!("{} row {}: {f:?}: {e}", path.display(), k + 1))
            })
            .collect();
        assert!(
            row.iter().all(|v| v.is_finite()),
            "{} row {}: non-finite value in {row:?}",
            path.display(),
            k + 1
        );
        rows.push(row);
    }
    rows
}

/// Times (first column) must increase strictly.
pub fn assert_increasing(path: &Path, rows: &[Vec<f64>]) {
    for w in rows.windows(2) {
        assert!(
            w[1][0] > w[0][0],
            "{}: t goes from {} to {}",
            path.display(),
            w[0][0],
            w[1][0]
        );
    }
}

/// Columns of `series.csv` (src/orchestrator/coupled.rs).
pub const SERIES_HEADER: [&str; 8] = [
    "t",
    "p_bottom",
    "top_z",
    "displacement",
    "max_contact_force",
    "ratio",
    "continuity_error",
    "max_courant",
];

/// Columns of `settling.csv`.
pub const SETTLING_HEADER: [&str; 5] = [
    "t",
    "top_z",
    "ratio",
    "max_contact_force",
    "max_unbalanced_force",
];

/// `summary.json` of a run folder.
pub fn summary(dir: &Path) -> serde_json::Value {
    let p = dir.join("summary.json");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The child of `yadefoam` a test kills, stops or corrupts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Victim {
    YadeWorker,
    PorousIcoFoam,
}

impl Victim {
    /// The program name `yadefoam` reports.
    pub fn program(self) -> &'static str {
        match self {
            Victim::YadeWorker => "yade-worker",
            Victim::PorousIcoFoam => "porousIcoFoam",
        }
    }

    /// `p` is the victim: the YADE worker, or the porousIcoFoam (the real solver or its
    /// stand-in `fault_foam_proxy.py`) of the stage folder `stage` (`openfoam-settle`,
    /// `openfoam-load`).
    pub fn matches(self, p: &Proc, stage: &str) -> bool {
        match self {
            Victim::YadeWorker => p.cmdline.contains("yade_worker.py"),
            Victim::PorousIcoFoam => {
                (p.comm == "porousIcoFoam" || p.cmdline.contains("fault_foam_proxy.py"))
                    && p.cmdline.contains(stage)
            }
        }
    }

    /// The victim's full log in the run folder `run` (porousIcoFoam: of `stage`).
    pub fn log(self, run: &Path, stage: &str) -> std::path::PathBuf {
        match self {
            Victim::YadeWorker => run.join("yade.log"),
            Victim::PorousIcoFoam => run.join(stage).join("log.porousIcoFoam"),
        }
    }
}

/// `yadefoam run upward_seepage ARGS --out RUN` started by a test, its stderr in a file,
/// ended with everything it started if the test fails half-way.
pub struct StartedRun {
    pub guard: KillOnDrop,
    /// PID of `yadefoam`.
    pub pid: i32,
    /// The run folder.
    pub run: std::path::PathBuf,
    stderr_path: std::path::PathBuf,
}

impl StartedRun {
    /// Start the run into `dir/run` (stderr in `dir/stderr.txt`).
    pub fn start(dir: &Path, args: &[&str]) -> StartedRun {
        let run = dir.join("run");
        let stderr_path = dir.join("stderr.txt");
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_yadefoam"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["run", "upward_seepage"])
            .args(args)
            .arg("--out")
            .arg(&run)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::fs::File::create(&stderr_path).unwrap())
            .spawn()
            .expect("start yadefoam");
        let pid = child.id() as i32;
        StartedRun {
            guard: KillOnDrop(child),
            pid,
            run,
            stderr_path,
        }
    }

    /// What `yadefoam` wrote to stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }

    /// Wait until `file` of the run folder has `rows` data rows; a panic with stderr when
    /// the run ends first or `timeout` passes.
    pub fn wait_rows(&mut self, file: &str, rows: usize, timeout: std::time::Duration) {
        let path = self.run.join(file);
        let t0 = std::time::Instant::now();
        while data_rows(&path) < rows {
            if let Some(s) = self.guard.0.try_wait().unwrap() {
                panic!(
                    "yadefoam ended ({s}) before {rows} rows of {file}:\n{}",
                    self.stderr()
                );
            }
            assert!(
                t0.elapsed() < timeout,
                "fewer than {rows} rows of {file} after {timeout:?}:\n{}",
                self.stderr()
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}
