//! Geometry: broad phase (who may touch) and narrow phase (exact contact geometry).
//!
//! * [`broad_phase`]: particle pairs, a Verlet list on a cell grid ([`cell_grid`]).
//! * [`wall_broad_phase`]: (particle, wall part) pairs, rebuilt with the Verlet list.
//! * [`narrow_phase`]: contact geometry and the sphere–sphere case.
//! * [`walls`]: the wall kinds, one file each, and the scene's [`walls::WallSet`].

pub mod broad_phase;
pub mod cell_grid;
pub mod narrow_phase;
pub mod wall_broad_phase;
pub mod walls;
