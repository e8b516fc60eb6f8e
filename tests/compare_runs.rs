//! `yadefoam compare RUN_A RUN_B` on small hand-written run folders: completed runs that
//! agree exit 0, a real difference exits 1, and anything that is not a like-for-like
//! comparison of two completed runs (an interrupted run, a damaged summary.json, a
//! truncated or one-sided CSV, a half-written row, a bad tolerance, a --tol naming nothing)
//! is a failure naming the problem, never "all quantities agree".

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::json;

fn yadefoam() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yadefoam"))
}

/// A run folder `dir/name` with a summary.json of `status` and the given CSV files.
fn run_folder(dir: &Path, name: &str, status: &str, csvs: &[(&str, String)]) -> PathBuf {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    let summary = json!({
        "case": "synthetic",
        "status": status,
        "backends": { "dem": "native", "cfd": "none" },
        "parameters": {},
        "derived": {},
        "results": { "final_z": 0.125, "bounces": 3, "settled": true },
        "wall_time_s": 0.5,
        "dem_steps": 1000,
        "fluid_steps": 0,
        "particles": 1,
    });
    std::fs::write(
        d.join("summary.json"),
        serde_json::to_string_pretty(&summary).unwrap() + "\n",
    )
    .unwrap();
    for (file, text) in csvs {
        std::fs::write(d.join(file), text).unwrap();
    }
    d
}

/// A CSV as `SeriesWriter` writes it: header, then rows of `{:e}` numbers.
fn csv(header: &str, rows: impl IntoIterator<Item = Vec<f64>>) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        let fields: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
        s += &fields.join(",");
        s.push('\n');
    }
    s
}

/// `a.csv`: a time series t, x, y of `n` rows at dt = 0.01.
fn series(n: usize) -> String {
    csv(
        "t,x,y",
        (0..n).map(|i| {
            let t = i as f64 * 0.01;
            vec![t, (3.0 * t).sin(), 1.0 + t * t]
        }),
    )
}

/// `b.csv`: profiles t, z, p whose first column repeats (compared row by row).
fn profiles(times: usize) -> String {
    csv(
        "t,z,p",
        (0..times).flat_map(|k| {
            (0..3).map(move |j| {
                let (t, z) = (k as f64 * 0.5, j as f64 * 0.1);
                vec![t, z, 1e4 * (1.0 - z) * (1.0 + t)]
            })
        }),
    )
}

fn standard() -> Vec<(&'static str, String)> {
    vec![("a.csv", series(240)), ("b.csv", profiles(4))]
}

