//! Narrow phase: the exact geometry of one contact, and the sphere–sphere case.
//!
//! The sphere–wall cases are in [`super::walls`], one file per wall kind. Every function
//! returns `None` when the bodies do not overlap (SPEC §3.1: a contact exists while
//! δ > 0).

use nalgebra::Vector3;

use crate::dem::lanes::{Real, V3};

/// Geometry of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal pointing from the first body (sphere `a`) towards the second (a
    /// sphere, or into a wall).
    pub normal: Vector3<f64>,
    /// Overlap δ > 0 [m].
    pub overlap: f64,
    /// Signed distance from the centre of `a` to the contact point along `normal` [m]:
    /// r_a − δ/2 between two spheres (the middle of the overlap), and for a wall the
    /// distance from the centre to the wall surface, r − δ, where the contact point lies
    /// (negative when the centre is inside a solid block).
    pub arm_a: f64,
    /// Distance from the centre of a second sphere to the contact point, against
    /// `normal` [m]: |x_b − x_a| − `arm_a`; 0 for a wall.
    pub arm_b: f64,
}

/// Sphere–sphere: δ = r_a + r_b − |x_b − x_a|.
#[inline]
pub fn contact_sphere_sphere(
    xa: &Vector3<f64>,
    ra: f64,
    xb: &Vector3<f64>,
    rb: f64,
) -> Option<ContactGeometry> {
    let d = xb - xa;
    let dist2 = d.norm_squared();
    if !spheres_touch(dist2, ra, rb) {
        return None;
    }
    let g = sphere_sphere(d.into(), dist2, ra, rb);
    Some(ContactGeometry {
        normal: g.normal.into(),
        overlap: g.overlap,
        arm_a: g.arm_a,
        arm_b: g.arm_b,
    })
}

/// Whether two spheres at squared distance `dist2` (x_b − x_a) overlap: δ > 0, and not
/// at one centre (no normal).
#[inline(always)]
pub fn spheres_touch(dist2: f64, ra: f64, rb: f64) -> bool {
    let sum = ra + rb;
    !(dist2 >= sum * sum || dist2 == 0.0)
}

/// The geometry of two touching spheres ([`spheres_touch`]), one pair or four in lanes
/// (`d` = x_b − x_a, `dist2` = |d|²): the one kernel of every sphere–sphere contact.
#[inline(always)]
pub fn sphere_sphere<T: Real>(d: V3<T>, dist2: T, ra: T, rb: T) -> LaneGeometry<T> {
    let sum = ra + rb;
    let dist = dist2.sqrt();
    let overlap = sum - dist;
    let arm_a = ra - T::splat(0.5) * overlap;
    LaneGeometry {
        normal: d.over(dist),
        overlap,
        arm_a,
        arm_b: dist - arm_a,
    }
}

/// [`ContactGeometry`] of one contact or of four in lanes.
#[derive(Debug, Clone, Copy)]
pub struct LaneGeometry<T> {
    pub normal: V3<T>,
    pub overlap: T,
    pub arm_a: T,
    pub arm_b: T,
}

/// The geometry of a sphere (centre `x`, radius `r`) touching a wall surface at its
/// closest point `cp` at distance `dist` (> 0) from the centre: normal (cp − x)/dist,
/// δ = r − dist, arm = dist. `None` when dist ≥ r.
#[inline]
pub(crate) fn towards_point(
    x: &Vector3<f64>,
    r: f64,
    cp: &Vector3<f64>,
    dist: f64,
) -> Option<ContactGeometry> {
    (dist < r && dist > 0.0).then(|| ContactGeometry {
        normal: (cp - x) / dist,
        overlap: r - dist,
        arm_a: dist,
        arm_b: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_sphere_overlap_and_normal() {
        let g = contact_sphere_sphere(&Vector3::zeros(), 0.1, &Vector3::new(0.0, 0.0, 0.18), 0.1)
            .unwrap();
        assert!((g.overlap - 0.02).abs() < 1e-15);
        assert_eq!(g.normal, Vector3::new(0.0, 0.0, 1.0));
        assert!((g.arm_a - 0.09).abs() < 1e-15);
        assert!(
            contact_sphere_sphere(&Vector3::zeros(), 0.1, &Vector3::new(0.0, 0.0, 0.2), 0.1)
                .is_none()
        );
    }
}
