//! `scripts/check-toolchain.sh` (run first by `scripts/test.sh`) refuses a cargo older than
//! the crate's `rust-version`, naming both versions and rustup, and accepts a current one.

use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;

fn check_with_cargo(version: &str) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let cargo = dir.path().join("cargo");
    std::fs::write(
        &cargo,
        format!("#!/bin/sh\necho 'cargo {version} (debian)'\n"),
    )
    .unwrap();
    std::fs::set_permissions(&cargo, std::fs::Permissions::from_mode(0o755)).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Command::new("bash")
        .arg(root.join("scripts/check-toolchain.sh"))
        .env("PATH", format!("{}:/usr/bin:/bin", dir.path().display()))
        .output()
        .unwrap()
}

#[test]
fn an_old_cargo_is_refused_with_the_way_out() {
    let o = check_with_cargo("1.63.0");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("1.63.0") && err.contains("1.80") && err.contains("rustup"),
        "{err}"
    );
}

#[test]
fn a_current_cargo_passes() {
    for v in ["1.80.0", "1.92.1"] {
        let o = check_with_cargo(v);
        assert!(
            o.status.success(),
            "{v}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
