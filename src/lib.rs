//! yadefoam: coupled CFD–DEM for saturated granular media.

pub mod case;
pub mod cfd;
