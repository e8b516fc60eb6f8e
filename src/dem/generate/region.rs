//! Regions that generated particles must lie in, fully: a sphere of radius r fits when
//! its centre is at least r from every boundary (within 1e-9·r, the tolerance of the
//! initial-overlap check).
//!
//! * [`Region::cuboid`]: an axis-aligned box.
//! * [`Region::polygon`]: a convex polygon in a coordinate plane extruded over a span
//!   along the plane's normal axis (a 2D slab one particle thick, the 2D hopper of
//!   SPEC §4.6); a span of zero width, [y, y], is a flat layer: every centre on that plane
//!   (spheres as disks, for a plane-strain assembly whatever the sizes).
//! * [`Region::polyhedron`]: a bounded convex polyhedron, the intersection of half-spaces
//!   `(x − point)·normal ≥ 0`, the normal pointing into the region as for a plane wall
//!   (the dumping bin of SPEC §4.6 with its 30°-inclined floor).
//! * [`Region::cylinder`]: a solid circular cylinder of any axis.
//!
//! Centres are drawn uniformly over the region's bounding box shrunk by r and kept when
//! the sphere fits, so they are uniform over the admissible centres.

use nalgebra::{Matrix3, Vector3};

use super::stream::Stream;

/// Relative tolerance of "at least r from the boundary" (as the initial-overlap check).
pub const FIT_TOLERANCE: f64 = 1e-9;

/// Draws from the shrunk bounding box per [`Region::sample`] call before it gives up.
const SAMPLE_TRIES: usize = 1000;

/// A half-space `normal·x ≥ offset`, `normal` a unit vector into the region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    pub normal: Vector3<f64>,
    pub offset: f64,
}

impl HalfSpace {
    /// The half-space on the side `normal` points to of the plane through `point`.
    pub fn through(point: Vector3<f64>, normal: Vector3<f64>) -> Self {
        let n = normal.normalize();
        HalfSpace {
            normal: n,
            offset: n.dot(&point),
        }
    }

    /// Signed distance of `x` from the boundary plane, positive inside [m].
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        self.normal.dot(x) - self.offset
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Shape {
    /// Intersection of half-spaces (box, polygon slab, polyhedron).
    Polytope(Vec<HalfSpace>),
    Cylinder {
        base: Vector3<f64>,
        axis: Vector3<f64>,
        radius: f64,
        height: f64,
    },
}

/// A region particles are generated in.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    shape: Shape,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    volume: f64,
    /// Thickness of a layer region (box: its smallest extent; polygon: its span) [m].
    layer_thickness: Option<f64>,
    /// The flat layer's axis (a polygon of zero span): centres on its plane.
    flat: Option<usize>,
    /// Area of a layer region [m²].
    area: Option<f64>,
}

impl Region {
    /// Axis-aligned box [min, max] (each component of `max` above `min`).
    pub fn cuboid(min: Vector3<f64>, max: Vector3<f64>) -> Result<Region, String> {
        if (0..3).any(|a| !(max[a] > min[a])) {
            return Err("each component of `max` must exceed `min`".into());
        }
        let mut planes = Vec::with_capacity(6);
        for a in 0..3 {
            let mut e = Vector3::zeros();
            e[a] = 1.0;
            planes.push(HalfSpace {
                normal: e,
                offset: min[a],
            });
            planes.push(HalfSpace {
                normal: -e,
                offset: -max[a],
            });
        }
        let ext = max - min;
        Ok(Region {
            shape: Shape::Polytope(planes),
            lo: min,
            hi: max,
            volume: ext.x * ext.y * ext.z,
            layer_thickness: Some(ext.min()),
            flat: None,
            area: Some(ext.x * ext.y * ext.z / ext.min()),
        })
    }

