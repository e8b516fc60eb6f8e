//! `summary.json`: what was run, with which parameters, and what came out.

use std::path::Path;

use serde::Serialize;
use serde_json::Value;

/// Contents of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub case: String,
    /// "running", "completed", "failed" or "interrupted" (SIGINT/SIGTERM).
    pub status: String,
    pub backends: Backends,
    /// The fully resolved case after defaults and overrides.
    pub parameters: Value,
    /// Derived quantities (stiffness per contact kind, masses, critical time step, ...).
    pub derived: Value,
    /// Case-specific results.
    pub results: Value,
    pub wall_time_s: f64,
    pub dem_steps: u64,
    pub fluid_steps: u64,
    pub particles: usize,
    /// Error message of a failed run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Which engines ran.
#[derive(Debug, Clone, Serialize)]
pub struct Backends {
    pub dem: String,
    pub cfd: String,
}

impl Summary {
    /// Write atomically (temp file + rename) so a reader never sees half a file.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("json.tmp");
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        let mut f = super::run_dir::create_file(&tmp)?;
        std::io::Write::write_all(&mut f, (text + "\n").as_bytes())?;
        drop(f);
        std::fs::rename(&tmp, path)
    }
}
