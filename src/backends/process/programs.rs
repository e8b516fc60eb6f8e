//! Finding the external programs: an executable at a given path or on `PATH`, else
//! [`BackendError::Unavailable`] with the install hint.

use std::path::{Path, PathBuf};

use crate::backends::BackendError;

/// The hint attached to every missing-engine error.
pub const INSTALL_HINT: &str = "run scripts/install-externals.sh to install YADE and OpenFOAM";

/// Check that `path` is an executable file; otherwise [`BackendError::Unavailable`].
pub fn require_executable(program: &str, path: &Path) -> Result<PathBuf, BackendError> {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() && m.permissions().mode() & 0o111 != 0 => Ok(path.to_path_buf()),
        Ok(_) => Err(BackendError::Unavailable {
            program: program.into(),
            reason: format!(
                "{} is not an executable file; {INSTALL_HINT}",
                path.display()
            ),
        }),
        Err(e) => Err(BackendError::Unavailable {
            program: program.into(),
            reason: format!("{}: {e}; {INSTALL_HINT}", path.display()),
        }),
    }
}

/// Find `name` on PATH (or take it as a path when it contains a '/').
pub fn find_program(name: &str) -> Result<PathBuf, BackendError> {
    if name.contains('/') {
        return require_executable(name, Path::new(name));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let cand = dir.join(name);
        if require_executable(name, &cand).is_ok() {
            return Ok(cand);
        }
    }
    Err(BackendError::Unavailable {
        program: name.into(),
        reason: format!("not found on PATH; {INSTALL_HINT}"),
    })
}