    /// Convex polygon in the plane normal to coordinate `axis` (0, 1, 2), extruded over
    /// `span` = [from, to] along that axis. `vertices` are in the coordinates of the two
    /// other axes in increasing order (axis y: (x, z)), in either orientation.
    pub fn polygon(axis: usize, vertices: &[[f64; 2]], span: [f64; 2]) -> Result<Region, String> {
        if axis > 2 {
            return Err("the axis must be x, y or z".into());
        }
        if vertices.len() < 3 {
            return Err(format!(
                "a polygon needs at least 3 vertices, {} given",
                vertices.len()
            ));
        }
        if !(span[1] >= span[0]) {
            return Err(format!(
                "the span [{}, {}] must not have its second value below the first (equal \
                 values: a flat layer, every centre on that plane)",
                span[0], span[1]
            ));
        }
        let flat = span[1] == span[0];
        let (u, v) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let n = vertices.len();
        // Orientation from the shoelace area.
        let mut area2 = 0.0;
        for k in 0..n {
            let (p, q) = (vertices[k], vertices[(k + 1) % n]);
            area2 += p[0] * q[1] - q[0] * p[1];
        }
        if !(area2.abs() > 0.0) {
            return Err("the polygon has zero area".into());
        }
        let sign = area2.signum();
        let scale = vertices
            .iter()
            .map(|p| p[0].abs().max(p[1].abs()))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut planes = Vec::with_capacity(n + 2);
        for k in 0..n {
            let (p, q, w) = (vertices[k], vertices[(k + 1) % n], vertices[(k + 2) % n]);
            let e = [q[0] - p[0], q[1] - p[1]];
            let f = [w[0] - q[0], w[1] - q[1]];
            let turn = (e[0] * f[1] - e[1] * f[0]) * sign;
            let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
            if !(len > 0.0) {
                return Err(format!("vertices {k} and {} coincide", (k + 1) % n));
            }
            if turn < -1e-12 * scale * scale {
                return Err(format!(
                    "the polygon is not convex at vertex {} (the region must be convex; \
                     split a non-convex region into several generators)",
                    (k + 1) % n
                ));
            }
            // Inward normal of edge p→q: the edge direction turned towards the interior.
            let mut normal = Vector3::zeros();
            normal[u] = -e[1] * sign / len;
            normal[v] = e[0] * sign / len;
            let mut point = Vector3::zeros();
            point[u] = p[0];
            point[v] = p[1];
            planes.push(HalfSpace {
                normal,
                offset: normal.dot(&point),
            });
        }
        if !flat {
            let mut e = Vector3::zeros();
            e[axis] = 1.0;
            planes.push(HalfSpace {
                normal: e,
                offset: span[0],
            });
            planes.push(HalfSpace {
                normal: -e,
                offset: -span[1],
            });
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in vertices {
            lo[u] = lo[u].min(p[0]);
            hi[u] = hi[u].max(p[0]);
            lo[v] = lo[v].min(p[1]);
            hi[v] = hi[v].max(p[1]);
        }
        lo[axis] = span[0];
        hi[axis] = span[1];
        let thickness = span[1] - span[0];
        Ok(Region {
            shape: Shape::Polytope(planes),
            lo,
            hi,
            volume: 0.5 * area2.abs() * thickness,
            layer_thickness: Some(thickness),
            flat: flat.then_some(axis),
            area: Some(0.5 * area2.abs()),
        })
    }

    /// Bounded convex polyhedron: the intersection of the half-spaces.
    pub fn polyhedron(planes: &[HalfSpace]) -> Result<Region, String> {
        if planes.len() < 4 {
            return Err(format!(
                "a bounded polyhedron needs at least 4 planes, {} given",
                planes.len()
            ));
        }
        if let Some(dir) = recession_direction(planes) {
            return Err(format!(
                "the planes do not close the region: it is unbounded along [{:.3}, {:.3}, {:.3}] \
                 (add a plane whose normal points against that direction)",
                dir.x, dir.y, dir.z
            ));
        }
        let vertices = polytope_vertices(planes);
        if vertices.len() < 4 {
            return Err("the half-spaces have no common interior (empty or flat region)".into());
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in &vertices {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let volume = polytope_volume(planes, &vertices);
        if !(volume > 1e-12 * (hi - lo).norm().powi(3)) {
            return Err("the half-spaces have no common interior (empty or flat region)".into());
        }
        Ok(Region {
            shape: Shape::Polytope(planes.to_vec()),
            lo,
            hi,
            volume,
            layer_thickness: None,
            flat: None,
            area: None,
        })
    }

    /// Solid cylinder: disc of `radius` centred on `base`, extruded `height` along `axis`.
    pub fn cylinder(
        base: Vector3<f64>,
        axis: Vector3<f64>,
        radius: f64,
        height: f64,
    ) -> Result<Region, String> {
        if !(axis.norm() > 0.0) {
            return Err("the axis must be a non-zero vector".into());
        }
        if !(radius > 0.0 && height > 0.0) {
            return Err("radius and height must be > 0".into());
        }
        let a = axis.normalize();
        let top = base + a * height;
        let mut lo = base.inf(&top);
        let mut hi = base.sup(&top);
        for k in 0..3 {
            let e = radius * (1.0 - a[k] * a[k]).max(0.0).sqrt();
            lo[k] -= e;
            hi[k] += e;
        }
        Ok(Region {
            shape: Shape::Cylinder {
                base,
                axis: a,
                radius,
                height,
            },
            lo,
            hi,
            volume: std::f64::consts::PI * radius * radius * height,
            layer_thickness: None,
            flat: None,
            area: None,
        })
    }

    /// Bounding box (min, max) [m].
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.lo, self.hi)
    }

    /// Volume [m³].
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// Thickness of a layer region (a box: its smallest extent; a polygon slab: its
    /// span, 0 for a flat layer); `None` for a polyhedron or a cylinder [m].
    pub fn layer_thickness(&self) -> Option<f64> {
        self.layer_thickness
    }

    /// Area of a layer region (its volume over its thickness; a flat layer's polygon)
    /// [m²]; `None` for a polyhedron or a cylinder.
    pub fn layer_area(&self) -> Option<f64> {
        self.area
    }

    /// The axis normal to a flat layer's plane.
    pub fn flat_axis(&self) -> Option<usize> {
        self.flat
    }

    /// Whether centres lie on one plane (a flat layer).
    pub fn is_flat(&self) -> bool {
        self.flat.is_some()
    }

    /// Whether a sphere of radius `r` centred at `c` lies inside (within 1e-9·r).
    pub fn contains(&self, c: &Vector3<f64>, r: f64) -> bool {
        let need = r * (1.0 - FIT_TOLERANCE);
        match &self.shape {
            Shape::Polytope(planes) => planes.iter().all(|h| h.distance(c) >= need),
            Shape::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                let d = c - base;
                let along = d.dot(axis);
                let radial = (d - axis * along).norm();
                along >= need && height - along >= need && radius - radial >= need
            }
        }
    }