fn compare(a: &Path, b: &Path, extra: &[&str]) -> Output {
    yadefoam()
        .arg("compare")
        .arg(a)
        .arg(b)
        .args(extra)
        .output()
        .unwrap()
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Exit code `code`, no panic, and `expect` in stdout (exit 1) or stderr (exit 2).
fn check(out: &Output, code: i32, expect: &[&str], what: &str) {
    let (stdout, stderr) = text(out);
    assert_eq!(
        out.status.code(),
        Some(code),
        "{what}: exit code\nstdout:\n{stdout}\nstderr:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{what}: panicked:\n{stderr}");
    let shown = if code == 2 { &stderr } else { &stdout };
    for e in expect {
        assert!(
            shown.contains(e),
            "{what}: expected `{e}` in:\n{shown}\n(stdout:\n{stdout})"
        );
    }
    assert!(
        code == 0 || !stdout.contains("quantities agree"),
        "{what}: claims agreement:\n{stdout}"
    );
}

#[test]
fn identical_completed_runs_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_folder(tmp.path(), "A", "completed", &standard());
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    let out = compare(&a, &b, &[]);
    check(&out, 0, &[], "identical runs");
    let (stdout, _) = text(&out);
    // a.csv: x, y; b.csv: t, z, p; summary.json: 3 results.
    assert!(stdout.contains("all 8 quantities agree"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    // Another sampling of the same time range is compared by interpolation and agrees.
    let fine = csv(
        "t,x,y",
        (0..479).map(|i| {
            let t = i as f64 * 0.005;
            vec![t, (3.0 * t).sin(), 1.0 + t * t]
        }),
    );
    let c = run_folder(
        tmp.path(),
        "C",
        "completed",
        &[("a.csv", fine), ("b.csv", profiles(4))],
    );
    let out = compare(&a, &c, &["--rtol", "1e-3", "--atol", "1e-4"]);
    check(&out, 0, &[], "resampled run");
}

#[test]
fn a_real_difference_exits_1() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_folder(tmp.path(), "A", "completed", &standard());
    let perturbed = csv(
        "t,x,y",
        (0..240).map(|i| {
            let t = i as f64 * 0.01;
            vec![t, (3.0 * t).sin() * (1.0 + 1e-3), 1.0 + t * t]
        }),
    );
    let b = run_folder(
        tmp.path(),
        "B",
        "completed",
        &[("a.csv", perturbed), ("b.csv", profiles(4))],
    );
    let out = compare(&a, &b, &[]);
    check(&out, 1, &["1 of 8 quantities differ"], "perturbed x");
    let (stdout, _) = text(&out);
    let line = stdout.lines().find(|l| l.starts_with("a.csv:x")).unwrap();
    assert!(line.contains("FAIL"), "{stdout}");
    let line = stdout.lines().find(|l| l.starts_with("a.csv:y")).unwrap();
    assert!(line.contains("PASS"), "{stdout}");
    // A per-quantity tolerance covers it.
    let out = compare(&a, &b, &["--tol", "a.csv:x=1e-2"]);
    check(&out, 0, &[], "perturbed x within --tol");
    // The key column of a row-by-row file is compared too.
    let shifted = profiles(4).replacen("\n5e-1,", "\n6e-1,", 1);
    let c = run_folder(
        tmp.path(),
        "C",
        "completed",
        &[("a.csv", series(240)), ("b.csv", shifted)],
    );
    let out = compare(&a, &c, &[]);
    check(
        &out,
        1,
        &["1 of 8 quantities differ"],
        "shifted profile time",
    );
    let (stdout, _) = text(&out);
    let line = stdout.lines().find(|l| l.starts_with("b.csv:t")).unwrap();
    assert!(line.contains("FAIL"), "{stdout}");
}

#[test]
fn an_incomplete_run_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    for status in ["running", "failed", "interrupted"] {
        // Interrupted halfway: half the rows, every row it has agreeing with B.
        let a = run_folder(
            tmp.path(),
            &format!("A-{status}"),
            status,
            &[("a.csv", series(120)), ("b.csv", profiles(2))],
        );
        let expect = format!(
            "{}: status is `{status}`: the run did not complete (",
            a.join("summary.json").display()
        );
        let out = compare(&a, &b, &[]);
        check(
            &out,
            2,
            &[&expect, "); compare completed runs"],
            &format!("A {status}"),
        );
        if status == "running" {
            check(&out, 2, &["(interrupted or still running)"], "A running");
        }
        // Either side.
        let expect = format!("{}: status is `{status}`", a.join("summary.json").display());
        check(&compare(&b, &a, &[]), 2, &[&expect], &format!("B {status}"));
    }
}

#[test]
fn a_missing_or_damaged_summary_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    let a = run_folder(tmp.path(), "A", "completed", &standard());
    let summary = a.join("summary.json");
    let whole = std::fs::read_to_string(&summary).unwrap();
    std::fs::remove_file(&summary).unwrap();
    let name = summary.display().to_string();
    check(
        &compare(&a, &b, &[]),
        2,
        &[&format!("{name}: missing")],
        "no summary.json",
    );
    check(
        &compare(&b, &a, &[]),
        2,
        &[&format!("{name}: missing")],
        "no summary.json in B",
    );
    // Half-written.
    std::fs::write(&summary, &whole[..whole.len() / 2]).unwrap();
    check(
        &compare(&a, &b, &[]),
        2,
        &[&format!("{name}: not valid JSON")],
        "half a summary.json",
    );
    std::fs::write(&summary, "").unwrap();
    check(
        &compare(&a, &b, &[]),
        2,
        &[&format!("{name}: not valid JSON")],
        "empty summary.json",
    );
    // JSON, but not a run's summary.
    std::fs::write(&summary, "[1, 2, 3]\n").unwrap();
    check(
        &compare(&a, &b, &[]),
        2,
        &[&format!("{name}: no `status`")],
        "a JSON array",
    );
    // Not a folder at all.
    let nowhere = tmp.path().join("nowhere");
    check(
        &compare(&nowhere, &b, &[]),
        2,
        &[&format!("{}: not a folder", nowhere.display())],
        "no such folder",
    );
}

