//! Particle generators: pure functions from a parameter struct (and, for the random
//! ones, a seed) to the initial particles of a scene
//! ([`ParticleInit`](crate::dem::setup::ParticleInit)).
//!
//! * [`lattice`]: a straight column and a rectangular lattice of equal spheres.
//! * [`sizes`]: size distributions (uniform, Gaussian with clipping bounds, lists).
//! * [`region`]: regions the particles must lie in (box, polygon slab, convex
//!   polyhedron, cylinder).
//! * [`placement`]: random sequential addition on an insertion [`grid`], to a count or
//!   a solid (area) fraction, avoiding earlier particles and the walls.
//! * [`bands`]: colour-band tags by initial position.
//! * [`deposit`]: drop-and-roll deposition of a flat layer (a dense random packing).
//! * [`spatial_order`]: numbering along a space-filling curve (random sequential
//!   addition fills come out in that order).
//! * [`pour`]: settling under gravity in the native DEM, as a preparation step.
//! * [`stream`]: the random stream (ChaCha8 keyed with the seed; the same seed gives the
//!   same assembly on every machine, see there for what could change it).
//!
//! The case layer (`case::dem::particles`) validates the `[dem.particles]` keys, builds
//! these parameter structs and records what each random generator reached in a
//! [`GenerationReport`] (`summary.json`, `derived.generation`).

pub mod bands;
pub mod deposit;
pub mod grid;
pub mod lattice;
pub mod placement;
pub mod pour;
pub mod region;
pub mod sizes;
pub mod spatial_order;
pub mod stream;

use serde::{Deserialize, Serialize};

pub use placement::{place, Obstacles, Order, Placed, Placement, PlacementError, Target};
pub use pour::{pour, EnergyTolerance, Pour, PourError, PourReport};
pub use region::{HalfSpace, Region};
pub use sizes::{SizeDistribution, Tails};
pub use stream::Stream;

/// What one random generator produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationReport {
    /// The generator's key in the case file (`dem.particles.random[0]`).
    pub generator: String,
    pub seed: u64,
    /// Particles placed.
    pub placed: usize,
    /// Trial centres used.
    pub attempts: u64,
    /// Σ (4/3)πr³ / region volume at placement.
    pub solid_fraction: f64,
    /// Σ πr² / layer area at placement (layer regions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_fraction: Option<f64>,
    /// The pour, if one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pour: Option<PourReport>,
}
