//! `box`: an axis-aligned container [min, max] of thin rigid faces holding particles
//! inside; the faces listed as open are absent.
//!
//! Each closed face is a part of the wall (one contact per face, so a sphere in a corner
//! touches two or three faces, as it should). A face is the rectangle at `min[a]` or
//! `max[a]` of its axis a; its closest point to the sphere centre x is x clamped to the
//! rectangle, the normal points from x to that point, δ = r − |cp − x| and the arm
//! |cp − x| (the contact point on the face). The faces are thin: a particle outside is
//! kept out just as one inside is kept in.
//!
//! Seams. Outside a closed edge (or corner) the faces meeting there would all report the
//! same closest point, or one of them a point that also belongs to its neighbour; the
//! sphere touches the container once there. So a face whose closest point lies on its
//! boundary with a closed neighbour gives way to that neighbour when the neighbour's
//! closest point is nearer (or as near and the neighbour comes first in
//! [`BoxFace::ALL`]). Inside the box no closest point lies on a face boundary, so every
//! face in reach makes its contact.

use nalgebra::Vector3;

use super::Aabb;
use crate::dem::geometry::narrow_phase::{towards_point, ContactGeometry};
use crate::dem::setup::BoxFace;

/// A prepared container.
#[derive(Debug, Clone, PartialEq)]
pub struct Container {
    min: Vector3<f64>,
    max: Vector3<f64>,
    closed: [bool; 6],
    /// Closed faces in [`BoxFace::ALL`] order: the parts.
    faces: Vec<BoxFace>,
}

impl Container {
    pub fn new(min: Vector3<f64>, max: Vector3<f64>, open: &[BoxFace]) -> Self {
        let mut closed = [true; 6];
        for f in open {
            closed[*f as usize] = false;
        }
        let faces = BoxFace::ALL
            .into_iter()
            .filter(|f| closed[*f as usize])
            .collect();
        Container {
            min,
            max,
            closed,
            faces,
        }
    }

    /// Number of parts (closed faces).
    pub fn parts(&self) -> usize {
        self.faces.len()
    }

    /// The face of part `part`.
    pub fn face(&self, part: usize) -> BoxFace {
        self.faces[part]
    }

    /// Bounds of part `part` (a flat rectangle).
    pub fn bounds(&self, part: usize) -> Aabb {
        let f = self.faces[part];
        let (a, c) = (f.axis(), self.plane(f));
        let (mut lo, mut hi) = (self.min, self.max);
        lo[a] = c;
        hi[a] = c;
        Aabb { min: lo, max: hi }
    }

    fn plane(&self, f: BoxFace) -> f64 {
        if f.is_high() {
            self.max[f.axis()]
        } else {
            self.min[f.axis()]
        }
    }

    /// Closest point of face `f` to `x`.
    #[inline]
    fn closest(&self, f: BoxFace, x: &Vector3<f64>) -> Vector3<f64> {
        let mut cp = Vector3::new(
            x.x.clamp(self.min.x, self.max.x),
            x.y.clamp(self.min.y, self.max.y),
            x.z.clamp(self.min.z, self.max.z),
        );
        cp[f.axis()] = self.plane(f);
        cp
    }

    /// Distance from `x` to part `part` [m].
    pub fn distance(&self, part: usize, x: &Vector3<f64>) -> f64 {
        (self.closest(self.faces[part], x) - x).norm()
    }

