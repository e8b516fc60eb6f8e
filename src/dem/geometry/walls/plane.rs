//! `plane`: an infinite one-sided plane through `point` with unit `normal` towards the
//! particles.
//!
//! Signed distance d = (x − p)·n; δ = r − d; the normal from the sphere into the wall is
//! −n and the contact point x − d n lies on the plane (arm d). A particle whose centre is
//! behind the plane (d < 0) is pushed back to the front (δ > r). Unbounded: the broad
//! phase tests every particle against it at each rebuild.

use nalgebra::Vector3;

use crate::dem::geometry::narrow_phase::ContactGeometry;

/// A prepared plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point: Vector3<f64>,
    /// Unit normal towards the particles.
    pub normal: Vector3<f64>,
}

impl Plane {
    /// Signed distance of `x` from the plane (negative behind it) [m].
    #[inline]
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        (x - self.point).dot(&self.normal)
    }

    /// Contact of a sphere (centre `x`, radius `r`) with the plane.
    #[inline]
    pub fn contact(&self, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let dist = self.distance(x);
        let overlap = r - dist;
        (overlap > 0.0).then(|| ContactGeometry {
            normal: -self.normal,
            overlap,
            arm_a: dist,
            arm_b: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_point_on_the_plane() {
        let n = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let p = Plane {
            point: Vector3::new(0.5, -0.2, 0.1),
            normal: n,
        };
        let x = p.point + n * 0.07 + Vector3::new(2.0, -1.0, 0.0).cross(&n);
        let g = p.contact(&x, 0.1).unwrap();
        assert!((g.overlap - 0.03).abs() < 1e-14);
        assert!((g.normal + n).norm() < 1e-15);
        let cp = x + g.normal * g.arm_a;
        assert!(p.distance(&cp).abs() < 1e-14, "contact point on the plane");
        assert!((g.arm_a - (0.1 - g.overlap)).abs() < 1e-15);
        assert!(p.contact(&(p.point + n * 0.1001), 0.1).is_none());
        // behind the plane: pushed to the front
        let g = p.contact(&(p.point - n * 0.02), 0.1).unwrap();
        assert!((g.overlap - 0.12).abs() < 1e-14);
        assert!((g.arm_a + 0.02).abs() < 1e-14);
    }
}