#[test]
fn a_truncated_time_series_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let full = run_folder(tmp.path(), "full", "completed", &standard());
    let short = run_folder(
        tmp.path(),
        "short",
        "completed",
        &[("a.csv", series(120)), ("b.csv", profiles(4))],
    );
    for (a, b, who) in [(&short, &full, "A"), (&full, &short, "B")] {
        let out = compare(a, b, &[]);
        check(
            &out,
            1,
            &[&format!("{who} ends early"), "rows "],
            &format!("{who} truncated"),
        );
        let (stdout, _) = text(&out);
        let line = stdout.lines().find(|l| l.starts_with("a.csv ")).unwrap();
        assert!(line.contains("FAIL"), "{stdout}");
        let rows = if who == "A" {
            "120 vs 240"
        } else {
            "240 vs 120"
        };
        assert!(line.contains(rows), "{line}");
    }
    // One row short is a truncation too.
    let one = run_folder(
        tmp.path(),
        "one",
        "completed",
        &[("a.csv", series(239)), ("b.csv", profiles(4))],
    );
    check(
        &compare(&one, &full, &[]),
        1,
        &["A ends early", "rows 239 vs 240"],
        "one row short",
    );
    // Header only against rows.
    let empty = run_folder(
        tmp.path(),
        "empty",
        "completed",
        &[("a.csv", series(0)), ("b.csv", profiles(4))],
    );
    check(
        &compare(&empty, &full, &[]),
        1,
        &["rows 0 vs 240"],
        "no rows",
    );
}

#[test]
fn a_truncated_row_by_row_series_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let full = run_folder(tmp.path(), "full", "completed", &standard());
    let short = run_folder(
        tmp.path(),
        "short",
        "completed",
        &[("a.csv", series(240)), ("b.csv", profiles(2))],
    );
    let out = compare(&short, &full, &[]);
    check(
        &out,
        1,
        &["rows 6 vs 12: A has fewer"],
        "A profiles truncated",
    );
    let (stdout, _) = text(&out);
    let line = stdout.lines().find(|l| l.starts_with("b.csv ")).unwrap();
    assert!(line.contains("FAIL"), "{stdout}");
    check(
        &compare(&full, &short, &[]),
        1,
        &["rows 12 vs 6: B has fewer"],
        "B profiles truncated",
    );
}

#[test]
fn a_file_or_column_in_one_run_only_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let both = run_folder(tmp.path(), "both", "completed", &standard());
    let only_a = run_folder(tmp.path(), "only_a", "completed", &[("a.csv", series(240))]);
    check(
        &compare(&both, &only_a, &[]),
        1,
        &["b.csv", "file only in A (missing in B)"],
        "file missing in B",
    );
    check(
        &compare(&only_a, &both, &[]),
        1,
        &["file only in B (missing in A)"],
        "file missing in A",
    );
    let fewer_columns = csv(
        "t,x",
        (0..240).map(|i| {
            let t = i as f64 * 0.01;
            vec![t, (3.0 * t).sin()]
        }),
    );
    let no_y = run_folder(
        tmp.path(),
        "no_y",
        "completed",
        &[("a.csv", fewer_columns), ("b.csv", profiles(4))],
    );
    let out = compare(&both, &no_y, &[]);
    check(&out, 1, &["column only in A"], "column missing in B");
    let (stdout, _) = text(&out);
    let line = stdout.lines().find(|l| l.starts_with("a.csv:y")).unwrap();
    assert!(line.contains("FAIL"), "{stdout}");
    check(
        &compare(&no_y, &both, &[]),
        1,
        &["column only in B"],
        "column missing in A",
    );
}

