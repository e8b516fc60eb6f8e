//! The `[dem]` section of a case file: time stepping here, and one file per sub-section
//! ([`contact`], [`damping`], [`materials`], [`particles`], [`walls`]), resolved into a
//! [`DemSetup`](crate::dem::setup::DemSetup); [`overlaps`] checks the initial scene and
//! [`derived`] reports what follows from it.
//!
//! To add a particle generator, add it to `crate::dem::generate`, an optional field to
//! [`ParticlesSection`] and its expansion in [`particles::resolve`]; a wall kind, a
//! [`WallSection`] variant and its arm in [`walls::resolve`] (plus its geometry in
//! `dem::geometry::walls`). The fixed spheres of `spheres` walls are appended after the
//! particles of `[dem.particles]`; the random fills avoid them and the walls.

pub mod contact;
pub mod damping;
pub mod derived;
pub mod materials;
pub mod overlaps;
pub mod particles;
pub mod walls;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::dem::dynamics::integrator::BlockedDofs;
use crate::dem::setup::{DemSetup, FirstStepMode};
use crate::error::{check, CaseError};

pub use contact::{ContactSection, StiffnessKind};
pub use damping::{DampingKind, DampingSection};
pub use derived::Derived;
pub use materials::{MaterialLookup, MaterialSection};
pub use particles::{
    ColumnGenerator, LatticeGenerator, ParticleEntry, ParticlesSection, RandomGenerator,
};
pub use walls::WallSection;

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// `[dem]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemSection {
    /// DEM time step [s].
    pub dt: f64,
    /// No longer read: the simulated time of every run is `run.duration` (refused with a
    /// message saying so).
    #[serde(default, skip_serializing)]
    pub duration: Option<f64>,
    /// Gravity [m/s²].
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// First leap-frog step: "yade" (half kick), "pfc", "leapfrog".
    #[serde(default)]
    pub first_step: FirstStepMode,
    /// Blocked degrees of freedom of every particle, YADE notation ("xyXYZ").
    #[serde(default)]
    pub blocked_dofs: String,
    /// Accept initial overlaps (e.g. the pre-compressed two-particle stack).
    #[serde(default)]
    pub allow_initial_overlap: bool,
    pub contact: ContactSection,
    #[serde(default)]
    pub damping: DampingSection,
    pub materials: Vec<MaterialSection>,
    pub particles: ParticlesSection,
    #[serde(default)]
    pub walls: Vec<WallSection>,
}

pub(crate) fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

pub(crate) fn finite3(key: &str, a: &[f64; 3]) -> Result<(), CaseError> {
    for (i, x) in a.iter().enumerate() {
        check::finite(&format!("{key}[{i}]"), *x)?;
    }
    Ok(())
}

impl DemSection {
    /// Validate and resolve into the engine scene.
    pub fn resolve(&self) -> Result<DemSetup, CaseError> {
        check::positive("dem.dt", self.dt)?;
        if self.duration.is_some() {
            return Err(CaseError::invalid(
                "dem.duration",
                "the simulated time is `run.duration` for every case: move it to a [run] table",
            ));
        }
        finite3("dem.gravity", &self.gravity)?;
        if BlockedDofs::parse(&self.blocked_dofs).is_none() {
            return Err(CaseError::invalid(
                "dem.blocked_dofs",
                format!("`{}` has a letter outside x y z X Y Z", self.blocked_dofs),
            ));
        }
        let materials = materials::resolve(&self.materials)?;
        let lookup = MaterialLookup {
            materials: &materials,
            default: self.particles.material.as_ref(),
        };
        let (walls, wall_spheres) = walls::resolve(&self.walls, &lookup)?;
        let contact = contact::resolve(&self.contact, &materials)?;
        let damping = damping::resolve(&self.damping)?;
        // The scene without its particles: the random fills avoid its walls, a pour runs
        // in it.
        let scene = DemSetup {
            dt: self.dt,
            gravity: v3(self.gravity),
            first_step: self.first_step,
            blocked_dofs: self.blocked_dofs.clone(),
            materials: materials.clone(),
            particles: Vec::new(),
            walls,
            stiffness: contact.stiffness,
            friction_pp: contact.friction_pp,
            friction_pw: contact.friction_pw,
            damping,
            generation: Vec::new(),
        };
        let resolved =
            particles::resolve(&self.particles, &lookup, &scene, &wall_spheres, &check_dt)?;
        walls::check_closed_boxes(&scene.walls, &resolved.particles)?;
        let mut setup = DemSetup {
            particles: resolved.particles,
            generation: resolved.generation,
            ..scene
        };
        walls::place_spheres(&mut setup.walls, setup.particles.len());
        setup.particles.extend(wall_spheres);
        check_dt(&setup)?;
        if !self.allow_initial_overlap {
            overlaps::check(&setup, &resolved.overlap_allowance)?;
        }
        Ok(setup)
    }
}

