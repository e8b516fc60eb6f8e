//! Narrow phase: exact contact geometry of a sphere with a sphere or a wall.
//!
//! Each function returns `None` when the bodies do not overlap (SPEC §3.1: a contact
//! exists while δ > 0). To add a wall shape, add a `WallShape` variant and its arm in
//! [`contact_sphere_wall`].

use nalgebra::Vector3;

use crate::dem::setup::WallShape;

/// Geometry of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal pointing from the first body (sphere `a`) towards the second.
    pub normal: Vector3<f64>,
    /// Overlap δ > 0 [m].
    pub overlap: f64,
    /// Distance from the centre of `a` to the contact point along `normal` [m].
    pub arm_a: f64,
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
    let sum = ra + rb;
    if dist2 >= sum * sum || dist2 == 0.0 {
        return None;
    }
    let dist = dist2.sqrt();
    let overlap = sum - dist;
    Some(ContactGeometry {
        normal: d / dist,
        overlap,
        arm_a: ra - 0.5 * overlap,
    })
}

/// Sphere–wall: δ = r − (distance from the centre to the wall). The normal points from
/// the sphere into the wall.
#[inline]
pub fn contact_sphere_wall(x: &Vector3<f64>, r: f64, wall: &WallShape) -> Option<ContactGeometry> {
    match wall {
        WallShape::Plane { point, normal } => {
            let dist = (x - point).dot(normal);
            let overlap = r - dist;
            (overlap > 0.0).then(|| ContactGeometry {
                normal: -normal,
                overlap,
                arm_a: r - overlap,
            })
        }
        WallShape::Box { min, max } => {
            let closest = Vector3::new(
                x.x.clamp(min.x, max.x),
                x.y.clamp(min.y, max.y),
                x.z.clamp(min.z, max.z),
            );
            let d = closest - x;
            let dist2 = d.norm_squared();
            if dist2 > 0.0 {
                if dist2 >= r * r {
                    return None;
                }
                let dist = dist2.sqrt();
                let overlap = r - dist;
                return Some(ContactGeometry {
                    normal: d / dist,
                    overlap,
                    arm_a: dist,
                });
            }
            // Centre inside the box: push out through the nearest face.
            let mut best = (f64::INFINITY, Vector3::zeros());
            for axis in 0..3 {
                let lo = x[axis] - min[axis];
                let hi = max[axis] - x[axis];
                if lo < best.0 {
                    let mut n = Vector3::zeros();
                    n[axis] = 1.0;
                    best = (lo, n);
                }
                if hi < best.0 {
                    let mut n = Vector3::zeros();
                    n[axis] = -1.0;
                    best = (hi, n);
                }
            }
            Some(ContactGeometry {
                normal: best.1,
                overlap: r + best.0,
                arm_a: r - 0.5 * (r + best.0),
            })
        }
    }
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
        assert!(
            contact_sphere_sphere(&Vector3::zeros(), 0.1, &Vector3::new(0.0, 0.0, 0.2), 0.1)
                .is_none()
        );
    }

    #[test]
    fn sphere_plane_and_box() {
        let plane = WallShape::Plane {
            point: Vector3::zeros(),
            normal: Vector3::new(0.0, 0.0, 1.0),
        };
        let g = contact_sphere_wall(&Vector3::new(0.0, 0.0, 0.09), 0.1, &plane).unwrap();
        assert!((g.overlap - 0.01).abs() < 1e-15);
        assert_eq!(g.normal, Vector3::new(0.0, 0.0, -1.0));
        let bx = WallShape::Box {
            min: Vector3::new(-1.0, -1.0, -1.0),
            max: Vector3::new(1.0, 1.0, 0.0),
        };
        let g = contact_sphere_wall(&Vector3::new(0.0, 0.0, 0.09), 0.1, &bx).unwrap();
        assert!((g.overlap - 0.01).abs() < 1e-15);
        assert_eq!(g.normal, Vector3::new(0.0, 0.0, -1.0));
        assert!(contact_sphere_wall(&Vector3::new(0.0, 0.0, 0.11), 0.1, &bx).is_none());
    }
}