    /// Whether a sphere of radius `r` can fit at all along the bounding box (a necessary
    /// condition, used for a clear error before any attempt).
    pub fn admits(&self, r: f64) -> bool {
        let ext = self.hi - self.lo;
        let thin = match &self.shape {
            Shape::Cylinder { radius, height, .. } => radius.min(0.5 * height),
            Shape::Polytope(_) => {
                // A flat layer has no extent along its axis, and needs none.
                let along = |a: usize| {
                    if self.flat == Some(a) {
                        f64::INFINITY
                    } else {
                        ext[a]
                    }
                };
                0.5 * along(0).min(along(1)).min(along(2))
            }
        };
        thin >= r * (1.0 - FIT_TOLERANCE)
    }

    /// A centre drawn uniformly over the admissible centres of a sphere of radius `r`
    /// (rejection from the bounding box shrunk by r); `None` when no admissible centre
    /// was met in 1000 draws.
    pub fn sample(&self, s: &mut Stream, r: f64) -> Option<Vector3<f64>> {
        let mut lo = self.lo.add_scalar(r);
        let mut hi = self.hi.add_scalar(-r);
        for a in 0..3 {
            if hi[a] < lo[a] {
                // Thinner than 2r within rounding (a slab exactly one diameter thick).
                let mid = 0.5 * (self.lo[a] + self.hi[a]);
                lo[a] = mid;
                hi[a] = mid;
            }
        }
        for _ in 0..SAMPLE_TRIES {
            let c = Vector3::new(
                s.range(lo.x, hi.x),
                s.range(lo.y, hi.y),
                s.range(lo.z, hi.z),
            );
            if self.contains(&c, r) {
                return Some(c);
            }
        }
        None
    }
}

