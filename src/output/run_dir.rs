//! The run folder (`runs/<case>-<UTC timestamp>/` unless given), held for the run's life.
//!
//! A run owns its folder: it takes an exclusive lock (`flock` on [`LOCK_FILE`], released
//! by the kernel when the process ends, however it ends) before it looks inside, so two
//! runs started at once with the same `--out` cannot both write there. A folder that
//! already holds a run (it has a `summary.json`) is refused unless [`Reuse::Replace`]
//! (`--force`); its entries are then removed first (symlinks as links, never what they
//! point to), so no file of the old run stays beside the new ones and no write of the new
//! run follows a link left there. A non-empty folder that is not a run folder is never
//! emptied. Files of the run are created with [`create_file`], which refuses to follow a
//! symlink.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use nix::fcntl::{Flock, FlockArg};

/// The lock file of a run folder (holds the PID of the run that owns it).
pub const LOCK_FILE: &str = ".yadefoam.lock";

/// What to do with a folder that already holds a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reuse {
    /// Refuse it (the default of `yadefoam run`).
    Refuse,
    /// Remove its entries and run there (`--force`; verification runs into their own
    /// folders).
    Replace,
    /// Keep its entries: the run there continues from its checkpoint (`yadefoam resume`).
    /// The folder must hold a run.
    Resume,
}

/// Why a run folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    #[error("run folder {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "run folder {path} is in use by another run (pid {pid}); wait for it to end or choose \
         another --out"
    )]
    Busy { path: String, pid: String },
    #[error(
        "run folder {path} already holds a run ({what}); use --force to replace it, or choose \
         another --out"
    )]
    HoldsRun { path: String, what: String },
    #[error(
        "run folder {path} is not empty and is not a run folder (no summary.json; it holds \
         {first}); give a new or empty folder"
    )]
    NotRunFolder { path: String, first: String },
    #[error("run folder {path} exists and is not a folder")]
    NotAFolder { path: String },
}

/// A run folder, locked by this process while any clone of it lives.
#[derive(Debug, Clone)]
pub struct RunDir {
    pub path: PathBuf,
    _lock: Arc<Flock<File>>,
}

impl RunDir {
    /// Create and lock `out`, or `runs/<case>-<timestamp>` when `out` is `None`.
    pub fn create(out: Option<&Path>, case: &str, reuse: Reuse) -> Result<Self, RunDirError> {
        let path = match out {
            Some(p) => p.to_path_buf(),
            None => {
                let base = Path::new("runs").join(format!("{case}-{}", timestamp()));
                let mut path = base.clone();
                let mut k = 1;
                while path.exists() {
                    path = PathBuf::from(format!("{}-{k}", base.display()));
                    k += 1;
                }
                path
            }
        };
        let shown = path.display().to_string();
        let io = |source: std::io::Error| RunDirError::Io {
            path: shown.clone(),
            source,
        };
        if path.exists() && !path.is_dir() {
            return Err(RunDirError::NotAFolder { path: shown });
        }
        std::fs::create_dir_all(&path).map_err(io)?;
        let lock_path = path.join(LOCK_FILE);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(nix::libc::O_NOFOLLOW)
            .open(&lock_path)
            .map_err(io)?;
        let mut lock = match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
            Ok(l) => l,
            Err((_, nix::errno::Errno::EWOULDBLOCK)) => {
                let pid = std::fs::read_to_string(&lock_path)
                    .map(|s| s.trim().to_string())
                    .unwrap_or_default();
                return Err(RunDirError::Busy {
                    path: shown,
                    pid: if pid.is_empty() {
                        "unknown".into()
                    } else {
                        pid
                    },
                });
            }
            Err((_, e)) => return Err(io(e.into())),
        };
        let mut entries: Vec<std::fs::DirEntry> = std::fs::read_dir(&path)
            .map_err(io)?
            .filter_map(Result::ok)
            .filter(|e| e.file_name() != LOCK_FILE)
            .collect();
        entries.sort_by_key(|e| e.file_name());
        if entries.is_empty() && reuse == Reuse::Resume {
            return Err(RunDirError::NotRunFolder {
                path: shown,
                first: "nothing".into(),
            });
        }
        if !entries.is_empty() {
            let summary = path.join("summary.json");
            if !summary.exists() {
                return Err(RunDirError::NotRunFolder {
                    path: shown,
                    first: entries[0].file_name().to_string_lossy().into_owned(),
                });
            }
            match reuse {
                Reuse::Refuse => {
                    return Err(RunDirError::HoldsRun {
                        path: shown,
                        what: describe_run(&summary),
                    })
                }
                Reuse::Resume => entries.clear(),
                Reuse::Replace => {}
            }
            for e in entries {
                let p = e.path();
                // `file_type` does not follow links: a link is removed as a link.
                let is_dir = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
                if is_dir {
                    std::fs::remove_dir_all(&p).map_err(io)?;
                } else {
                    std::fs::remove_file(&p).map_err(io)?;
                }
            }
        }
        lock.set_len(0).map_err(io)?;
        writeln!(&mut *lock, "{}", std::process::id()).map_err(io)?;
        Ok(RunDir {
            path,
            _lock: Arc::new(lock),
        })
    }

    /// Path of a file in the run folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }
}

