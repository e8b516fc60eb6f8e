//! Whole-file writes that readers never see half done: write a temporary file in the same
//! folder, flush it to disk, rename it over the target (rename is atomic within a file
//! system, so a reader, or a run interrupted at any point, sees the old file or the new one).

use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

use super::error::VtkError;

/// Replace `path` by a file holding `bytes`.
pub(super) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), VtkError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // tempfile creates 0600 files by default; the result should be as readable as any
    // other output (0666 minus the umask).
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
        .map_err(|e| VtkError::io(path, e))?;
    tmp.write_all(bytes).map_err(|e| VtkError::io(path, e))?;
    tmp.as_file()
        .sync_data()
        .map_err(|e| VtkError::io(path, e))?;
    tmp.persist(path).map_err(|e| VtkError::io(path, e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        let mode = std::fs::metadata(&p).unwrap().permissions().mode();
        assert_eq!(mode & 0o044, 0o044 & !umask(), "readable as other outputs");
    }

    #[test]
    fn names_the_file_when_the_folder_is_missing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing").join("a.vtp");
        let e = write_atomic(&p, b"x").unwrap_err().to_string();
        assert!(e.contains("missing/a.vtp"), "{e}");
    }

    /// The process umask, read from /proc (setting it to read it would race with the
    /// other tests creating files).
    fn umask() -> u32 {
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let line = status.lines().find(|l| l.starts_with("Umask:")).unwrap();
        u32::from_str_radix(line["Umask:".len()..].trim(), 8).unwrap()
    }
}
