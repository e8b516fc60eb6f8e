//! `[dem.particles]`: an explicit list and the generators (column, lattice), expanded
//! into the initial particles of the scene.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::materials::MaterialLookup;
use super::{finite3, v3};
use crate::dem::setup::ParticleInit;
use crate::error::{check, CaseError};

/// One explicitly listed particle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleEntry {
    /// Centre [m].
    pub position: [f64; 3],
    /// Radius [m].
    pub radius: f64,
    /// Initial velocity [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Material name (default: `dem.particles.material`).
    pub material: Option<String>,
    #[serde(default)]
    pub fixed: bool,
}

/// A straight chain of equal spheres (the 1D column of SPEC §4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnGenerator {
    pub count: usize,
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: [f64; 3],
    /// Direction of the chain (normalised).
    #[serde(default = "up")]
    pub direction: [f64; 3],
    /// Centre spacing [m] (default 2r: touching, no overlap).
    pub spacing: Option<f64>,
    pub material: Option<String>,
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A regular lattice of equal spheres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeGenerator {
    /// Number of spheres along x, y, z.
    pub counts: [usize; 3],
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: [f64; 3],
    /// Centre spacing along x, y, z [m].
    pub spacing: [f64; 3],
    pub material: Option<String>,
}

/// `[dem.particles]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParticlesSection {
    /// Default material of the particles.
    pub material: Option<String>,
    #[serde(default)]
    pub list: Vec<ParticleEntry>,
    pub column: Option<ColumnGenerator>,
    pub lattice: Option<LatticeGenerator>,
}

/// Validate `[dem.particles]` and expand it (list first, then column, then lattice).
pub fn resolve(
    section: &ParticlesSection,
    lookup: &MaterialLookup,
) -> Result<Vec<ParticleInit>, CaseError> {
    // Particles.
    let mut particles = Vec::new();
    for (i, p) in section.list.iter().enumerate() {
        let key = format!("dem.particles.list[{i}]");
        finite3(&format!("{key}.position"), &p.position)?;
        finite3(&format!("{key}.velocity"), &p.velocity)?;
        check::positive(&format!("{key}.radius"), p.radius)?;
        particles.push(ParticleInit {
            position: v3(p.position),
            velocity: v3(p.velocity),
            radius: p.radius,
            material: lookup.index(&format!("{key}.material"), &p.material)?,
            fixed: p.fixed,
        });
    }
    if let Some(c) = &section.column {
        let key = "dem.particles.column";
        check::positive(&format!("{key}.radius"), c.radius)?;
        finite3(&format!("{key}.first"), &c.first)?;
        let dir = v3(c.direction);
        if !(dir.norm() > 0.0) {
            return Err(CaseError::invalid(
                format!("{key}.direction"),
                "must be a non-zero vector",
            ));
        }
        let spacing = c.spacing.unwrap_or(2.0 * c.radius);
        check::positive(&format!("{key}.spacing"), spacing)?;
        if c.count == 0 {
            return Err(CaseError::invalid(format!("{key}.count"), "must be >= 1"));
        }
        let mat = lookup.index(&format!("{key}.material"), &c.material)?;
        let dir = dir.normalize();
        for i in 0..c.count {
            particles.push(ParticleInit {
                position: v3(c.first) + dir * (spacing * i as f64),
                velocity: Vector3::zeros(),
                radius: c.radius,
                material: mat,
                fixed: false,
            });
        }
    }
    if let Some(l) = &section.lattice {
        let key = "dem.particles.lattice";
        check::positive(&format!("{key}.radius"), l.radius)?;
        for a in 0..3 {
            check::positive(&format!("{key}.spacing[{a}]"), l.spacing[a])?;
        }
        let mat = lookup.index(&format!("{key}.material"), &l.material)?;
        for k in 0..l.counts[2] {
            for j in 0..l.counts[1] {
                for i in 0..l.counts[0] {
                    let off = Vector3::new(
                        i as f64 * l.spacing[0],
                        j as f64 * l.spacing[1],
                        k as f64 * l.spacing[2],
                    );
                    particles.push(ParticleInit {
                        position: v3(l.first) + off,
                        velocity: Vector3::zeros(),
                        radius: l.radius,
                        material: mat,
                        fixed: false,
                    });
                }
            }
        }
    }
    if particles.is_empty() {
        return Err(CaseError::invalid(
            "dem.particles",
            "no particles: give `list`, `column` or `lattice`",
        ));
    }
    Ok(particles)
}
