//! Where the project's own files are found at run time: the reference cases
//! (`reference/<case>/case.toml` and their reference data) and the external programs
//! the install script builds (`.externals/bin`).
//!
//! The project root is, in this order: `$YADEFOAM_ROOT`; the current folder or the first
//! of its ancestors that holds a `reference/` folder; the first ancestor of the running
//! executable that holds one (so `target/release/yadefoam` finds the checkout it was built
//! in, wherever it is started from). Nothing is baked in at compile time, so a binary
//! copied elsewhere looks where it runs.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::case::{Case, CaseError, LoadedCase};

/// The environment variable naming the project root explicitly.
pub const ROOT_ENV: &str = "YADEFOAM_ROOT";

/// Errors of the reference lookup.
#[derive(Debug, Error)]
pub enum ReferenceError {
    /// No project root with a `reference/` folder was found.
    #[error(
        "no reference/ folder found in ${ROOT_ENV}, the current folder, its ancestors or the \
         executable's ancestors; run from the project root or set {ROOT_ENV}"
    )]
    NoRoot,
    /// The named case does not exist.
    #[error("no reference case `{name}`: {path} does not exist; available: {available}")]
    NoCase {
        /// The name asked for.
        name: String,
        /// Where it was looked for.
        path: PathBuf,
        /// The cases that exist.
        available: String,
    },
    /// The case file is invalid (names the file and the key).
    #[error(transparent)]
    Case(#[from] CaseError),
}

fn has_reference(dir: &Path) -> bool {
    dir.join("reference").is_dir()
}

/// The project root (the folder holding `reference/`), if one can be found.
pub fn project_root() -> Option<PathBuf> {
    if let Some(r) = std::env::var_os(ROOT_ENV).map(PathBuf::from) {
        if has_reference(&r) {
            return Some(r);
        }
    }
    let from_cwd = std::env::current_dir().ok().and_then(|d| {
        d.ancestors()
            .find(|a| has_reference(a))
            .map(Path::to_path_buf)
    });
    from_cwd.or_else(|| {
        let exe = std::env::current_exe().ok()?;
        let exe = exe.canonicalize().unwrap_or(exe);
        exe.ancestors()
            .skip(1)
            .find(|a| has_reference(a))
            .map(Path::to_path_buf)
    })
}

/// The `reference/` folder.
pub fn reference_dir() -> Result<PathBuf, ReferenceError> {
    project_root()
        .map(|r| r.join("reference"))
        .ok_or(ReferenceError::NoRoot)
}

/// The names of the reference cases (folders of `reference/` holding a `case.toml`), sorted.
pub fn case_names() -> Vec<String> {
    let Ok(dir) = reference_dir() else {
        return Vec::new();
    };
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("case.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The folder of reference case `name` (`reference/<name>/`).
pub fn case_dir(name: &str) -> Result<PathBuf, ReferenceError> {
    let dir = reference_dir()?.join(name);
    if dir.join("case.toml").is_file() {
        Ok(dir)
    } else {
        Err(ReferenceError::NoCase {
            name: name.to_string(),
            path: dir.join("case.toml"),
            available: case_names().join(", "),
        })
    }
}

/// Load reference case `name` with `--set` overrides.
pub fn load(name: &str, sets: &[String]) -> Result<LoadedCase, ReferenceError> {
    let path = case_dir(name)?.join("case.toml");
    Ok(Case::load(&path, sets)?)
}

/// `<root>/.externals/bin`, where `scripts/install-externals.sh` puts the programs it
/// builds, if the root is known.
pub fn externals_bin() -> Option<PathBuf> {
    project_root().map(|r| r.join(".externals").join("bin"))
}
