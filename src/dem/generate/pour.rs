//! Pouring: let generated particles settle under gravity in the native DEM
//! ([`NativeDem`]) with the case's own scene (contact model, damping, walls, time step,
//! blocked degrees of freedom), dry, and take the final positions as the initial state.
//!
//! It is a preparation tool for any engine: the settled packing is what the run, native
//! or YADE, starts from (velocities zero). The particles not being poured are held fixed
//! during the pour. The pour stops at the first step where
//!
//! * t ≥ `min_time` (default: the free-fall time √(2H/|g|) over the height H of the
//!   poured assembly, so that a pour does not stop before its particles have moved),
//! * the mean kinetic energy per poured particle is below the tolerance [J], and
//! * the convergence ratio R = max|F_unbal|/max|F_contact| (SPEC §3.8) is below
//!   `force_ratio`: at the turning point of a collective oscillation the kinetic energy
//!   passes near zero but the forces are out of balance, so R rejects it;
//!
//! and fails with [`PourError::NotSettled`] when `max_time` is reached first.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::dem::engine::NativeDem;
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::DemSetup;

/// The kinetic-energy tolerance of a pour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyTolerance {
    /// Mean kinetic energy per poured particle [J].
    Absolute(f64),
    /// Relative to m̄·|g|·d̄ (mean mass and diameter of the poured particles): the energy
    /// of lifting a mean particle by its diameter [-].
    Relative(f64),
}

/// Parameters of a pour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pour {
    /// Give up after this simulated time [s].
    pub max_time: f64,
    /// Do not stop before this time [s] (default: free fall over the assembly height).
    pub min_time: Option<f64>,
    pub kinetic_energy: EnergyTolerance,
    /// Largest accepted convergence ratio R [-].
    pub force_ratio: f64,
}

/// What a pour reached (reported in `summary.json`, `derived.generation[i].pour`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PourReport {
    /// Particles poured.
    pub poured: usize,
    /// Simulated time at which the criterion held [s].
    pub time_s: f64,
    /// DEM steps.
    pub steps: u64,
    /// The stopping rule.
    pub criterion: String,
    pub min_time_s: f64,
    pub max_time_s: f64,
    /// Mean kinetic energy per poured particle at the end [J].
    pub kinetic_energy_per_particle_j: f64,
    /// Its tolerance [J].
    pub kinetic_energy_tolerance_j: f64,
    /// Convergence ratio R at the end and its tolerance [-].
    pub force_ratio: f64,
    pub force_ratio_tolerance: f64,
    /// Contacts (particle–particle and particle–wall) of the settled packing.
    pub contacts: usize,
    /// Largest contact overlap of the settled packing [m] (the initial-overlap check
    /// accepts overlaps up to this between poured particles).
    pub max_overlap_m: f64,
}

/// Why a pour failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PourError {
    #[error("pouring needs gravity: dem.gravity is zero")]
    NoGravity,
    #[error("nothing to pour")]
    Nothing,
    #[error(
        "the pour did not settle within max_time = {max_time} s: at the end the kinetic energy \
         per particle is {kinetic_energy:.3e} J (tolerance {tolerance:.3e} J) and R = \
         {ratio:.3e} (tolerance {ratio_tolerance:.3e}); increase max_time, add damping \
         (dem.damping) or loosen kinetic_energy / force_ratio"
    )]
    NotSettled {
        max_time: f64,
        kinetic_energy: f64,
        tolerance: f64,
        ratio: f64,
        ratio_tolerance: f64,
    },
    #[error(
        "the pour became unstable at t = {time:.4e} s (kinetic energy not finite); reduce dem.dt"
    )]
    Unstable { time: f64 },
}

/// Settle the particles flagged in `poured` in the scene `setup` (see the module
/// documentation). Returns the final position of every particle of `setup` (those not
/// poured are unchanged) and the report.
pub fn pour(
    setup: &DemSetup,
    poured: &[bool],
    p: &Pour,
) -> Result<(Vec<Vector3<f64>>, PourReport), PourError> {
    let g = setup.gravity.norm();
    if !(g > 0.0) {
        return Err(PourError::NoGravity);
    }
    let up = -setup.gravity / g;
    let mut scene = setup.clone();
    let mut n = 0usize;
    let (mut mass, mut diameter) = (0.0, 0.0);
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, q) in scene.particles.iter_mut().enumerate() {
        if poured[i] && !q.fixed {
            n += 1;
            mass += setup.mass(i);
            diameter += 2.0 * q.radius;
            let h = q.position.dot(&up);
            low = low.min(h - q.radius);
            high = high.max(h + q.radius);
        } else {
            q.fixed = true;
            q.velocity = Vector3::zeros();
        }
    }
    if n == 0 {
        return Err(PourError::Nothing);
    }
    let tolerance = match p.kinetic_energy {
        EnergyTolerance::Absolute(e) => e,
        EnergyTolerance::Relative(x) => x * (mass / n as f64) * g * (diameter / n as f64),
    };
    let min_time = p
        .min_time
        .unwrap_or_else(|| (2.0 * (high - low) / g).sqrt());
    let mut dem = NativeDem::new(scene);
    let max_steps = (p.max_time / setup.dt).ceil() as u64;
    let mut settled = false;
    let mut per_particle = 0.0;
    let mut ratio = f64::INFINITY;
    for _ in 0..max_steps {
        dem.step();
        let st = dem.stats();
        per_particle = st.kinetic_energy / n as f64;
        ratio = st.ratio();
        if !per_particle.is_finite() {
            return Err(PourError::Unstable {
                time: dem.state.time,
            });
        }
        if dem.state.time >= min_time && per_particle < tolerance && ratio < p.force_ratio {
            settled = true;
            break;
        }
    }
    if !settled {
        return Err(PourError::NotSettled {
            max_time: p.max_time,
            kinetic_energy: per_particle,
            tolerance,
            ratio,
            ratio_tolerance: p.force_ratio,
        });
    }
    let st = &dem.state;
    let x = &st.particles.position;
    let r = &st.particles.radius;
    let mut max_overlap = 0.0f64;
    for c in st.active_contacts() {
        let (a, b) = (c.a as usize, c.b as usize);
        max_overlap = max_overlap.max(r[a] + r[b] - (x[b] - x[a]).norm());
    }
    let walls = WallSet::new(&dem.setup.walls);
    for c in st.active_wall_contacts() {
        let a = c.a as usize;
        if let Some(geo) = walls.contact(c.b as usize, &x[a], r[a]) {
            max_overlap = max_overlap.max(geo.overlap);
        }
    }
    let report = PourReport {
        poured: n,
        time_s: st.time,
        steps: st.step,
        criterion: "t >= min_time, mean kinetic energy per poured particle < tolerance and \
                    R = max|F_unbal|/max|F_contact| < force_ratio"
            .into(),
        min_time_s: min_time,
        max_time_s: p.max_time,
        kinetic_energy_per_particle_j: per_particle,
        kinetic_energy_tolerance_j: tolerance,
        force_ratio: ratio,
        force_ratio_tolerance: p.force_ratio,
        contacts: st.contact_count() + st.wall_contact_count(),
        max_overlap_m: max_overlap,
    };
    Ok((x.clone(), report))
}