    /// Contact of a sphere (centre `x`, radius `r`) with part `part`.
    pub fn contact(&self, part: usize, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let f = self.faces[part];
        let cp = self.closest(f, x);
        let dist = (cp - x).norm();
        if dist >= r {
            return None;
        }
        // Seams with closed neighbours (see the module documentation).
        for b in (0..3).filter(|&b| b != f.axis()) {
            let g = if x[b] < self.min[b] {
                BoxFace::ALL[2 * b]
            } else if x[b] > self.max[b] {
                BoxFace::ALL[2 * b + 1]
            } else {
                continue;
            };
            if self.closed[g as usize] {
                let dg = (self.closest(g, x) - x).norm();
                if dg < dist || (dg == dist && (g as usize) < (f as usize)) {
                    return None;
                }
            }
        }
        if dist == 0.0 {
            // Centre on the face: push it into the box.
            let mut n = Vector3::zeros();
            n[f.axis()] = if f.is_high() { 1.0 } else { -1.0 };
            return Some(ContactGeometry {
                normal: n,
                overlap: r,
                arm_a: 0.0,
                arm_b: 0.0,
            });
        }
        towards_point(x, r, &cp, dist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn contacts(c: &Container, x: &Vector3<f64>, r: f64) -> Vec<(BoxFace, ContactGeometry)> {
        (0..c.parts())
            .filter_map(|p| c.contact(p, x, r).map(|g| (c.face(p), g)))
            .collect()
    }

    #[test]
    fn inside_floor_corner_and_open_top() {
        let c = Container::new(v(0.0, 0.0, 0.0), v(1.0, 2.0, 3.0), &[BoxFace::Zmax]);
        assert_eq!(c.parts(), 5);
        let r = 0.1;
        // on the floor
        let x = v(0.5, 1.0, 0.08);
        let k = contacts(&c, &x, r);
        assert_eq!(k.len(), 1);
        let (f, g) = k[0];
        assert_eq!(f, BoxFace::Zmin);
        assert!((g.overlap - 0.02).abs() < 1e-15);
        assert_eq!(g.normal, v(0.0, 0.0, -1.0));
        let cp = x + g.normal * g.arm_a;
        assert!(cp.z.abs() < 1e-15, "contact point on the floor");
        // in the corner of floor, xmin and ymin: three contacts
        let k = contacts(&c, &v(0.09, 0.05, 0.07), r);
        let faces: Vec<_> = k.iter().map(|(f, _)| *f).collect();
        assert_eq!(faces, vec![BoxFace::Xmin, BoxFace::Ymin, BoxFace::Zmin]);
        for (f, g) in &k {
            let mut n = Vector3::zeros();
            n[f.axis()] = -1.0;
            assert_eq!(g.normal, n);
        }
        // the open top lets a sphere out; above it the rim of a side wall is an edge
        assert!(contacts(&c, &v(0.5, 1.0, 2.95), r).is_empty());
        let x = v(0.05, 1.0, 3.05);
        let k = contacts(&c, &x, r);
        assert_eq!(k.len(), 1);
        let (f, g) = k[0];
        assert_eq!(f, BoxFace::Xmin);
        let d = (0.05f64 * 0.05 * 2.0).sqrt();
        // (3.05 − 3 is 0.05 to 2e-16 only)
        assert!((g.overlap - (r - d)).abs() < 1e-14);
        assert!((g.normal - v(-0.05, 0.0, -0.05) / d).norm() < 1e-14);
        assert!(((x + g.normal * g.arm_a) - v(0.0, 1.0, 3.0)).norm() < 1e-14);
    }

    #[test]
    fn outside_a_closed_edge_one_contact() {
        let c = Container::new(v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), &[]);
        let r = 0.1;
        // outside the bottom edge along y (faces xmin and zmin)
        let x = v(-0.05, 0.5, -0.04);
        let k = contacts(&c, &x, r);
        assert_eq!(k.len(), 1, "{k:?}");
        let g = k[0].1;
        let d = (0.05f64 * 0.05 + 0.04 * 0.04).sqrt();
        assert!((g.overlap - (r - d)).abs() < 1e-15);
        assert!((g.normal - v(0.05, 0.0, 0.04) / d).norm() < 1e-15);
        // outside the floor near that edge: only the floor
        let k = contacts(&c, &v(0.03, 0.5, -0.06), r);
        assert_eq!(k.len(), 1);
        assert_eq!(k[0].0, BoxFace::Zmin);
        assert!((k[0].1.overlap - 0.04).abs() < 1e-15);
        // outside a corner
        let k = contacts(&c, &v(1.03, 1.03, 1.03), r);
        assert_eq!(k.len(), 1);
    }
}
