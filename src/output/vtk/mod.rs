//! ParaView output: XML VTK files written with vtkio, with a `.pvd` collection per stream.
//!
//! * particles at one time → poly data (`.vtp`): one point (and vertex cell) per particle
//!   in particle order, point data `radius` [m], `velocity` [m/s], `angular_velocity`
//!   [rad/s], `fluid_force` [N], `contact_force` (magnitude) [N], `tag`, and `fixed`
//!   (0/1) when given ([`ParticleFrame`]);
//! * the fluid mesh at one time → rectilinear grid (`.vtr`), cell data in the project's
//!   cell order i + nx·(j + ny·k) (which is VTK's): `p` excess pore pressure [Pa], `U`
//!   interstitial velocity [m/s], `porosity` n, `beta` β [kg m⁻³ s⁻¹],
//!   `superficial_velocity` n·U [m/s] ([`FluidFrame`], [`FluidGrid`]);
//! * DEM walls → polygons (`.vtp`) with cell data `wall` ([`write_walls`]);
//! * a time series per stream with its `.pvd` ([`ParticleSeries`], [`FluidSeries`]; file
//!   layout in [`series`]).
//!
//! The API takes plain slices, so that this module needs nothing of the engines. All
//! values are SI; times in seconds of simulated time. Every file is replaced atomically.

mod atomic;
mod encode;
mod error;
mod fluid;
mod particles;
mod pvd;
pub mod series;
mod walls;

pub use error::VtkError;
pub use fluid::{write_fluid, FluidFrame, FluidGrid};
pub use particles::{write_particles, ParticleFrame};
pub use series::{stream_name, FluidSeries, ParticleSeries, SeriesSummary, StreamState};
pub use walls::{box_polygons, plane_polygon, write_walls, WallPolygon};
