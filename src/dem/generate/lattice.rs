//! Regular arrangements of equal spheres: a straight column (the 1D column of SPEC §4.3)
//! and a rectangular lattice (the square-lattice sheet-pile packing of SPEC §4.4).

use nalgebra::Vector3;

use crate::dem::setup::ParticleInit;

/// A straight chain of `count` equal spheres from `first` along the unit `direction`.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub count: usize,
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: Vector3<f64>,
    /// Unit direction of the chain.
    pub direction: Vector3<f64>,
    /// Centre spacing [m].
    pub spacing: f64,
    pub material: usize,
    pub tag: u32,
}

/// The spheres of a column, first to last.
pub fn column(c: &Column) -> Vec<ParticleInit> {
    (0..c.count)
        .map(|i| ParticleInit {
            position: c.first + c.direction * (c.spacing * i as f64),
            velocity: Vector3::zeros(),
            radius: c.radius,
            material: c.material,
            fixed: false,
            tag: c.tag,
        })
        .collect()
}

/// `counts[0] × counts[1] × counts[2]` equal spheres at `first + (i, j, k)·spacing`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lattice {
    pub counts: [usize; 3],
    /// Radius [m].
    pub radius: f64,
    /// Centre of the first sphere [m].
    pub first: Vector3<f64>,
    /// Centre spacing along x, y, z [m].
    pub spacing: [f64; 3],
    pub material: usize,
    pub fixed: bool,
    pub tag: u32,
}

/// The spheres of a lattice, x fastest, then y, then z.
pub fn lattice(l: &Lattice) -> Vec<ParticleInit> {
    let mut out = Vec::with_capacity(l.counts.iter().product());
    for k in 0..l.counts[2] {
        for j in 0..l.counts[1] {
            for i in 0..l.counts[0] {
                let off = Vector3::new(
                    i as f64 * l.spacing[0],
                    j as f64 * l.spacing[1],
                    k as f64 * l.spacing[2],
                );
                out.push(ParticleInit {
                    position: l.first + off,
                    velocity: Vector3::zeros(),
                    radius: l.radius,
                    material: l.material,
                    fixed: l.fixed,
                    tag: l.tag,
                });
            }
        }
    }
    out
}
