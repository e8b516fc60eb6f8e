//! The `.pvd` collection of a time series: one `<DataSet timestep=… file=…/>` per frame.
//! vtkio models single data sets only, so this small index file is written here.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::error::VtkError;

/// A `.pvd` file and the frames it lists.
#[derive(Debug, Clone)]
pub(super) struct Pvd {
    path: PathBuf,
    /// (time [s], file relative to the `.pvd`'s folder, `/`-separated).
    frames: Vec<(f64, String)>,
}

impl Pvd {
    pub(super) fn new(path: PathBuf) -> Self {
        Pvd {
            path,
            frames: Vec::new(),
        }
    }

    pub(super) fn path(&self) -> &Path {
        &self.path
    }

    pub(super) fn len(&self) -> usize {
        self.frames.len()
    }

    pub(super) fn last_time(&self) -> Option<f64> {
        self.frames.last().map(|f| f.0)
    }

    /// (time [s], file) of every frame listed so far.
    pub(super) fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }

    /// List `frames` (those of a stream continued after a checkpoint) in place of the
    /// current ones and rewrite the file atomically, byte for byte what [`Pvd::push`] wrote
    /// after the last of them; with no frames nothing is written (as before a first frame).
    /// Their times must increase as [`Pvd::check_time`] asks, else nothing changes.
    pub(super) fn restore(&mut self, frames: Vec<(f64, String)>) -> Result<(), VtkError> {
        let mut listed = Pvd::new(self.path.clone());
        for (time, file) in frames {
            listed.check_time(time)?;
            listed.frames.push((time, file));
        }
        if !listed.frames.is_empty() {
            write_atomic(&listed.path, listed.render().as_bytes())?;
        }
        *self = listed;
        Ok(())
    }

    /// A frame at `time` must be finite and after the last one (ParaView orders and
    /// selects frames by time; two frames at one time would hide one of them).
    pub(super) fn check_time(&self, time: f64) -> Result<(), VtkError> {
        let previous = self.last_time();
        if time.is_finite() && previous.map_or(true, |p| time > p) {
            Ok(())
        } else {
            Err(VtkError::Time {
                path: self.path.clone(),
                time,
                previous,
            })
        }
    }

    /// Add a frame and rewrite the file atomically, so that it lists every frame so far.
    pub(super) fn push(&mut self, time: f64, file: String) -> Result<(), VtkError> {
        self.check_time(time)?;
        self.frames.push((time, file));
        if let Err(e) = write_atomic(&self.path, self.render().as_bytes()) {
            self.frames.pop();
            return Err(e);
        }
        Ok(())
    }

    /// The XML text. Times are written in Rust's shortest round-trip form, so the reader
    /// gets the very `f64` that was given.
    pub(super) fn render(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n\
             <VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  \
             <Collection>\n",
        );
        for (t, file) in &self.frames {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t:?}\" part=\"0\" file=\"{}\"/>",
                escape(file)
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }
}

/// XML attribute escaping.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_must_increase() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = Pvd::new(dir.path().join("s.pvd"));
        p.push(0.0, "a".into()).unwrap();
        p.push(1e-7, "b".into()).unwrap();
        for bad in [1e-7, 0.0, f64::NAN, f64::INFINITY] {
            let e = p.push(bad, "c".into()).unwrap_err().to_string();
            assert!(e.contains("s.pvd: frame time"), "{e}");
            assert!(e.contains("previous frame's (0.0000001) s"), "{e}");
        }
        assert_eq!(p.len(), 2);
        let text = std::fs::read_to_string(p.path()).unwrap();
        assert!(
            text.contains("timestep=\"1e-7\" part=\"0\" file=\"b\""),
            "{text}"
        );
    }

    #[test]
    fn restored_frames_rewrite_the_file_as_pushed() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = Pvd::new(dir.path().join("s.pvd"));
        for (t, f) in [(0.0, "a"), (1e-7, "b&c"), (f64::MAX, "d")] {
            p.push(t, f.into()).unwrap();
        }
        let text = std::fs::read(p.path()).unwrap();
        std::fs::write(p.path(), b"<?xml trunc").unwrap();
        let mut q = Pvd::new(p.path().to_path_buf());
        q.restore(p.frames().to_vec()).unwrap();
        assert_eq!(std::fs::read(q.path()).unwrap(), text);
        assert_eq!(q.frames(), p.frames());
        // Times out of order: refused, the file and the frames unchanged.
        let bad = vec![(1.0, "x".to_string()), (1.0, "y".to_string())];
        assert!(q.restore(bad).is_err());
        assert_eq!(q.len(), 3);
        assert_eq!(std::fs::read(q.path()).unwrap(), text);
        // No frames: no file.
        let mut e = Pvd::new(dir.path().join("e.pvd"));
        e.restore(Vec::new()).unwrap();
        assert!(!e.path().exists());
    }

    #[test]
    fn file_names_are_escaped() {
        assert_eq!(escape("a&b<\"c\">'"), "a&amp;b&lt;&quot;c&quot;&gt;&apos;");
    }
}
