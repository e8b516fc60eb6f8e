//! Run output: the run folder, `summary.json`, CSV time series and plots.
//!
//! Everything is written incrementally: `summary.json` is written when a run starts
//! (`status = "running"`) and rewritten when it ends; CSV rows are flushed as they are
//! produced, so an interrupted run leaves readable files with every row computed so far.

pub mod plot;
pub mod run_dir;
pub mod series;
pub mod summary;
pub mod vtk;

pub use run_dir::RunDir;
pub use series::SeriesWriter;
pub use summary::Summary;
