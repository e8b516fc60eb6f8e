//! The run loops, generic over the backends.
//!
//! * [`dem_run`]: DEM-only cases (free fall, two particles, any DEM scene).
//!
//! A loop never knows which engine it drives: it only sees the `DemBackend` /
//! `CfdBackend` traits, so every backend combination runs the same code.

pub mod coupled;
pub mod dem_run;
pub mod exchange;
pub mod progress;
