//! Geometry: broad phase (who may touch) and narrow phase (exact contact geometry).

pub mod broad_phase;
pub mod narrow_phase;
