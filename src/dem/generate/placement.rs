//! Random sequential addition (RSA): radii are drawn first (a count, or until a target
//! solid or area fraction of the region is reached), optionally ordered largest first,
//! then each sphere in turn gets uniformly random trial centres in the region until one
//! overlaps neither a sphere placed before (of this or an earlier generator) nor a wall.
//!
//! Each trial costs O(1) (the [`SphereGrid`] looks at 27 cells, walls one by one), so a
//! fill costs O(N) trials times the mean number of trials per sphere, which stays small
//! well below the jamming limit. RSA cannot go beyond that limit: near a solid fraction
//! of ≈ 0.38 for equal spheres in 3D (Torquato & Stillinger), ≈ 0.547 area fraction for
//! equal discs in a plane (Feder 1980), a little more with a spread of sizes placed
//! largest first. The trials of one sphere are bounded (`max_attempts`); when they run
//! out, [`place`] returns [`PlacementError::Jammed`] with what was placed, never loops.

use nalgebra::Vector3;

use super::grid::SphereGrid;
use super::region::{Region, FIT_TOLERANCE};
use super::sizes::SizeDistribution;
use super::stream::Stream;
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::sphere_volume;
use crate::dem::setup::ParticleInit;

/// How many particles to place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Exactly this many.
    Count(usize),
    /// Until Σ (4/3)πr³ reaches this fraction of the region's volume.
    SolidFraction(f64),
    /// Until Σ πr² reaches this fraction of a layer region's area (volume/thickness).
    AreaFraction(f64),
}

/// In which order the drawn radii are placed (the placed particles are then numbered
/// along a space-filling curve, [`super::spatial_order`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// As drawn.
    #[default]
    Random,
    /// Largest first: the small ones fill the gaps, for denser fills.
    LargestFirst,
}

/// Parameters of one random fill.
#[derive(Debug, Clone)]
pub struct Placement {
    pub region: Region,
    pub sizes: SizeDistribution,
    pub target: Target,
    pub order: Order,
    /// Trial centres per sphere before giving up (≥ 1).
    pub max_attempts: u64,
    /// Material index of the particles.
    pub material: usize,
    /// Tag of the particles.
    pub tag: u32,
}

/// What must not be overlapped.
#[derive(Debug, Clone, Copy)]
pub struct Obstacles<'a> {
    /// Particles placed before.
    pub particles: &'a [ParticleInit],
    /// Walls of the scene.
    pub walls: &'a WallSet,
}

/// A finished fill.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    pub particles: Vec<ParticleInit>,
    /// Trial centres used in all.
    pub attempts: u64,
    /// Σ (4/3)πr³ / region volume reached.
    pub solid_fraction: f64,
    /// Σ πr² / (region volume / thickness) reached, for a layer region (a box or a
    /// polygon slab thinner than two of the largest diameters, or asked for an area
    /// fraction).
    pub area_fraction: Option<f64>,
}

/// Why a fill failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error(
        "a sphere of radius {radius} m does not fit in the region (it is thinner than the \
         diameter); use a larger region or smaller particles"
    )]
    DoesNotFit { radius: f64 },
    #[error("a layer fraction needs a layer region (a box or a polygon slab); use solid_fraction")]
    NotALayer,
    #[error(
        "random sequential addition jammed: placed {placed} of {requested} particles \
         (solid fraction {solid_fraction:.4}{area}) after {attempts} trial positions; no free \
         position in {max_attempts} trials for particle {next} (radius {radius:.4e} m). \
         Random sequential addition jams near a solid fraction of 0.38 in 3D and an area \
         fraction of 0.55 in a layer one particle thick; use a larger region, a smaller count \
         or fraction, order = \"largest_first\", or fill loosely and pour",
        next = placed + 1,
        area = area_fraction.map(|a| format!(", area fraction {a:.4}")).unwrap_or_default()
    )]
    Jammed {
        placed: usize,
        requested: usize,
        solid_fraction: f64,
        area_fraction: Option<f64>,
        attempts: u64,
        max_attempts: u64,
        radius: f64,
    },
}

/// The radii of a fill, in placing order, drawn from `s`.
pub(crate) fn draw_radii(p: &Placement, s: &mut Stream) -> Result<Vec<f64>, PlacementError> {
    let layer_area = p.region.layer_area();
    if matches!(p.target, Target::AreaFraction(_)) && layer_area.is_none() {
        return Err(PlacementError::NotALayer);
    }
    let mut radii = match p.target {
        Target::Count(n) => p.sizes.draw(s, n),
        Target::SolidFraction(f) => p.sizes.draw_volume(s, f * p.region.volume()),
        Target::AreaFraction(f) => p.sizes.draw_area(s, f * layer_area.unwrap_or(0.0)),
    };
    if p.order == Order::LargestFirst {
        // Stable: equal radii keep their draw order.
        radii.sort_by(|a, b| b.total_cmp(a));
    }
    Ok(radii)
}

