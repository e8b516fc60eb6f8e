//! `yadefoam verify`: run each reference case and compare it with its reference.

use std::path::Path;

/// Entry point of `yadefoam verify`.
pub fn run_cli(cases: &[String], full: bool, out: Option<&Path>) -> anyhow::Result<i32> {
    let _ = (cases, full, out);
    anyhow::bail!("verification is being assembled")
}
