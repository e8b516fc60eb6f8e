//! `facet`: a finite planar convex polygon, given by its vertices in order around its
//! boundary (validated by [`validate`]).
//!
//! The closest point of the polygon to the sphere centre x is the projection of x onto
//! its plane when that falls inside the polygon (face contact, normal ∓n), else the
//! closest point of its boundary (edge or vertex contact, normal along the line from x to
//! that point). δ = r − |cp − x|, arm |cp − x|: the contact point is the closest point,
//! on the wall surface. Two-sided by default: a sphere on either side is pushed away from
//! the polygon. A one-sided facet touches only spheres whose centre is on the side of its
//! right-hand normal n (vertices counter-clockwise seen from the particles).
//!
//! Several facets sharing an edge are independent walls: a sphere touching the shared
//! edge from the convex side is pushed by each of them (as with YADE's `Facet` bodies).

use nalgebra::Vector3;

use super::Aabb;
use crate::dem::geometry::narrow_phase::{towards_point, ContactGeometry};

/// Relative tolerance of the planarity test (vertex off the plane / facet size).
pub const PLANAR_TOLERANCE: f64 = 1e-9;

/// Unit normal of a planar convex polygon by the right-hand rule of its vertex order,
/// or why the vertices do not make one (vertex indices from 0).
pub fn validate(vertices: &[Vector3<f64>]) -> Result<Vector3<f64>, String> {
    let n = vertices.len();
    if n < 3 {
        return Err(format!("a facet needs at least 3 vertices, got {n}"));
    }
    let mut lo = vertices[0];
    let mut hi = vertices[0];
    for v in vertices {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let size = (hi - lo).norm();
    // Newell's normal: 2 × area along n.
    let mut newell = Vector3::zeros();
    for i in 0..n {
        newell += vertices[i].cross(&vertices[(i + 1) % n]);
    }
    let area2 = newell.norm();
    if !(size > 0.0) || !(area2 > 1e-12 * size * size) {
        return Err("the vertices enclose no area (repeated or collinear vertices)".to_string());
    }
    let normal = newell / area2;
    let centroid = vertices.iter().sum::<Vector3<f64>>() / n as f64;
    for (i, v) in vertices.iter().enumerate() {
        let off = (v - centroid).dot(&normal);
        if off.abs() > PLANAR_TOLERANCE * size {
            return Err(format!(
                "the vertices are not coplanar: vertex {i} lies {:.3e} m off the plane of \
                 the facet (allowed: {PLANAR_TOLERANCE:e} of the facet size {size:.3e} m)",
                off.abs()
            ));
        }
    }
    // Convex and simple: every turn to the same side, once around in total.
    let mut turning = 0.0;
    for i in 0..n {
        let a = vertices[(i + n - 1) % n];
        let b = vertices[i];
        let c = vertices[(i + 1) % n];
        let (e1, e2) = (b - a, c - b);
        if !(e1.norm() > 1e-12 * size) {
            return Err(format!("vertices {} and {i} coincide", (i + n - 1) % n));
        }
        let cross = e1.cross(&e2).dot(&normal);
        if !(cross > 1e-12 * size * size) {
            return Err(format!(
                "the polygon is not strictly convex at vertex {i} (give the vertices of a \
                 convex polygon in order around its boundary, without collinear vertices)"
            ));
        }
        turning += cross.atan2(e1.dot(&e2));
    }
    if (turning - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(
            "the vertices wind around more than once (a self-intersecting polygon); give \
             them in order around the boundary of a convex polygon"
                .to_string(),
        );
    }
    Ok(normal)
}

/// A prepared convex polygon.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet {
    vertices: Vec<Vector3<f64>>,
    /// Unit normal (right-hand rule of the vertex order).
    normal: Vector3<f64>,
    /// In-plane outward unit normal of edge i (from vertex i to i + 1).
    edge_out: Vec<Vector3<f64>>,
    one_sided: bool,
    bounds: Aabb,
}

impl Facet {
    /// Prepare a validated polygon ([`validate`]).
    pub fn new(vertices: &[Vector3<f64>], one_sided: bool) -> Self {
        let normal = validate(vertices).expect("facet validated by the case loader");
        let n = vertices.len();
        let edge_out = (0..n)
            .map(|i| {
                (vertices[(i + 1) % n] - vertices[i])
                    .cross(&normal)
                    .normalize()
            })
            .collect();
        Facet {
            vertices: vertices.to_vec(),
            normal,
            edge_out,
            one_sided,
            bounds: Aabb::of_points(vertices),
        }
    }

