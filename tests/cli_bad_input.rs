//! Bad input must give a clear one-paragraph error naming the problem, a non-zero exit
//! code and never a panic. Each file in tests/bad_input/ carries its expectation:
//! `# expect: <text the error must contain>` and optionally `# args: <extra arguments>`.

use std::path::Path;
use std::process::Command;

fn yadefoam() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yadefoam"))
}

fn check_failure(out: &std::process::Output, expect: &str, what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "{what}: exit code was 0; stderr:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{what}: panicked:\n{stderr}");
    assert!(
        !stderr.contains("RUST_BACKTRACE"),
        "{what}: backtrace hint:\n{stderr}"
    );
    assert!(
        stderr.contains(expect),
        "{what}: expected `{expect}` in:\n{stderr}"
    );
}

#[test]
fn every_bad_input_file_fails_with_its_expected_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input");
    let tmp = tempfile::tempdir().unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .find_map(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} has no `# expect:` line", path.display()));
        let args: Vec<&str> = text
            .lines()
            .find_map(|l| l.strip_prefix("# args: "))
            .map(|a| a.split_whitespace().collect())
            .unwrap_or_default();
        let out = yadefoam()
            .arg("run")
            .arg(&path)
            .args(&args)
            .arg("--out")
            .arg(tmp.path().join(path.file_stem().unwrap()))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        check_failure(&out, expect, &path.display().to_string());
        // The message names the file.
        assert!(
            stderr.contains(path.file_name().unwrap().to_str().unwrap()),
            "{}: file not named:\n{stderr}",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 10, "only {n} bad-input files found");
}

#[test]
fn missing_case_file_is_reported() {
    let out = yadefoam()
        .args(["run", "no/such/case.toml"])
        .output()
        .unwrap();
    check_failure(&out, "not found", "missing case");
}

#[test]
fn malformed_set_is_reported() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/free_fall/case.toml");
    let out = yadefoam()
        .arg("run")
        .arg(&case)
        .args(["--set", "dem.dt"])
        .output()
        .unwrap();
    check_failure(&out, "--set key.path=value", "malformed --set");
}