/// A direction along which `∩ {n·x ≥ d}` is unbounded, if any: a non-zero v with
/// n_i·v ≥ 0 for all i. With the normals of rank 3 such a cone is pointed and has an
/// extreme ray on the intersection of two constraint planes, ±(n_i × n_j).
fn recession_direction(planes: &[HalfSpace]) -> Option<Vector3<f64>> {
    let tol = 1e-12;
    let ok = |v: &Vector3<f64>| planes.iter().all(|h| h.normal.dot(v) >= -tol);
    let mut any_pair = false;
    for i in 0..planes.len() {
        for j in i + 1..planes.len() {
            let c = planes[i].normal.cross(&planes[j].normal);
            if c.norm() < 1e-9 {
                continue;
            }
            any_pair = true;
            // With normals of rank 2 this is the common perpendicular, which passes.
            let c = c.normalize();
            if ok(&c) {
                return Some(c);
            }
            if ok(&-c) {
                return Some(-c);
            }
        }
    }
    if !any_pair {
        // All normals parallel: unbounded along any perpendicular.
        let n0 = planes[0].normal;
        let p = n0.cross(&Vector3::x());
        return Some(if p.norm() > 1e-9 {
            p.normalize()
        } else {
            n0.cross(&Vector3::y()).normalize()
        });
    }
    None
}

/// Vertices of the bounded polytope `∩ {n·x ≥ d}`: every intersection point of three
/// planes that satisfies all constraints (within 1e-9 of the region's scale), merged
/// when closer than that.
fn polytope_vertices(planes: &[HalfSpace]) -> Vec<Vector3<f64>> {
    let m = planes.len();
    let mut raw = Vec::new();
    for i in 0..m {
        for j in i + 1..m {
            for k in j + 1..m {
                let a = Matrix3::from_rows(&[
                    planes[i].normal.transpose(),
                    planes[j].normal.transpose(),
                    planes[k].normal.transpose(),
                ]);
                if a.determinant().abs() < 1e-12 {
                    continue;
                }
                let Some(inv) = a.try_inverse() else {
                    continue;
                };
                let x = inv * Vector3::new(planes[i].offset, planes[j].offset, planes[k].offset);
                raw.push(x);
            }
        }
    }
    let scale = raw
        .iter()
        .map(|x| x.amax())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let tol = 1e-9 * scale;
    let mut out: Vec<Vector3<f64>> = Vec::new();
    for x in raw {
        if planes.iter().all(|h| h.distance(&x) >= -tol) && out.iter().all(|y| (x - y).amax() > tol)
        {
            out.push(x);
        }
    }
    out
}