/// Refuse a time step above the critical one, sqrt(m_min/k_max) (SPEC §3.7).
fn check_dt(setup: &DemSetup) -> Result<(), CaseError> {
    let derived = Derived::of(setup);
    // A zero, subnormal or overflowing mass or stiffness (a radius of 1e-308 m, a density of
    // 1e308) leaves no stable time step: the first step would be NaN.
    let usable = derived.mass_min.is_normal()
        && derived.mass_min > 0.0
        && derived.k_max.is_finite()
        && derived.critical_dt > 0.0;
    if !usable {
        return Err(CaseError::invalid(
            "dem.particles",
            format!(
                "the lightest particle has mass {:e} kg and the stiffest contact {:e} N/m: \
                 no stable time step exists (sqrt(m_min/k_max) = {:e} s); a radius, density \
                 or stiffness is zero, vanishingly small or too large to compute with",
                derived.mass_min, derived.k_max, derived.critical_dt
            ),
        ));
    }
    // Gravity moves a free grain from rest by g·Δt²/2 per step; beyond a percent of the
    // smallest radius per step the contact detection and the time step limits above no
    // longer hold (a 1000 g centrifuge with 1 mm sand and Δt = 1e-5 s is at 1e-4 %).
    let g = setup.gravity.norm();
    let r_min = setup
        .particles
        .iter()
        .filter(|p| !p.fixed)
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    if r_min.is_finite() && !(g * setup.dt * setup.dt <= 0.01 * r_min) {
        return Err(CaseError::invalid(
            "dem.gravity",
            format!(
                "|g| = {g:e} m/s² moves a grain by g·Δt² = {:e} m per step, more than 1 % of \
                 the smallest radius {r_min:e} m; use |g| <= {:.3e} m/s² or a smaller dem.dt",
                g * setup.dt * setup.dt,
                0.01 * r_min / (setup.dt * setup.dt)
            ),
        ));
    }
    if setup.dt > derived.critical_dt {
        return Err(CaseError::invalid(
            "dem.dt",
            format!(
                "time step {} s exceeds the critical time step sqrt(m_min/k_max) = {:.6e} s by a factor {:.3} \
                 (m_min = {:.6e} kg, k_max = {:.6e} N/m; SPEC §3.7); use dem.dt <= {:.6e}",
                setup.dt,
                derived.critical_dt,
                setup.dt / derived.critical_dt,
                derived.mass_min,
                derived.k_max,
                derived.critical_dt
            ),
        ));
    }
    if setup.dt > derived.dashpot_dt_limit {
        return Err(CaseError::invalid(
            "dem.dt",
            format!(
                "time step {} s exceeds the stability limit of the explicit contact dashpot, \
                 (2/ω_max)(√(1+ξ²) − ξ) = {:.6e} s with ω_max = 2√(k_max/m_min) (SPEC §3.4): \
                 the damping would amplify every contact; use dem.dt <= {:.6e} or a smaller \
                 damping ratio (dem.damping)",
                setup.dt, derived.dashpot_dt_limit, derived.dashpot_dt_limit
            ),
        ));
    }
    Ok(())
}
