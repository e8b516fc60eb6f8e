//! Errors of the ParaView writer; every one names the file (or the stream) it concerns.

use std::path::PathBuf;

/// A VTK file or `.pvd` collection that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// Creating, writing or renaming a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// vtkio could not encode the data set.
    #[error("{}: VTK encoding failed: {source}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: vtkio::Error,
    },
    /// A per-particle or per-cell array does not have one value per particle or cell.
    #[error("{}: `{array}` has {found} values, expected {expected} (one per {per})", path.display())]
    Length {
        path: PathBuf,
        array: &'static str,
        found: usize,
        expected: usize,
        per: &'static str,
    },
    /// A frame time that is not finite or not after the previous frame of its stream.
    #[error(
        "{}: frame time {time} s must be finite and after the previous frame's ({}) s",
        path.display(),
        previous.map_or("none".to_string(), |p| p.to_string())
    )]
    Time {
        path: PathBuf,
        time: f64,
        previous: Option<f64>,
    },
    /// A fluid grid or wall polygon that does not describe a valid geometry.
    #[error("{what}: {why}")]
    Geometry { what: String, why: String },
    /// The frames given to continue a stream after a checkpoint do not belong to it (a
    /// file it would not have written, times out of order) or are missing on disk.
    #[error("{}: cannot continue the series: {why}", path.display())]
    Resume { path: PathBuf, why: String },
    /// A stage or stream name that cannot be part of a file name.
    #[error("stream name `{name}`: {why}")]
    Name { name: String, why: &'static str },
}

impl VtkError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        VtkError::Io {
            path: path.into(),
            source,
        }
    }
}
