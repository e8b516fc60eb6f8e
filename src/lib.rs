//! yadefoam: coupled CFD–DEM for saturated granular media.

pub mod case;
pub mod coupling;
pub mod output;
pub mod verify;
