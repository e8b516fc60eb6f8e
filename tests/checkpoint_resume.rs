//! Checkpoints and `yadefoam resume` on every engine combination: a run stopped (SIGINT,
//! or SIGKILL after a periodic checkpoint) and resumed writes the files and the
//! `summary.json` results of the same run never stopped; a checkpoint that is corrupt, of
//! another format or of a changed case is refused. The porousIcoFoam and YADE tests run for
//! real when CI=true (a failure if a program is missing) and skip loudly without them
//! otherwise.
//!
//! Tolerance on the native DEM, with either fluid engine: none. The engines are
//! deterministic and a checkpoint keeps every f64 bit (porousIcoFoam's fields travel as
//! binary f64 too), so anything but identical bytes is a defect.
//!
//! On YADE the checkpoint is YADE's own binary scene (every f64 exact, the shear-force
//! history of each contact included). What YADE does not save is its collider's sorted
//! bounds and the pairs it has yet to confirm: after a load the collider rebuilds them and
//! finds new contacts in another order, so the force sums of a sphere with three or more
//! contacts may round differently (one ulp) and the runs part at rounding level. A single
//! file column (at most two contacts per sphere: a sum of two is the same either way) stays
//! byte-identical; a packed bed agrees to 1e-6 relative plus 1e-6 absolute (SI units: Pa,
//! m, N; 1e-3 of a grain diameter, 1e-7 of the bed's pressure drop) — measured, the largest
//! difference after 10 ms is 8e-9 relative (the pressure drop), while a lost contact
//! history or a misplaced particle changes forces and pressures at the 1e-3 to 1 level.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

fn yadefoam() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_yadefoam"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Kills the child if the test fails half-way.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn run_args(case: &str, sets: &[&str], out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), case.into()];
    for s in sets {
        a.push("--set".into());
        a.push((*s).into());
    }
    a.push("--out".into());
    a.push(out.display().to_string());
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn output(args: &[String]) -> Output {
    yadefoam()
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("start yadefoam")
}

use common::text;

/// Start `args` and stop it with `signal` after `delay`; its exit status code and stderr
/// (`None` if it had finished before the signal).
fn stop_after(args: &[String], delay: Duration, signal: Signal) -> (Option<i32>, String, bool) {
    stop_when(args, signal, |t0| t0.elapsed() >= delay)
}

/// Start `args` and send `signal` once the run folder `dir` holds `bytes` of output (its
/// files as [`files`] lists them): a stop placed by the run's progress, not by the clock,
/// so a slow or busy machine moves it in wall time only. Gives up after 300 s.
fn stop_at_output(
    args: &[String],
    dir: &Path,
    bytes: u64,
    signal: Signal,
) -> (Option<i32>, String, bool) {
    stop_when(args, signal, |t0| {
        assert!(t0.elapsed() < Duration::from_secs(300), "no progress");
        output_bytes(dir) >= bytes
    })
}

/// Start `args` and send `signal` when `now` says so (it gets the start instant); the
/// third value is true when the run ended by itself first.
fn stop_when(
    args: &[String],
    signal: Signal,
    mut now: impl FnMut(Instant) -> bool,
) -> (Option<i32>, String, bool) {
    let err = tempfile::NamedTempFile::new().unwrap();
    let child = yadefoam()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err.reopen().unwrap())
        .spawn()
        .expect("start yadefoam");
    let mut g = Guard(child);
    let t0 = Instant::now();
    let mut finished = false;
    while !now(t0) {
        if g.0.try_wait().unwrap().is_some() {
            finished = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    if !finished {
        kill(Pid::from_raw(g.0.id() as i32), signal).unwrap();
    }
    let status = g.0.wait().unwrap();
    let stderr = std::fs::read_to_string(err.path()).unwrap_or_default();
    (status.code(), stderr, finished)
}

/// Whether the entry `name` of a run folder (a folder when `dir`) is among what [`files`]
/// compares: every file but the lock, the summary and the checkpoint, and every folder
/// but the fluid solver's case folders (its own: a resumed stage continues in a fresh
/// one; its fields come back to the run through the compared files).
fn compared(name: &str, dir: bool) -> bool {
    if dir {
        !name.starts_with("openfoam-")
    } else {
        ![".yadefoam.lock", "summary.json", "checkpoint.bin"].contains(&name)
    }
}

/// The bytes of the files [`files`] compares (0 before the folder exists), read while the
/// run writes: a file or folder that goes away between the listing and its reading (a
/// file written under a temporary name and renamed) counts 0, not as an error.
fn output_bytes(dir: &Path) -> u64 {
    fn walk(d: &Path) -> u64 {
        let Ok(entries) = std::fs::read_dir(d) else {
            return 0;
        };
        let mut sum = 0;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Ok(meta) = std::fs::metadata(e.path()) else {
                continue;
            };
            if !compared(&name, meta.is_dir()) {
                continue;
            }
            sum += if meta.is_dir() {
                walk(&e.path())
            } else {
                meta.len()
            };
        }
        sum
    }
    walk(dir)
}

