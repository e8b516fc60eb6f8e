//! Numbering along a space-filling curve: particles near one another in space get
//! nearby indices, so the DEM step, which visits particles by index and reads their
//! neighbours, finds them in the same cache lines (SPEC-independent; a performance
//! matter only). Random sequential addition places spheres anywhere in the region, and
//! without this a random packing of 40,000 spheres stepped at half the speed of the same
//! spheres in order (`yadefoam bench dem --packing random`).
//!
//! The curve is Morton's Z-order over the bounding box of the centres, 21 bits per axis
//! (a cell of 1/2,097,152 of the box): each centre's cell index with the bits of x, y
//! and z interleaved. The sort is stable, so equal keys keep their order, and the result
//! depends on the positions only: the same seed gives the same numbering everywhere.

use crate::dem::setup::ParticleInit;

/// Spread the low 21 bits of `v` to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// The Morton key of cell (i, j, k).
fn key(i: u64, j: u64, k: u64) -> u64 {
    spread(i) | spread(j) << 1 | spread(k) << 2
}

/// Renumber `particles` along the Z-order curve of their centres.
pub fn sort_along_curve(particles: &mut [ParticleInit]) {
    if particles.len() < 2 {
        return;
    }
    let mut lo = particles[0].position;
    let mut hi = lo;
    for p in particles.iter() {
        lo = lo.inf(&p.position);
        hi = hi.sup(&p.position);
    }
    let cells = (1u64 << 21) as f64;
    let scale = (hi - lo).map(|e| if e > 0.0 { (cells - 1.0) / e } else { 0.0 });
    particles.sort_by_cached_key(|p| {
        let c = (p.position - lo).component_mul(&scale);
        key(c.x as u64, c.y as u64, c.z as u64)
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn keys_interleave_the_bits() {
        assert_eq!(key(1, 0, 0), 0b001);
        assert_eq!(key(0, 1, 0), 0b010);
        assert_eq!(key(0, 0, 1), 0b100);
        assert_eq!(key(3, 0, 0), 0b001_001);
        let max = (1 << 21) - 1;
        assert_eq!(key(max, max, max), (1u64 << 63) - 1);
    }

    #[test]
    fn the_eight_corners_of_a_cube_come_in_z_order() {
        let mut ps: Vec<ParticleInit> = (0..8)
            .rev()
            .map(|c: u32| ParticleInit {
                position: Vector3::new(
                    f64::from(c & 1),
                    f64::from(c >> 1 & 1),
                    f64::from(c >> 2 & 1),
                ),
                velocity: Vector3::zeros(),
                radius: 0.1,
                material: 0,
                fixed: false,
                tag: c,
            })
            .collect();
        sort_along_curve(&mut ps);
        let tags: Vec<u32> = ps.iter().map(|p| p.tag).collect();
        assert_eq!(tags, (0..8).collect::<Vec<_>>());
    }
}
