//! CSV time series with a fixed header, flushed row by row.

use std::fs::File;
use std::path::Path;

/// A CSV file being written.
pub struct SeriesWriter {
    inner: csv::Writer<File>,
    columns: usize,
}

impl SeriesWriter {
    /// Create `path` (never through a symlink) with the given header.
    pub fn create(path: &Path, header: &[&str]) -> std::io::Result<Self> {
        let mut inner = csv::Writer::from_writer(super::run_dir::create_file(path)?);
        inner.write_record(header)?;
        inner.flush()?;
        Ok(SeriesWriter {
            inner,
            columns: header.len(),
        })
    }

    /// Create `path` with `header`, or, when `resumed` (a stage continued from a
    /// checkpoint, the file truncated to its checkpointed length), open it for appending:
    /// its header and rows so far are already there.
    pub fn start(path: &Path, header: &[&str], resumed: bool) -> std::io::Result<Self> {
        if !resumed {
            return Self::create(path, header);
        }
        let file = super::run_dir::append_file(path)?;
        Ok(SeriesWriter {
            inner: csv::Writer::from_writer(file),
            columns: header.len(),
        })
    }

    /// Append one row (numbers written with full precision) and flush it.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        let mut buf = ryu_like(values);
        self.inner.write_record(buf.drain(..))?;
        self.inner.flush()
    }

    /// Append one row of preformatted fields and flush it.
    pub fn raw_row(&mut self, fields: &[String]) -> std::io::Result<()> {
        self.inner.write_record(fields)?;
        self.inner.flush()
    }

    /// Flush and sync to disk.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.inner.flush()?;
        let file = self
            .inner
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        file.sync_all()
    }
}

/// Shortest round-trip formatting of every value (Rust's `{}` for f64 round-trips).
fn ryu_like(values: &[f64]) -> Vec<String> {
    values.iter().map(|v| format!("{v:e}")).collect()
}