    /// Unit normal by the right-hand rule of the vertex order.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Closest point of the polygon to `x` and the signed height of `x` above its plane.
    fn closest(&self, x: &Vector3<f64>) -> (Vector3<f64>, f64) {
        let v = &self.vertices;
        let h = (x - v[0]).dot(&self.normal);
        let q = x - self.normal * h;
        let inside = v
            .iter()
            .zip(&self.edge_out)
            .all(|(vi, out)| (q - vi).dot(out) <= 0.0);
        if inside {
            return (q, h);
        }
        let n = v.len();
        let mut best = (f64::INFINITY, q);
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let e = b - a;
            let t = ((q - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            let p = a + e * t;
            let d2 = (p - q).norm_squared();
            if d2 < best.0 {
                best = (d2, p);
            }
        }
        (best.1, h)
    }

    /// Distance from `x` to the polygon (either side) [m].
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        (self.closest(x).0 - x).norm()
    }

    /// Contact of a sphere (centre `x`, radius `r`) with the polygon.
    pub fn contact(&self, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let (cp, h) = self.closest(x);
        if self.one_sided && h <= 0.0 {
            return None;
        }
        let dist = (cp - x).norm();
        if dist == 0.0 {
            // Centre on the polygon: push it to the front.
            return Some(ContactGeometry {
                normal: -self.normal,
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

    /// A unit square in the plane z = 0.1, rotated about x by 30°.
    fn tilted_square() -> (Facet, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (s, c) = 30f64.to_radians().sin_cos();
        let ex = v(1.0, 0.0, 0.0);
        let ey = v(0.0, c, s);
        let o = v(0.2, -0.3, 0.1);
        let verts = [o, o + ex, o + ex + ey, o + ey];
        (Facet::new(&verts, false), o, ex, ey)
    }

    fn on_surface(f: &Facet, x: &Vector3<f64>, g: &ContactGeometry) {
        let cp = x + g.normal * g.arm_a;
        assert!(f.distance(&cp) < 1e-14, "contact point on the facet");
        assert!((g.arm_a - (cp - x).norm()).abs() < 1e-14);
        assert!((g.normal.norm() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn face_edge_and_vertex_contacts() {
        let (f, o, ex, ey) = tilted_square();
        let n = f.normal();
        let r = 0.1;
        // face, both sides
        for side in [1.0, -1.0] {
            let x = o + ex * 0.4 + ey * 0.5 + n * (side * 0.08);
            let g = f.contact(&x, r).unwrap();
            assert!((g.overlap - 0.02).abs() < 1e-14);
            assert!((g.normal + n * side).norm() < 1e-14);
            on_surface(&f, &x, &g);
        }
        // edge: beyond the edge o..o+ex, 0.06 out in the plane and 0.06 above
        let x = o + ex * 0.5 - ey * 0.06 + n * 0.06;
        let g = f.contact(&x, r).unwrap();
        let d = (0.06f64 * 0.06 * 2.0).sqrt();
        assert!((g.overlap - (r - d)).abs() < 1e-14);
        let want = (ey * 0.06 - n * 0.06) / d;
        assert!((g.normal - want).norm() < 1e-14, "edge normal {}", g.normal);
        on_surface(&f, &x, &g);
        // vertex o + ex + ey, diagonally outside
        let x = o + ex + ey + (ex + ey) * 0.03 + n * 0.04;
        let g = f.contact(&x, r).unwrap();
        let dvec = (ex + ey) * 0.03 + n * 0.04;
        assert!((g.overlap - (r - dvec.norm())).abs() < 1e-14);
        assert!(
            (g.normal + dvec / dvec.norm()).norm() < 1e-14,
            "vertex normal"
        );
        on_surface(&f, &x, &g);
        // out of reach of the edge although within r of its plane
        assert!(f.contact(&(o - ey * 0.09 + n * 0.05), r).is_none());
    }

    #[test]
    fn one_sided_facet_ignores_the_back() {
        let verts = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let f = Facet::new(&verts, true);
        assert!(f.contact(&v(0.2, 0.2, 0.05), 0.1).is_some());
        assert!(f.contact(&v(0.2, 0.2, -0.05), 0.1).is_none());
    }

    #[test]
    fn validation_names_the_fault() {
        let sq = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(0.0, 1.0, 0.0),
        ];
        assert!(validate(&sq).is_ok());
        let mut bent = sq;
        bent[2].z = 0.01;
        let e = validate(&bent).unwrap_err();
        assert!(e.contains("not coplanar") && e.contains("vertex"), "{e}");
        let dart = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.3, 0.3, 0.0),
            v(0.0, 1.0, 0.0),
        ];
        let e = validate(&dart).unwrap_err();
        assert!(e.contains("not strictly convex at vertex 2"), "{e}");
        let e = validate(&sq[..2]).unwrap_err();
        assert!(e.contains("at least 3"), "{e}");
        let line = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0)];
        assert!(validate(&line).unwrap_err().contains("no area"));
        // a pentagram turns the same way at every vertex but winds twice
        let star: Vec<_> = (0..5)
            .map(|k| {
                let a = (k as f64) * 4.0 * std::f64::consts::PI / 5.0;
                v(a.cos(), a.sin(), 0.0)
            })
            .collect();
        assert!(validate(&star).is_err());
    }
}
