//! Ownership of OpenFOAM case folders.
//!
//! Every case folder this project renders gets a marker file ([`MARKER`]) first. A later
//! run into the same run folder (`yadefoam run … --out DIR` again) may then replace the
//! stage folders it finds (`openfoam-settle/`, `openfoam-load/`): [`claim`] removes a
//! non-empty folder only when the marker is there, and refuses any other non-empty folder,
//! so nothing this project did not create is ever deleted.

use std::fs;
use std::io::ErrorKind;
use std::path::Path;

use crate::backends::BackendError;

/// Name of the marker file in a case folder made by this project.
pub const MARKER: &str = ".yadefoam-openfoam-case";

const MARKER_TEXT: &str = "OpenFOAM case folder rendered by yadefoam. A later run into the \
same folder replaces it; delete this file to protect the folder from that.\n";

/// Whether `dir` holds the project's marker (a regular file, not a link).
pub fn is_project_case(dir: &Path) -> bool {
    fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.file_type().is_file())
}

/// Makes `dir` an empty case folder owned by the project, with the marker written.
///
/// * absent or empty: created;
/// * non-empty with the marker: removed with its contents (a previous case of this project),
///   then created;
/// * non-empty without the marker, a file, or a symbolic link: error, nothing is touched.
pub fn claim(dir: &Path) -> Result<(), BackendError> {
    match fs::symlink_metadata(dir) {
        Ok(meta) if meta.file_type().is_symlink() || !meta.is_dir() => {
            return Err(BackendError::Other(format!(
                "OpenFOAM case folder {} is not a folder (a file or a link); remove it or \
                 choose another run folder",
                dir.display()
            )));
        }
        Ok(_) => {
            if fs::read_dir(dir)?.next().is_some() {
                if !is_project_case(dir) {
                    return Err(BackendError::Other(format!(
                        "OpenFOAM case folder {} is not empty and was not made by yadefoam \
                         (no {MARKER}); remove it or choose another run folder",
                        dir.display()
                    )));
                }
                fs::remove_dir_all(dir)?;
            }
        }
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(e.into()),
    }
    fs::create_dir_all(dir)?;
    fs::write(dir.join(MARKER), MARKER_TEXT)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_new_empty_and_own_folders_only() {
        let tmp = tempfile::tempdir().unwrap();
        // Absent: created with the marker.
        let a = tmp.path().join("a");
        claim(&a).unwrap();
        assert!(is_project_case(&a));
        // Ours, with contents: replaced (the old contents are gone).
        fs::create_dir_all(a.join("0.1")).unwrap();
        fs::write(a.join("0.1/p"), "old").unwrap();
        claim(&a).unwrap();
        assert!(is_project_case(&a));
        assert!(!a.join("0.1").exists());
        // Empty foreign folder: taken.
        let b = tmp.path().join("b");
        fs::create_dir_all(&b).unwrap();
        claim(&b).unwrap();
        assert!(is_project_case(&b));
        // Foreign, non-empty: refused and untouched.
        let c = tmp.path().join("c");
        fs::create_dir_all(&c).unwrap();
        fs::write(c.join("notes.txt"), "keep").unwrap();
        let e = claim(&c).unwrap_err().to_string();
        assert!(e.contains("not empty") && e.contains(MARKER), "{e}");
        assert_eq!(fs::read_to_string(c.join("notes.txt")).unwrap(), "keep");
        // A marker that is a folder does not count.
        fs::create_dir_all(c.join(MARKER)).unwrap();
        assert!(claim(&c).is_err());
        assert!(c.join("notes.txt").exists());
        // A file in place of the folder: refused.
        let f = tmp.path().join("f");
        fs::write(&f, "x").unwrap();
        assert!(claim(&f).is_err());
        assert!(f.is_file());
    }

    #[test]
    fn a_link_to_an_own_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let real = tmp.path().join("real");
        claim(&real).unwrap();
        fs::write(real.join("data"), "x").unwrap();
        let link = tmp.path().join("link");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        assert!(claim(&link).is_err());
        assert!(real.join("data").is_file());
    }
}