/// Fill the region (see the module documentation) with the stream of `seed`.
pub fn place(p: &Placement, obstacles: Obstacles, seed: u64) -> Result<Placed, PlacementError> {
    let mut s = Stream::new(seed);
    let layer_area = p.region.layer_area();
    let radii = draw_radii(p, &mut s)?;
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    // The area fraction is reported for a layer region asked for one, or too thin to
    // hold two layers of the largest spheres.
    let area = layer_area.filter(|_| {
        matches!(p.target, Target::AreaFraction(_))
            || p.region.layer_thickness().is_some_and(|t| t < 4.0 * r_max)
            || p.region.is_flat()
    });
    if let Some(&r) = radii.iter().find(|&&r| !p.region.admits(r)) {
        return Err(PlacementError::DoesNotFit { radius: r });
    }
    let (lo, hi) = p.region.bounds();
    let mut grid = SphereGrid::new(lo, hi, r_max, radii.len());
    for q in obstacles.particles {
        grid.insert(q.position, q.radius);
    }
    let mut out = Vec::with_capacity(radii.len());
    let mut attempts = 0u64;
    let (mut volume, mut cross) = (0.0, 0.0);
    // A flat layer has no volume: its solid fraction is reported as 0.
    let solid = |volume: f64| {
        let v = p.region.volume();
        if v > 0.0 {
            volume / v
        } else {
            0.0
        }
    };
    let fractions = |volume: f64, cross: f64| (solid(volume), area.map(|a| cross / a));
    for (k, &r) in radii.iter().enumerate() {
        let mut found = None;
        for _ in 0..p.max_attempts {
            attempts += 1;
            let Some(c) = p.region.sample(&mut s, r) else {
                continue;
            };
            if grid.overlaps(&c, r) {
                continue;
            }
            let walls = obstacles.walls;
            let hits_wall = (0..walls.parts()).any(|part| {
                walls
                    .contact(part, &c, r)
                    .is_some_and(|g| g.overlap > FIT_TOLERANCE * r)
            });
            if !hits_wall {
                found = Some(c);
                break;
            }
        }
        let Some(c) = found else {
            let (solid_fraction, area_fraction) = fractions(volume, cross);
            return Err(PlacementError::Jammed {
                placed: k,
                requested: radii.len(),
                solid_fraction,
                area_fraction,
                attempts,
                max_attempts: p.max_attempts,
                radius: r,
            });
        };
        grid.insert(c, r);
        volume += sphere_volume(r);
        cross += std::f64::consts::PI * r * r;
        out.push(ParticleInit {
            position: c,
            velocity: Vector3::zeros(),
            radius: r,
            material: p.material,
            fixed: false,
            tag: p.tag,
        });
    }
    let (solid_fraction, area_fraction) = fractions(volume, cross);
    super::spatial_order::sort_along_curve(&mut out);
    Ok(Placed {
        particles: out,
        attempts,
        solid_fraction,
        area_fraction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::setup::{Wall, WallShape};

    fn unit_box() -> Region {
        Region::cuboid(Vector3::zeros(), Vector3::repeat(1.0)).unwrap()
    }

    #[test]
    fn count_is_placed_without_overlap_inside() {
        let p = Placement {
            region: unit_box(),
            sizes: SizeDistribution::Uniform { lo: 0.02, hi: 0.04 },
            target: Target::Count(2000),
            order: Order::Random,
            max_attempts: 10_000,
            material: 0,
            tag: 3,
        };
        let got = place(
            &p,
            Obstacles {
                particles: &[],
                walls: &WallSet::default(),
            },
            1,
        )
        .unwrap();
        assert_eq!(got.particles.len(), 2000);
        for (i, a) in got.particles.iter().enumerate() {
            assert!(p.region.contains(&a.position, a.radius));
            assert_eq!(a.tag, 3);
            for b in &got.particles[i + 1..] {
                assert!((a.position - b.position).norm() >= a.radius + b.radius);
            }
        }
    }

    #[test]
    fn jamming_is_reported_not_looped() {
        // Equal spheres at a requested solid fraction of 0.45, above RSA's 0.38.
        let p = Placement {
            region: unit_box(),
            sizes: SizeDistribution::Uniform { lo: 0.1, hi: 0.1 },
            target: Target::SolidFraction(0.45),
            order: Order::Random,
            max_attempts: 2000,
            material: 0,
            tag: 0,
        };
        match place(
            &p,
            Obstacles {
                particles: &[],
                walls: &WallSet::default(),
            },
            5,
        ) {
            Err(e @ PlacementError::Jammed { placed, .. }) => {
                assert!(placed > 10, "{e}");
                let msg = e.to_string();
                assert!(
                    msg.contains("0.38") && msg.contains("larger region"),
                    "{msg}"
                );
            }
            other => panic!("expected a jam, got {other:?}"),
        }
    }

    #[test]
    fn walls_and_earlier_particles_are_avoided() {
        let wall = WallSet::new(&[Wall {
            name: None,
            shape: WallShape::Plane {
                point: Vector3::new(0.0, 0.0, 0.5),
                normal: Vector3::new(0.0, 0.0, 1.0),
            },
            material: 0,
            porous: false,
        }]);
        let big = ParticleInit {
            position: Vector3::new(0.5, 0.5, 0.75),
            velocity: Vector3::zeros(),
            radius: 0.2,
            material: 0,
            fixed: true,
            tag: 0,
        };
        let p = Placement {
            region: unit_box(),
            sizes: SizeDistribution::Uniform { lo: 0.02, hi: 0.03 },
            target: Target::Count(500),
            order: Order::LargestFirst,
            max_attempts: 10_000,
            material: 0,
            tag: 0,
        };
        let got = place(
            &p,
            Obstacles {
                particles: std::slice::from_ref(&big),
                walls: &wall,
            },
            2,
        )
        .unwrap();
        for a in &got.particles {
            assert!(a.position.z - a.radius >= 0.5 - 1e-12);
            assert!((a.position - big.position).norm() >= a.radius + big.radius);
        }
        // Placed largest first, numbered along the curve.
        let mut sorted = got.particles.clone();
        crate::dem::generate::spatial_order::sort_along_curve(&mut sorted);
        assert_eq!(sorted, got.particles);
    }
}
