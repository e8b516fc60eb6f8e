//! Colour bands: tags by initial position in equal-thickness bands (SPEC §4.5 step 2,
//! twelve bands by initial height, to show the wall effect as the bands curve).

use crate::dem::setup::ParticleInit;

/// Tag `particles` by the coordinate `axis` (0, 1, 2) of their centres in `count` bands
/// of equal thickness over the extent of those centres: band k (0 at the low end) gets
/// tag `first_tag + k`; the particle at the top end belongs to the last band.
pub fn tag_bands(particles: &mut [ParticleInit], axis: usize, count: u32, first_tag: u32) {
    if particles.is_empty() || count == 0 {
        return;
    }
    let (lo, hi) = particles
        .iter()
        .map(|p| p.position[axis])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let width = hi - lo;
    for p in particles {
        let k = if width > 0.0 {
            (((p.position[axis] - lo) / width * f64::from(count)).floor() as u32).min(count - 1)
        } else {
            0
        };
        p.tag = first_tag + k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn equal_thickness_bands() {
        let mut ps: Vec<ParticleInit> = (0..=120)
            .map(|i| ParticleInit {
                position: Vector3::new(0.0, 0.0, i as f64),
                velocity: Vector3::zeros(),
                radius: 0.5,
                material: 0,
                fixed: false,
                tag: 0,
            })
            .collect();
        tag_bands(&mut ps, 2, 12, 100);
        assert_eq!(ps[0].tag, 100);
        assert_eq!(ps[9].tag, 100);
        assert_eq!(ps[10].tag, 101);
        assert_eq!(ps[120].tag, 111);
    }
}