/// Every file of a run folder that [`compared`] keeps, with its bytes.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        let mut entries: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap()).collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if !compared(&name, p.is_dir()) {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push((
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out
}

fn summary(dir: &Path) -> serde_json::Value {
    let p = dir.join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// `b` holds exactly the files of `a`, byte for byte, and the same results and step counts.
fn assert_same_run(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "the two runs wrote different files");
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        if x != y {
            let first = x
                .iter()
                .zip(y)
                .position(|(p, q)| p != q)
                .unwrap_or(x.len().min(y.len()));
            panic!(
                "{} differs from byte {first} ({} vs {} bytes):\n{}\nvs\n{}",
                name.display(),
                x.len(),
                y.len(),
                String::from_utf8_lossy(&x[first.saturating_sub(200)..(first + 200).min(x.len())]),
                String::from_utf8_lossy(&y[first.saturating_sub(200)..(first + 200).min(y.len())]),
            );
        }
    }
    let (mut sa, mut sb) = (summary(a), summary(b));
    assert_eq!(sb["status"], "completed", "{sb}");
    // Where the engines ran (`results.lock_step`: their CPUs) is not a result of the
    // physics; `yadefoam compare` leaves it out too.
    for s in [&mut sa, &mut sb] {
        if let Some(r) = s["results"].as_object_mut() {
            r.remove("lock_step");
        }
    }
    for key in [
        "results",
        "dem_steps",
        "fluid_steps",
        "parameters",
        "derived",
    ] {
        assert_eq!(sa[key], sb[key], "summary.json `{key}` differs");
    }
    assert!(
        !b.join("checkpoint.bin").exists(),
        "a completed run keeps no checkpoint"
    );
}

/// The acceptance of checkpoint/resume: the native seepage column interrupted with SIGINT
/// and resumed three times, then to its end, equals the run never interrupted.
#[test]
fn seepage_interrupted_three_times_equals_an_uninterrupted_run() {
    interrupted_three_times(&["run.duration=0.15"], &[]);
}

/// The same with porousIcoFoam as the fluid engine: its state between two steps (U, p and
/// φ with their patch values, its time and time index) comes back through the SAVE/SNAP
/// and LOAD frames as binary f64, so the tolerance is again none: the same bytes.
#[test]
fn native_openfoam_seepage_interrupted_three_times_equals_an_uninterrupted_run() {
    if !common::openfoam() {
        return;
    }
    interrupted_three_times(&["run.duration=0.03"], &["--cfd", "openfoam"]);
}

/// YADE with porousIcoFoam: YADE's own binary scene and the worker's state (SAVE/LOAD),
/// the fluid fields as above. The single-file column keeps at most two contacts per sphere,
/// so YADE's force sums do not depend on the order in which a reloaded collider finds the
/// contacts: the same bytes again (module documentation).
#[test]
fn yade_openfoam_seepage_interrupted_three_times_equals_an_uninterrupted_run() {
    if !common::yade_and_openfoam() {
        return;
    }
    interrupted_three_times(
        &[
            "settle.tolerance=1e-2",
            "settle.fluid_force_tolerance=0.5",
            "run.duration=0.01",
        ],
        &["--dem", "yade", "--cfd", "openfoam"],
    );
}

/// SIGINT while the YADE worker is still importing YADE and building its scene: the start-up
/// finishes, the run stops at its first step with a checkpoint (exit 130, "interrupted"),
/// and the resumed run is the whole run byte for byte. (Before, the wait for the worker's
/// first frame gave up and the run was reported failed, exit 2, with nothing to resume.)
#[test]
fn a_signal_during_the_engines_start_up_stops_at_the_first_step_with_a_checkpoint() {
    if !common::yade() {
        return;
    }
    let sets = [
        "settle.tolerance=1e-2",
        "settle.fluid_force_tolerance=0.5",
        "run.duration=0.002",
    ];
    let engines = ["--dem", "yade"];
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = output(&run_args("upward_seepage", &sets, &whole, &engines));
    assert!(o.status.success(), "{}", text(&o));
    let parts = dir.path().join("parts");
    // The worker takes about a second to import YADE; the CLI installs its handlers within
    // milliseconds.
    let (code, stderr, finished) = stop_after(
        &run_args("upward_seepage", &sets, &parts, &engines),
        Duration::from_millis(300),
        Signal::SIGINT,
    );
    assert!(!finished, "the run ended before the signal");
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("checkpoint written"), "{stderr}");
    assert_eq!(summary(&parts)["status"], "interrupted");
    let o = output(&["resume".into(), parts.display().to_string()]);
    assert!(o.status.success(), "{}", text(&o));
    assert_same_run(&whole, &parts);
}

