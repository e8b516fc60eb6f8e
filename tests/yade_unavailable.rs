//! A missing or broken YADE installation must give `BackendError::Unavailable` quickly,
//! with the install hint, instead of a hang or a failure deep in a run.

mod yade_common;

use std::time::{Duration, Instant};

use yade_common::*;
use yadefoam::backends::yade::{YadeDem, YadeOptions};
use yadefoam::backends::BackendError;
use yadefoam::dem::setup::FirstStepMode;

fn expect_unavailable(opts: &YadeOptions, limit: Duration) -> String {
    let setup = single_sphere(1e-3, FirstStepMode::Yade, damping(0.0, 0.0));
    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let err = YadeDem::start_with(&setup, dir.path(), opts).unwrap_err();
    let took = t0.elapsed();
    assert!(took < limit, "took {took:?}");
    match err {
        BackendError::Unavailable { reason, .. } => {
            assert!(
                reason.contains("install-externals.sh"),
                "no install hint: {reason}"
            );
            reason
        }
        other => panic!("expected Unavailable, got {other:?}"),
    }
}

#[test]
fn nonexistent_interpreter_is_unavailable() {
    let opts = YadeOptions {
        python: "/nonexistent/bin/python3".into(),
        ..YadeOptions::default()
    };
    let reason = expect_unavailable(&opts, Duration::from_millis(500));
    assert!(reason.contains("/nonexistent/bin/python3"), "{reason}");
}

#[test]
fn missing_yade_package_is_unavailable() {
    let opts = YadeOptions {
        yade_py: "/nonexistent/yade/py".into(),
        ..YadeOptions::default()
    };
    if !opts.python.exists() {
        eprintln!(
            "SKIPPED: missing_yade_package_is_unavailable: no {}",
            opts.python.display()
        );
        return;
    }
    expect_unavailable(&opts, Duration::from_millis(500));
}

#[test]
fn yade_that_fails_to_import_is_unavailable() {
    // A package folder whose `yade` raises on import: the worker exits with its
    // "cannot import" status, which start() maps onto Unavailable.
    let opts0 = YadeOptions::default();
    if !opts0.python.exists() {
        eprintln!(
            "SKIPPED: yade_that_fails_to_import_is_unavailable: no {}",
            opts0.python.display()
        );
        return;
    }
    let fake = tempfile::tempdir().unwrap();
    std::fs::create_dir(fake.path().join("yade")).unwrap();
    std::fs::write(
        fake.path().join("yade").join("__init__.py"),
        "raise ImportError('broken test installation')\n",
    )
    .unwrap();
    let opts = YadeOptions {
        yade_py: fake.path().to_path_buf(),
        ..opts0
    };
    let reason = expect_unavailable(&opts, Duration::from_secs(5));
    assert!(reason.contains("broken test installation"), "{reason}");
}
