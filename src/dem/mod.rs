//! Native discrete element method (SPEC §3).
//!
//! * [`setup`]: the resolved scene shared with the YADE backend.
//! * [`state`]: the evolving state (particles as struct of arrays, persistent contacts).
//! * [`geometry`]: broad phases (Verlet list on a cell grid; wall parts on a cell grid)
//!   and narrow phase (sphere–sphere, and every wall kind in `geometry::walls`).
//! * [`dynamics`]: contact laws (one file per law behind `ContactLaw`) and leap-frog.
//! * [`lanes`]: one contact or four in the lanes of a register, with the same bits (the
//!   contact kernels are generic over it).
//! * [`generate`]: particle generators (lattices, random fills, pouring), seeded.
//! * [`pipeline`]: one step in YADE's engine order; holds scratch only.
//! * [`stats`]: contact statistics every engine reports ([`stats::DemStats`]).
//! * [`engine`]: the native engine ([`NativeDem`]); its `DemBackend` seam is in
//!   `crate::backends::native_dem`.

pub mod dynamics;
pub mod engine;
pub mod generate;
pub mod geometry;
pub mod lanes;
pub mod pipeline;
pub mod setup;
pub mod state;
pub mod stats;

pub use engine::NativeDem;
