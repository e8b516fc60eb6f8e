//! The externals ledger: every test that has found YADE or OpenFOAM and is about to use
//! them appends one line to the file named by `$YADEFOAM_EXTERNALS_LEDGER`, so that
//! `scripts/test.sh` can report how many tests really ran with the external programs
//! (and fail under `CI=true` when none did). Std-only, so that std-only tests can include
//! it with `#[path = "common/ledger.rs"] mod ledger;`.

use std::io::Write;

/// Environment variable naming the ledger file; nothing is recorded when it is unset.
pub const LEDGER_VAR: &str = "YADEFOAM_EXTERNALS_LEDGER";

/// Records that the current test runs with an external program: appends the line
/// `<test binary> <test name> <what>` to `$YADEFOAM_EXTERNALS_LEDGER` when that variable is
/// set. `what` starts with `YADE` or `OpenFOAM` (the script counts by that prefix). The
/// test name is the name of the current thread, which libtest names after the test. One
/// `write_all` of the whole line on a file opened for appending, so that lines of
/// concurrent test threads and processes do not interleave.
pub fn record_external(what: &str) {
    let Some(path) = std::env::var_os(LEDGER_VAR).filter(|p| !p.is_empty()) else {
        return;
    };
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("<unnamed-thread>");
    let what = what.replace(['\n', '\r'], " ");
    let line = format!("{} {} {}\n", test_binary(), test.replace(' ', "_"), what);
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(line.as_bytes()));
    if let Err(e) = written {
        panic!(
            "cannot append to the externals ledger {} (${LEDGER_VAR}): {e}",
            std::path::Path::new(&path).display()
        );
    }
}

/// The test binary's name without Cargo's `-<hash>` suffix (`openfoam_fifo-0123abcd…` →
/// `openfoam_fifo`).
fn test_binary() -> String {
    let stem = std::env::current_exe()
        .ok()
        .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "<unknown-binary>".to_string());
    match stem.rsplit_once('-') {
        Some((name, hash))
            if !name.is_empty()
                && !hash.is_empty()
                && hash.chars().all(|c| c.is_ascii_hexdigit()) =>
        {
            name.to_string()
        }
        _ => stem,
    }
}
