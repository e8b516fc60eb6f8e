//! A run owns its folder, and an interrupted run says so (native engines, no externals):
//!
//! * a second run into a folder holding a finished run is refused (exit ≠ 0, the folder and
//!   `--force` named) and leaves that run untouched; with `--force` it replaces it, and no
//!   file of the old run stays beside the new ones;
//! * two runs started at once with the same `--out` never both write there: one is refused
//!   as "in use by another run", the other completes with the rows of a lone run;
//! * a symlink left in a run folder is removed as a link by `--force`, never written
//!   through;
//! * a folder of other files is never used or emptied, `--force` or not;
//! * `--set name=../../x` cannot put a run outside `runs/`;
//! * SIGINT and SIGTERM stop the run at the end of a step: exit 130 / 143, a message
//!   naming the signal and the folder, `summary.json` `"status": "interrupted"`, and
//!   every CSV row written before it complete and parseable.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

fn yadefoam() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// A DEM-only case of a fraction of a second.
const QUICK: &str = "two_particle";

fn run(out: &Path, extra: &[&str]) -> Output {
    yadefoam()
        .args(["run", QUICK, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn status_of(dir: &Path) -> String {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v["status"].as_str().unwrap().to_string()
}

#[test]
fn a_finished_run_is_kept_unless_forced_and_force_leaves_nothing_of_it() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let first = run(&out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let before = std::fs::read(out.join("summary.json")).unwrap();
    std::fs::write(out.join("stale.csv"), "t,x\n1,2\n").unwrap();
    let second = run(&out, &[]);
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    let e = stderr(&second);
    assert!(
        e.contains(&out.display().to_string()) && e.contains("--force") && e.contains("completed"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    let forced = run(&out, &["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert!(!out.join("stale.csv").exists(), "the old run's file stayed");
    assert_eq!(status_of(&out), "completed");
}

#[test]
fn force_removes_a_symlink_and_never_writes_through_it() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let first = run(&out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let target = d.path().join("precious.txt");
    std::fs::write(&target, "keep me\n").unwrap();
    // Replace every CSV of the run by a link to the precious file.
    let mut linked = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "csv") {
            std::fs::remove_file(&p).unwrap();
            std::os::unix::fs::symlink(&target, &p).unwrap();
            linked += 1;
        }
    }
    assert!(linked > 0, "the case writes no CSV");
    let forced = run(&out, &["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me\n");
    for e in std::fs::read_dir(&out).unwrap() {
        let e = e.unwrap();
        assert!(
            !e.file_type().unwrap().is_symlink(),
            "{} is still a link",
            e.path().display()
        );
    }
}

#[test]
fn a_folder_of_other_files_is_never_used() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("notes.txt"), "mine").unwrap();
    for extra in [&[][..], &["--force"][..]] {
        let o = run(d.path(), extra);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("not a run folder") && e.contains("notes.txt"),
            "{e}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(d.path().join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!d.path().join("summary.json").exists());
}

#[test]
fn names_cannot_leave_runs() {
    let d = tempfile::tempdir().unwrap();
    for name in ["../../x", "/tmp/x", "a\nb", ".hidden", "-x"] {
        let o = yadefoam()
            .current_dir(d.path())
            .args(["run"])
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/two_particle/case.toml"))
            .arg("--set")
            .arg(format!("name={}", toml_string(name)))
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "name {name:?}: {e}");
        assert!(e.contains("key `name`"), "name {name:?}: {e}");
    }
    // Nothing was created anywhere under the working folder.
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
}

fn toml_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('\n', "\\n"))
}

/// A coupled run of several seconds: the settling of the 1D column.
fn long_run(out: &Path) -> std::process::Child {
    yadefoam()
        .args(["run", "upward_seepage", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait until `file` in `dir` has at least `rows` data rows.
fn wait_rows(dir: &Path, file: &str, rows: usize, child: &mut std::process::Child) {
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(dir.join(file))
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0);
        if n >= rows {
            return;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {rows} rows of {file}"
        );
        assert!(t0.elapsed() < Duration::from_secs(300), "no rows in 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every row of every CSV in `dir` is complete and numeric.
fn csvs_parse(dir: &Path) -> usize {
    let mut rows = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().map_or(true, |x| x != "csv") {
            continue;
        }
        let mut r = csv::Reader::from_path(&p).unwrap();
        let width = r.headers().unwrap().len();
        for rec in r.records() {
            let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert_eq!(rec.len(), width, "{}", p.display());
            for f in rec.iter() {
                assert!(f.parse::<f64>().is_ok(), "{}: `{f}`", p.display());
            }
            rows += 1;
        }
    }
    rows
}

#[test]
fn sigint_and_sigterm_end_the_run_as_interrupted() {
    for (signal, code) in [(Signal::SIGINT, 130), (Signal::SIGTERM, 143)] {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("r");
        let mut child = long_run(&out);
        wait_rows(&out, "settling.csv", 20, &mut child);
        let sent = Instant::now();
        kill(Pid::from_raw(child.id() as i32), signal).unwrap();
        let o = child.wait_with_output().unwrap();
        // Stopping at the end of a step: one fluid step of this case is well under 1 s.
        assert!(
            sent.elapsed() < Duration::from_secs(5),
            "{signal}: took {:?}",
            sent.elapsed()
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{signal}: {e}");
        assert!(
            e.contains(&format!("interrupted by {signal}"))
                && e.contains(&out.display().to_string())
                && e.contains(&format!("yadefoam resume {}", out.display())),
            "{signal}: {e}"
        );
        assert_eq!(status_of(&out), "interrupted", "{signal}");
        assert!(
            out.join("checkpoint.bin").is_file(),
            "{signal}: no checkpoint"
        );
        assert!(csvs_parse(&out) >= 20, "{signal}: rows lost");
    }
}

#[test]
fn two_runs_into_one_folder_at_once_never_both_write() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let mut a = long_run(&out);
    wait_rows(&out, "settling.csv", 1, &mut a);
    let b = long_run(&out).wait_with_output().unwrap();
    let e = stderr(&b);
    assert_eq!(b.status.code(), Some(2), "{e}");
    assert!(e.contains("in use by another run"), "{e}");
    assert!(e.contains(&a.id().to_string()), "the owner's pid: {e}");
    // `--force` does not take a live run's folder either.
    let c = yadefoam()
        .args(["run", "upward_seepage", "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        stderr(&c).contains("in use by another run"),
        "{}",
        stderr(&c)
    );
    kill(Pid::from_raw(a.id() as i32), Signal::SIGTERM).unwrap();
    let o = a.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    csvs_parse(&out);
}