/// A packed bed on YADE (240 frictional spheres, up to six contacts each), killed after a
/// checkpoint of its loading stage and resumed: the same files, steps and results to the
/// tolerance of the module documentation (1e-6 relative + 1e-6 absolute), checked by
/// `yadefoam compare`.
#[test]
fn yade_packed_bed_killed_after_a_checkpoint_resumes_to_rounding() {
    if !common::yade() {
        return;
    }
    yade_killed_after_a_checkpoint_resumes_to_rounding(
        "packed_bed_2d",
        &["settle.tolerance=1e-3", "run.duration=0.01"],
        "0.004s-sim",
    );
}

/// 400 spheres of 400 radius classes with the macro–micro stiffness rule: YADE's pair
/// table is too large to build up front, so the worker registers class pairs as the
/// collider meets them. A resumed worker must hand YADE every pair registered before the
/// checkpoint again (its MatchMakers keep only their last update through a save): before
/// that, the first contact of an earlier pair had a NaN stiffness and the run diverged.
#[test]
fn yade_pairs_registered_while_running_survive_a_resume() {
    if !common::yade() {
        return;
    }
    yade_killed_after_a_checkpoint_resumes_to_rounding(
        "random_box",
        &[
            "dem.particles.random.0.count=400",
            "dem.contact.stiffness=macro_micro",
            "dem.materials.0.young=1e6",
            "dem.materials.0.poisson=0.25",
            "run.duration=0.03",
        ],
        "0.015s-sim",
    );
}

/// `case` with `sets` on YADE run whole, and killed after its first checkpoint (`cadence`)
/// and resumed: the same files, steps and results to 1e-6 relative + 1e-6 absolute
/// (`yadefoam compare`, whose failing cases tests/compare_runs.rs covers).
fn yade_killed_after_a_checkpoint_resumes_to_rounding(case: &str, sets: &[&str], cadence: &str) {
    let engines = ["--dem", "yade"];
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = output(&run_args(case, sets, &whole, &engines));
    assert!(o.status.success(), "{}", text(&o));
    let parts = dir.path().join("parts");
    let mut extra = vec!["--checkpoint-every", cadence];
    extra.extend_from_slice(&engines);
    kill_after_first_checkpoint(&run_args(case, sets, &parts, &extra), &parts);
    let o = output(&["resume".into(), parts.display().to_string()]);
    assert!(o.status.success(), "{}", text(&o));
    let names = |d: &Path| files(d).into_iter().map(|f| f.0).collect::<Vec<_>>();
    assert_eq!(
        names(&whole),
        names(&parts),
        "the two runs wrote different files"
    );
    let (a, b) = (summary(&whole), summary(&parts));
    assert_eq!(b["status"], "completed", "{b}");
    for key in ["dem_steps", "fluid_steps", "parameters"] {
        assert_eq!(a[key], b[key], "summary.json `{key}` differs");
    }
    let args: Vec<String> = ["compare", "--rtol", "1e-6", "--atol", "1e-6"]
        .iter()
        .map(|s| s.to_string())
        .chain([parts.display().to_string(), whole.display().to_string()])
        .collect();
    let o = output(&args);
    assert!(o.status.success(), "resumed against whole:\n{}", text(&o));
}