/// Volume of a convex polytope from its vertices: Σ over faces of (1/3)·area·height
/// above the face, seen from the vertex centroid.
fn polytope_volume(planes: &[HalfSpace], vertices: &[Vector3<f64>]) -> f64 {
    let centroid = vertices.iter().sum::<Vector3<f64>>() / vertices.len() as f64;
    let scale = vertices.iter().map(|x| x.amax()).fold(0.0, f64::max);
    let tol = 1e-9 * scale.max(f64::MIN_POSITIVE);
    let mut volume = 0.0;
    for h in planes {
        let face: Vec<&Vector3<f64>> = vertices
            .iter()
            .filter(|x| h.distance(x).abs() <= tol)
            .collect();
        if face.len() < 3 {
            continue;
        }
        let c = face.iter().copied().sum::<Vector3<f64>>() / face.len() as f64;
        // An orthonormal frame of the face plane, to order the vertices by angle.
        let e1 = (face[0] - c).normalize();
        let e2 = h.normal.cross(&e1);
        let mut ring: Vec<(f64, &Vector3<f64>)> = face
            .iter()
            .map(|x| (libm::atan2((*x - c).dot(&e2), (*x - c).dot(&e1)), *x))
            .collect();
        ring.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut area = 0.0;
        for k in 0..ring.len() {
            let (p, q) = (ring[k].1 - c, ring[(k + 1) % ring.len()].1 - c);
            area += 0.5 * p.cross(&q).dot(&h.normal).abs();
        }
        volume += area * h.distance(&centroid) / 3.0;
    }
    volume
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hs(p: [f64; 3], n: [f64; 3]) -> HalfSpace {
        HalfSpace::through(Vector3::from(p), Vector3::from(n))
    }

    #[test]
    fn box_contains_and_volume() {
        let b = Region::cuboid(Vector3::zeros(), Vector3::new(1.0, 2.0, 3.0)).unwrap();
        assert_eq!(b.volume(), 6.0);
        assert!(b.contains(&Vector3::new(0.5, 0.5, 0.5), 0.5));
        assert!(!b.contains(&Vector3::new(0.4, 0.5, 0.5), 0.5));
        assert_eq!(b.layer_thickness(), Some(1.0));
        assert!(Region::cuboid(Vector3::zeros(), Vector3::new(1.0, 0.0, 1.0)).is_err());
    }

    #[test]
    fn polyhedron_bin_with_an_inclined_floor() {
        // 1 × 1 box whose floor is inclined at 30° (rising towards +x), top at z = 2:
        // volume = 2 − ∫ tan30° x dx = 2 − tan30°/2.
        let t = 30f64.to_radians().tan();
        let planes = [
            hs([0.0, 0.0, 0.0], [-t, 0.0, 1.0]),
            hs([0.0, 0.0, 2.0], [0.0, 0.0, -1.0]),
            hs([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            hs([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            hs([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            hs([0.0, 1.0, 0.0], [0.0, -1.0, 0.0]),
        ];
        let r = Region::polyhedron(&planes).unwrap();
        assert!(
            (r.volume() - (2.0 - t / 2.0)).abs() < 1e-12,
            "{}",
            r.volume()
        );
        let (lo, hi) = r.bounds();
        assert!((lo - Vector3::zeros()).norm() < 1e-12);
        assert!((hi - Vector3::new(1.0, 1.0, 2.0)).norm() < 1e-12);
        // Just above the floor at x = 0.5 (height t/2): distance to the plane.
        let c = Vector3::new(0.5, 0.5, t / 2.0 + 0.1 / 30f64.to_radians().cos());
        assert!(r.contains(&c, 0.1 - 1e-6));
        assert!(!r.contains(&c, 0.1 + 1e-6));
        // Open top: unbounded.
        let e = Region::polyhedron(&[planes[0], planes[2], planes[3], planes[4], planes[5]])
            .unwrap_err();
        assert!(e.contains("unbounded"), "{e}");
        // Disjoint half-spaces: empty.
        let mut bad = planes.to_vec();
        bad.push(hs([0.0, 0.0, 3.0], [0.0, 0.0, 1.0]));
        assert!(Region::polyhedron(&bad).is_err());
    }

    #[test]
    fn polygon_slab_hopper_and_convexity() {
        // 45° hopper in the x–z plane: throat [−0.5, 0.5] at z = 0, top [−2.5, 2.5] at
        // z = 2, 0.1 thick along y. Area (1 + 5)/2 · 2 = 6.
        let v = [[-0.5, 0.0], [0.5, 0.0], [2.5, 2.0], [-2.5, 2.0]];
        let r = Region::polygon(1, &v, [0.0, 0.1]).unwrap();
        assert!((r.volume() - 0.6).abs() < 1e-12);
        assert_eq!(r.layer_thickness(), Some(0.1));
        // Reversed orientation gives the same region.
        let mut w = v;
        w.reverse();
        let q = Region::polygon(1, &w, [0.0, 0.1]).unwrap();
        let c = Vector3::new(1.5, 0.05, 1.0 + 0.04 * 2f64.sqrt() + 1e-9);
        for reg in [&r, &q] {
            assert!(reg.contains(&c, 0.04));
            assert!(!reg.contains(&Vector3::new(1.5, 0.05, 0.9), 0.04));
        }
        let nonconvex = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]];
        assert!(Region::polygon(1, &nonconvex, [0.0, 0.1])
            .unwrap_err()
            .contains("convex"));
    }

    #[test]
    fn cylinder_and_sampling_stay_inside() {
        let r = Region::cylinder(Vector3::zeros(), Vector3::new(1.0, 1.0, 0.0), 0.5, 2.0).unwrap();
        assert!((r.volume() - std::f64::consts::PI * 0.5).abs() < 1e-12);
        let mut s = Stream::new(9);
        for _ in 0..1000 {
            let c = r.sample(&mut s, 0.1).unwrap();
            assert!(r.contains(&c, 0.1));
            let a = Vector3::new(1.0, 1.0, 0.0).normalize();
            let along = c.dot(&a);
            assert!((0.1..=1.9 + 1e-12).contains(&along));
            assert!((c - a * along).norm() <= 0.4 + 1e-12);
        }
        assert!(!r.admits(0.6));
    }
}
