//! Output writers: plots (and, as they land, time series and field files).

pub mod plot;