/// `case `x`, status `completed`` from a run's summary.json, for the refusal message.
fn describe_run(summary: &Path) -> String {
    let v: Option<serde_json::Value> = std::fs::read_to_string(summary)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    match v {
        Some(v) => format!(
            "case `{}`, status `{}`",
            v["case"].as_str().unwrap_or("?"),
            v["status"].as_str().unwrap_or("?")
        ),
        None => "its summary.json is unreadable".into(),
    }
}

/// Open an existing file of the run for appending, without following a symlink at `path`
/// (a resumed run continuing its files).
pub fn append_file(path: &Path) -> std::io::Result<File> {
    open_own(path, OpenOptions::new().append(true)).map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!(
                "{} (to continue it after a checkpoint): {e}",
                path.display()
            ),
        )
    })
}

/// Create (or truncate) a file for writing without following a symlink at `path`: a link
/// there is an error (`ELOOP`), never a write elsewhere.
pub fn create_file(path: &Path) -> std::io::Result<File> {
    open_own(
        path,
        OpenOptions::new().write(true).create(true).truncate(true),
    )
}

/// Open `path` with `options` and `O_NOFOLLOW`: a symbolic link there is an error naming it.
fn open_own(path: &Path, options: &mut OpenOptions) -> std::io::Result<File> {
    options
        .custom_flags(nix::libc::O_NOFOLLOW)
        .open(path)
        .map_err(|e| {
            if e.raw_os_error() == Some(nix::libc::ELOOP) {
                std::io::Error::other(format!(
                    "{} is a symbolic link: a run writes only its own files",
                    path.display()
                ))
            } else {
                e
            }
        })
}

/// UTC `YYYYmmdd-HHMMSS`.
pub fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_run_in_a_live_folder_is_refused_even_with_force() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("r");
        let first = RunDir::create(Some(&out), "c", Reuse::Refuse).unwrap();
        let err = RunDir::create(Some(&out), "c", Reuse::Replace).unwrap_err();
        assert!(matches!(err, RunDirError::Busy { .. }), "{err}");
        assert!(err.to_string().contains(&std::process::id().to_string()));
        drop(first);
        // Released with the last clone: an empty folder is reused.
        RunDir::create(Some(&out), "c", Reuse::Refuse).unwrap();
    }

    #[test]
    fn a_finished_run_is_kept_unless_replaced_and_links_are_removed_not_followed() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("r");
        let elsewhere = d.path().join("precious.csv");
        std::fs::write(&elsewhere, "keep\n").unwrap();
        {
            let r = RunDir::create(Some(&out), "c", Reuse::Refuse).unwrap();
            std::fs::write(
                r.file("summary.json"),
                r#"{"case":"c","status":"completed"}"#,
            )
            .unwrap();
            std::os::unix::fs::symlink(&elsewhere, r.file("trajectory.csv")).unwrap();
            // A write through the link is refused.
            let e = create_file(&r.file("trajectory.csv")).unwrap_err();
            assert!(e.to_string().contains("symbolic link"), "{e}");
        }
        let err = RunDir::create(Some(&out), "c", Reuse::Refuse).unwrap_err();
        assert!(
            err.to_string().contains("case `c`, status `completed`")
                && err.to_string().contains("--force"),
            "{err}"
        );
        let r = RunDir::create(Some(&out), "c", Reuse::Replace).unwrap();
        assert!(!r.file("summary.json").exists());
        assert!(!r.file("trajectory.csv").exists());
        assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "keep\n");
    }

    #[test]
    fn a_folder_of_other_files_is_never_emptied() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("thesis.tex"), "x").unwrap();
        for reuse in [Reuse::Refuse, Reuse::Replace] {
            let err = RunDir::create(Some(d.path()), "c", reuse).unwrap_err();
            assert!(err.to_string().contains("thesis.tex"), "{err}");
        }
        assert!(d.path().join("thesis.tex").exists());
        let f = d.path().join("thesis.tex");
        let err = RunDir::create(Some(&f), "c", Reuse::Replace).unwrap_err();
        assert!(matches!(err, RunDirError::NotAFolder { .. }), "{err}");
    }
}