#[test]
fn a_half_written_last_row_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    let whole = series(240);
    let last = whole.trim_end().rsplit('\n').next().unwrap().to_string();
    let head = &whole[..whole.len() - last.len() - 1];
    // Cut inside a number, after a separator, and where the cut still reads as a number.
    let comma = last.find(',').unwrap();
    let second = last[comma + 1..].find(',').unwrap() + comma + 1;
    for cut in [&last[..comma], &last[..comma + 1], &last[..second + 2]] {
        let a = run_folder(
            tmp.path(),
            "A",
            "completed",
            &[("a.csv", format!("{head}{cut}")), ("b.csv", profiles(4))],
        );
        let file = a.join("a.csv").display().to_string();
        check(
            &compare(&a, &b, &[]),
            2,
            &[&file, "row 240 (line 241)", "mid-row"],
            &format!("last row cut to `{cut}`"),
        );
    }
    // A damaged row anywhere else names its row too.
    let a = run_folder(
        tmp.path(),
        "A",
        "completed",
        &[
            ("a.csv", whole.replacen("\n1e-2,", "\n1e-2,oops,", 1)),
            ("b.csv", profiles(4)),
        ],
    );
    check(
        &compare(&a, &b, &[]),
        2,
        &["a.csv: row 2 (line 3) has 4 fields, the header 3"],
        "extra field",
    );
}

#[test]
fn bad_tolerances_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_folder(tmp.path(), "A", "completed", &standard());
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    for args in [
        &["--rtol", "nan"][..],
        &["--rtol=-1"],
        &["--rtol", "-1"],
        &["--rtol", "inf"],
        &["--atol", "nan"],
        &["--atol=-0.5"],
        &["--atol", "-1e-9"],
        &["--rtol", "-inf"],
    ] {
        let option = args[0].split('=').next().unwrap();
        check(
            &compare(&a, &b, args),
            2,
            &[&format!("{option} "), "must be finite and >= 0"],
            &format!("{args:?}"),
        );
    }
    for t in ["a.csv:x=nan", "a.csv:x=-1", "a.csv:x=inf"] {
        check(
            &compare(&a, &b, &["--tol", t]),
            2,
            &[&format!("--tol {t}: a tolerance must be finite and >= 0")],
            t,
        );
    }
    check(
        &compare(&a, &b, &["--tol", "a.csv:x"]),
        2,
        &["expected FILE:COLUMN=RTOL"],
        "--tol without value",
    );
}

#[test]
fn a_tolerance_naming_no_quantity_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_folder(tmp.path(), "A", "completed", &standard());
    let b = run_folder(tmp.path(), "B", "completed", &standard());
    check(
        &compare(&a, &b, &["--tol", "nofile.csv:x=1"]),
        2,
        &[
            "--tol nofile.csv:x=1: no quantity `nofile.csv:x` in the compared runs \
           (files: a.csv, b.csv, summary.json)",
        ],
        "unknown file",
    );
    check(
        &compare(&a, &b, &["--tol", "a.csv:z=1e-3"]),
        2,
        &[
            "--tol a.csv:z=1e-3: no quantity `a.csv:z` in the compared runs \
           (quantities of a.csv: x, y)",
        ],
        "unknown column",
    );
    check(
        &compare(&a, &b, &["--tol", "summary.json:final_z=1e-3"]),
        2,
        &["(quantities of summary.json: results.bounces, results.final_z, results.settled)"],
        "summary key without results.",
    );
    // Known quantities are accepted.
    check(
        &compare(
            &a,
            &b,
            &[
                "--tol",
                "a.csv:y=1e-3",
                "--tol",
                "b.csv:t=0",
                "--tol",
                "summary.json:results.final_z=1e-3",
            ],
        ),
        0,
        &[],
        "known quantities",
    );
}
