//! `block`: a solid axis-aligned block [min, max]; particles live outside it.
//!
//! Outside, the closest point of the block to the sphere centre x is x clamped to
//! [min, max]: normal (cp − x)/|cp − x|, δ = r − |cp − x|, arm |cp − x|. A centre inside
//! the block (a deep penetration) is pushed out through the nearest face, at depth d
//! below it: the normal is minus that face's outward normal, δ = r + d, and the contact
//! point on the face lies at x + d·n_out, i.e. at arm r − δ = −d along the normal.
//! Earlier versions put that arm at r − δ/2 (half-way into the overlap, YADE's `Box`
//! convention) while using the surface point outside; every wall kind now puts its
//! contact point on the wall surface.

use nalgebra::Vector3;

use super::Aabb;
use crate::dem::geometry::narrow_phase::{towards_point, ContactGeometry};

/// A prepared block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Block {
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }

    #[inline]
    fn clamp(&self, x: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            x.x.clamp(self.min.x, self.max.x),
            x.y.clamp(self.min.y, self.max.y),
            x.z.clamp(self.min.z, self.max.z),
        )
    }

    /// Depth of `x` below the nearest face and that face's outward normal (centre inside).
    fn nearest_face(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let mut best = (f64::INFINITY, Vector3::zeros());
        for axis in 0..3 {
            let lo = x[axis] - self.min[axis];
            let hi = self.max[axis] - x[axis];
            if lo < best.0 {
                let mut n = Vector3::zeros();
                n[axis] = -1.0;
                best = (lo, n);
            }
            if hi < best.0 {
                let mut n = Vector3::zeros();
                n[axis] = 1.0;
                best = (hi, n);
            }
        }
        best
    }

    /// Signed distance from `x` to the block surface (negative inside) [m].
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        let d = (self.clamp(x) - x).norm();
        if d > 0.0 {
            d
        } else {
            -self.nearest_face(x).0
        }
    }

    /// Contact of a sphere (centre `x`, radius `r`) with the block.
    pub fn contact(&self, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let cp = self.clamp(x);
        let dist2 = (cp - x).norm_squared();
        if dist2 > 0.0 {
            if dist2 >= r * r {
                return None;
            }
            return towards_point(x, r, &cp, dist2.sqrt());
        }
        let (depth, out) = self.nearest_face(x);
        Some(ContactGeometry {
            normal: -out,
            overlap: r + depth,
            arm_a: -depth,
            arm_b: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_edge_and_inside_arms_reach_the_surface() {
        let b = Block {
            min: Vector3::new(-1.0, -1.0, -1.0),
            max: Vector3::new(1.0, 1.0, 0.0),
        };
        let r = 0.1;
        // above the top face
        let x = Vector3::new(0.0, 0.0, 0.09);
        let g = b.contact(&x, r).unwrap();
        assert!((g.overlap - 0.01).abs() < 1e-15);
        assert_eq!(g.normal, Vector3::new(0.0, 0.0, -1.0));
        assert!((x + g.normal * g.arm_a).z.abs() < 1e-15);
        assert!(b.contact(&Vector3::new(0.0, 0.0, 0.11), r).is_none());
        // beyond the edge x = 1, z = 0
        let x = Vector3::new(1.05, 0.3, 0.05);
        let g = b.contact(&x, r).unwrap();
        let d = (2.0f64 * 0.05 * 0.05).sqrt();
        assert!((g.overlap - (r - d)).abs() < 1e-15);
        assert!((g.normal - Vector3::new(-0.05, 0.0, -0.05) / d).norm() < 1e-15);
        assert!(((x + g.normal * g.arm_a) - Vector3::new(1.0, 0.3, 0.0)).norm() < 1e-15);
        // centre 0.03 below the top face: pushed up, contact point on the top face
        let x = Vector3::new(0.2, 0.1, -0.03);
        let g = b.contact(&x, r).unwrap();
        assert!((g.overlap - 0.13).abs() < 1e-15);
        assert_eq!(g.normal, Vector3::new(0.0, 0.0, -1.0));
        assert!((g.arm_a - (r - g.overlap)).abs() < 1e-15);
        let cp = x + g.normal * g.arm_a;
        assert!(cp.z.abs() < 1e-15, "contact point {cp} on the top face");
        assert!((b.distance(&x) + 0.03).abs() < 1e-15);
    }
}
