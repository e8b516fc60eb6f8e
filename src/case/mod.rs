//! Case files: schema, defaults, validation and `--set` overrides.
//!
//! A case is a TOML file (`reference/<case>/case.toml`). Loading is
//! text → `toml::Value` → `--set` overrides applied to the tree → typed [`Case`]
//! (unknown keys and wrong types rejected with their key path) → section validation.
//! Each section has its own module with a `validate`/`resolve` function returning a
//! [`CaseError`] that names the key. To add a section, add a module and a field here.

pub mod dem;
pub mod error;
pub mod fluid;
pub mod overrides;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use error::CaseError;

use crate::dem::setup::DemSetup;

/// What a case is: selects its results and its verification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseKind {
    /// SPEC §4.1: one sphere falling onto a fixed wall.
    FreeFall,
    /// SPEC §4.2: two stacked spheres between two walls.
    TwoParticle,
    /// Any DEM-only scene.
    Dem,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// DEM steps between two rows of `trajectory.csv`.
    #[serde(default = "one")]
    pub interval: u64,
}

fn one() -> u64 {
    1
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection { interval: 1 }
    }
}

/// A whole case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name (default: the name of the folder holding case.toml).
    #[serde(default)]
    pub name: String,
    pub kind: CaseKind,
    #[serde(default)]
    pub description: String,
    pub dem: dem::DemSection,
    #[serde(default)]
    pub output: OutputSection,
}

/// A loaded, validated case.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    pub case: Case,
    /// The file it came from.
    pub path: PathBuf,
    /// The resolved DEM scene.
    pub dem: DemSetup,
}

impl Case {
    /// Read, override and validate `path`.
    pub fn load(path: &Path, sets: &[String]) -> Result<LoadedCase, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            CaseError::invalid("(file)", format!("cannot read the case file: {e}")).in_file(path)
        })?;
        Case::from_str(&text, path, sets)
    }

    /// Parse `text` (as if read from `path`), apply `--set` overrides and validate.
    pub fn from_str(text: &str, path: &Path, sets: &[String]) -> Result<LoadedCase, CaseError> {
        let mut value: toml::Value = toml::from_str(text).map_err(|e| {
            CaseError::invalid(
                "(syntax)",
                format!(
                    "not valid TOML: {}",
                    e.to_string().trim_end().replace('\n', "\n    ")
                ),
            )
            .in_file(path)
        })?;
        for s in sets {
            overrides::apply(&mut value, s).map_err(|e| e.in_file(path))?;
        }
        let mut case: Case = serde_path_to_error::deserialize(value).map_err(|e| {
            let key = e.path().to_string();
            CaseError::invalid(
                if key == "." {
                    "(top level)".into()
                } else {
                    key
                },
                // The deserializer appends "in `path`"; the key is already named.
                e.into_inner()
                    .to_string()
                    .lines()
                    .next()
                    .unwrap_or_default()
                    .to_string(),
            )
            .in_file(path)
        })?;
        if case.name.is_empty() {
            case.name = path
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into());
        }
        if case.output.interval == 0 {
            return Err(
                CaseError::invalid("output.interval", "must be >= 1 (DEM steps)").in_file(path),
            );
        }
        let dem = case.dem.resolve().map_err(|e| e.in_file(path))?;
        Ok(LoadedCase {
            case,
            path: path.to_path_buf(),
            dem,
        })
    }
}