/// Start `args` (with a checkpoint cadence), SIGKILL it once its first checkpoint is on
/// disk and a few more steps are done (a crash: no final checkpoint, `summary.json` left
/// "running", rows beyond the checkpoint on disk).
fn kill_after_first_checkpoint(args: &[String], run: &Path) {
    let child = yadefoam()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut g = Guard(child);
    let cp = run.join("checkpoint.bin");
    let t0 = Instant::now();
    loop {
        if cp.exists() {
            std::thread::sleep(Duration::from_millis(30));
            break;
        }
        if let Some(s) = g.0.try_wait().unwrap() {
            panic!("the run ended ({s}) before its first checkpoint");
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = g.0.kill();
    let _ = g.0.wait();
    // Killed mid-run, or (a short run) done just before the kill landed.
    let status = summary(run)["status"].clone();
    assert!(
        status == "running" || status == "completed",
        "status {status} after SIGKILL"
    );
}

/// Run the seepage column with `sets` and `engines` once whole and once stopped by SIGINT
/// and resumed up to three times; the two must be the same.
fn interrupted_three_times(sets: &[&str], engines: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = output(&run_args("upward_seepage", sets, &whole, engines));
    assert!(o.status.success(), "{}", text(&o));
    let total = output_bytes(&whole);
    let parts = dir.path().join("parts");
    let mut args = run_args("upward_seepage", sets, &parts, engines);
    let mut interrupts = 0;
    for k in 0..3 {
        // At a quarter, a half and three quarters of the whole run's output: the stops fall
        // in settling and loading whatever the machine's speed.
        let share = total * (k + 1) / 4;
        let (code, stderr, finished) = stop_at_output(&args, &parts, share, Signal::SIGINT);
        if finished {
            assert_eq!(code, Some(0), "attempt {k}: {stderr}");
            break;
        }
        assert_eq!(
            code,
            Some(130),
            "attempt {k}: SIGINT is exit 130:\n{stderr}"
        );
        assert!(
            stderr.contains("checkpoint written") && stderr.contains("yadefoam resume"),
            "attempt {k}: the message says how to go on:\n{stderr}"
        );
        assert_eq!(summary(&parts)["status"], "interrupted");
        interrupts += 1;
        args = vec!["resume".into(), parts.display().to_string()];
    }
    assert_eq!(interrupts, 3, "only {interrupts} interrupts landed");
    if summary(&parts)["status"] != "completed" {
        let o = output(&args);
        assert!(o.status.success(), "{}", text(&o));
    }
    assert_same_run(&whole, &parts);
}

/// Start `args` with a simulated-time cadence, SIGKILL it once its first checkpoint is on
/// disk (a crash: no final checkpoint, `summary.json` left "running", rows beyond the
/// checkpoint on disk), resume it and compare with the run never stopped.
fn killed_after_a_checkpoint_equals_whole(case: &str, sets: &[&str], cadence: &str) {
    killed_after_a_checkpoint_equals_whole_on(case, sets, cadence, &[]);
}

/// [`killed_after_a_checkpoint_equals_whole`] on the engines `engines` (`--cfd openfoam`).
fn killed_after_a_checkpoint_equals_whole_on(
    case: &str,
    sets: &[&str],
    cadence: &str,
    engines: &[&str],
) {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = output(&run_args(case, sets, &whole, engines));
    assert!(o.status.success(), "{}", text(&o));
    let parts = dir.path().join("parts");
    let mut extra = vec!["--checkpoint-every", cadence];
    extra.extend_from_slice(engines);
    kill_after_first_checkpoint(&run_args(case, sets, &parts, &extra), &parts);
    if summary(&parts)["status"] != "completed" {
        let o = output(&["resume".into(), parts.display().to_string()]);
        assert!(o.status.success(), "{case}: {}", text(&o));
    }
    assert_same_run(&whole, &parts);
}

/// A head schedule (levels, the steadiness history), the exit-gradient, discharge,
/// series and ParaView observers.
#[test]
fn sheet_pile_killed_after_a_checkpoint_resumes_exactly() {
    killed_after_a_checkpoint_equals_whole(
        "sheet_pile",
        &[
            "head.pressures=[200.0, 300.0]",
            "head.min_time=0.002",
            "head.max_time=0.004",
            "observe.vtk.interval=100",
        ],
        "0.003s-sim",
    );
}

/// The fluidization curve (`bed`) with an inlet ramp.
#[test]
fn fluidized_bed_killed_after_a_checkpoint_resumes_exactly() {
    let mut sets = yadefoam::verify::fluidized_bed::ci_sets();
    sets.retain(|s| !s.starts_with("inlet.ramp.duration") && !s.starts_with("run.duration"));
    sets.push("inlet.ramp.duration=0.05".into());
    sets.push("run.duration=0.06".into());
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    killed_after_a_checkpoint_equals_whole("fluidized_bed", &sets, "0.02s-sim");
}

/// porousIcoFoam killed with `yadefoam` after a periodic checkpoint: the resumed run starts
/// a fresh solver, hands it the checkpointed fields (LOAD) and continues exactly.
#[test]
fn native_openfoam_killed_after_a_checkpoint_resumes_exactly() {
    if !common::openfoam() {
        return;
    }
    killed_after_a_checkpoint_equals_whole_on(
        "upward_seepage",
        &["run.duration=0.03"],
        "0.15s-sim",
        &["--cfd", "openfoam"],
    );
}

/// The wall-clock cadence, on the seepage column at its full length (a few seconds).
#[test]
fn seepage_killed_after_a_wall_clock_checkpoint_resumes_exactly() {
    killed_after_a_checkpoint_equals_whole("upward_seepage", &[], "0.5s");
}

/// Dry DEM: trajectories and the bounce events of a falling sphere; contact forces of two
/// particles.
#[test]
fn dry_cases_killed_after_a_checkpoint_resume_exactly() {
    killed_after_a_checkpoint_equals_whole("free_fall", &[], "0.05s-sim");
    killed_after_a_checkpoint_equals_whole("two_particle", &[], "0.001s-sim");
}

fn interrupted_run(dir: &Path) -> PathBuf {
    let run = dir.join("run");
    let args = run_args("upward_seepage", &["run.duration=0.15"], &run, &[]);
    let (code, stderr, finished) = stop_after(&args, Duration::from_millis(400), Signal::SIGINT);
    assert!(!finished && code == Some(130), "{stderr}");
    assert!(run.join("checkpoint.bin").is_file());
    run
}

fn resume_refused(run: &Path, expect: &[&str]) {
    let o = output(&["resume".into(), run.display().to_string()]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    for e in expect {
        assert!(t.contains(e), "expected `{e}` in:\n{t}");
    }
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = interrupted_run(dir.path());
    let cp = run.join("checkpoint.bin");
    let good = std::fs::read(&cp).unwrap();
    // One flipped bit in the payload.
    let mut bad = good.clone();
    let at = bad.len() - 100;
    bad[at] ^= 0x10;
    std::fs::write(&cp, &bad).unwrap();
    resume_refused(&run, &["checkpoint.bin is corrupt", "CRC-32"]);
    // Cut short.
    std::fs::write(&cp, &good[..good.len() / 2]).unwrap();
    resume_refused(&run, &["is corrupt"]);
    // Another format.
    let mut other = good.clone();
    other[20] = 99;
    std::fs::write(&cp, &other).unwrap();
    resume_refused(&run, &["checkpoint format 99"]);
    // Not a checkpoint.
    std::fs::write(&cp, b"hello").unwrap();
    resume_refused(&run, &["is not a yadefoam checkpoint"]);
    // Gone.
    std::fs::remove_file(&cp).unwrap();
    resume_refused(&run, &["has no checkpoint"]);
    // Back, and the run goes on.
    std::fs::write(&cp, &good).unwrap();
    let o = output(&["resume".into(), run.display().to_string()]);
    assert!(o.status.success(), "{}", text(&o));
    // A completed run has nothing to resume.
    resume_refused(&run, &["completed"]);
    // No such folder.
    resume_refused(&dir.path().join("nowhere"), &["does not exist"]);
}

#[test]
fn a_changed_case_or_truncated_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // A copy of the case, so that it can be changed.
    let case = dir.path().join("case.toml");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/upward_seepage/case.toml");
    std::fs::copy(&src, &case).unwrap();
    let run = dir.path().join("run");
    let args = run_args(case.to_str().unwrap(), &["run.duration=0.15"], &run, &[]);
    let (code, stderr, _) = stop_after(&args, Duration::from_millis(400), Signal::SIGINT);
    assert_eq!(code, Some(130), "{stderr}");
    let original = std::fs::read_to_string(&case).unwrap();
    std::fs::write(&case, original.replace("dt = 1.0e-5", "dt = 0.9e-5")).unwrap();
    resume_refused(&run, &["belongs to another case", "dem.dt"]);
    std::fs::write(&case, &original).unwrap();
    // An output file shorter than at the checkpoint.
    let series = run.join("settling.csv");
    let len = std::fs::metadata(&series).unwrap().len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&series)
        .unwrap();
    f.set_len(len / 2).unwrap();
    resume_refused(&run, &["settling.csv", "fewer than"]);
}

#[test]
fn cadences_are_checked_before_anything_starts() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, expect) in [
        (
            vec!["--checkpoint-every", "30"],
            "give a duration with its unit",
        ),
        (vec!["--checkpoint-every", "-5s"], "positive and finite"),
        (
            vec!["--checkpoint-every", "0s-sim", "--dem", "yade"],
            "positive and finite",
        ),
    ] {
        let out = dir.path().join("never");
        let o = output(&run_args("upward_seepage", &[], &out, &extra));
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {t}");
        assert!(t.contains(expect), "{extra:?}: {t}");
        assert!(!out.exists(), "{extra:?}: a refused run created its folder");
    }
}
