//! DEM walls as VTK polygons (`.vtp`), written once per run: planes clipped to a box,
//! box walls as their six faces, facets as given.

use std::path::Path;

use vtkio::model::{Attributes, IOBuffer, PolyDataPiece, VertexNumbers};

use super::atomic::write_atomic;
use super::encode::{poly_data_bytes, scalars, Role};
use super::error::VtkError;

/// One planar polygon of a wall: its vertices in order (counter-clockwise seen from the
/// side its normal points to) [m], and the index of the wall it belongs to (cell data
/// `wall`).
#[derive(Debug, Clone, PartialEq)]
pub struct WallPolygon {
    pub wall: u32,
    pub vertices: Vec<[f64; 3]>,
}

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V) -> f64 {
    dot(a, a).sqrt()
}

/// The part of the infinite plane through `point` with normal `normal` inside the box
/// [`min`, `max`] (e.g. the bounding box of the particles and the fluid mesh), as a convex
/// polygon counter-clockwise about `normal`; `None` if the plane misses the box (or
/// touches it only along an edge or at a corner) or the normal is zero.
pub fn plane_polygon(point: V, normal: V, min: V, max: V) -> Option<Vec<V>> {
    let len = norm(normal);
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let n = normal.map(|c| c / len);
    let corner =
        |m: usize| -> V { std::array::from_fn(|a| if m >> a & 1 == 1 { max[a] } else { min[a] }) };
    let dist = |q: V| dot(n, sub(q, point));
    let mut hits: Vec<V> = Vec::new();
    // The 12 edges: corner pairs differing in one bit.
    for m in 0..8usize {
        for a in 0..3 {
            if m >> a & 1 == 1 {
                continue;
            }
            let (p, q) = (corner(m), corner(m | 1 << a));
            let (dp, dq) = (dist(p), dist(q));
            if dp == 0.0 {
                hits.push(p);
            }
            if dq == 0.0 {
                hits.push(q);
            }
            if dp * dq < 0.0 {
                let t = dp / (dp - dq);
                hits.push(std::array::from_fn(|c| p[c] + t * (q[c] - p[c])));
            }
        }
    }
    let tol = 1e-12 * norm(sub(max, min)).max(f64::MIN_POSITIVE);
    let mut unique: Vec<V> = Vec::new();
    for h in hits {
        if unique.iter().all(|u| norm(sub(*u, h)) > tol) {
            unique.push(h);
        }
    }
    if unique.len() < 3 {
        return None;
    }
    // Order by angle about the centroid in the plane basis (u, v, n), right-handed.
    let k = unique.len() as f64;
    let c: V = std::array::from_fn(|a| unique.iter().map(|p| p[a]).sum::<f64>() / k);
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = cross(helper, n);
    let v = cross(n, u);
    let angle = |p: &V| {
        let d = sub(*p, c);
        dot(d, v).atan2(dot(d, u))
    };
    unique.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    Some(unique)
}

/// The six faces of the box [`min`, `max`], each counter-clockwise seen from outside
/// (outward normals −x, +x, −y, +y, −z, +z).
pub fn box_polygons(min: V, max: V) -> Vec<Vec<V>> {
    let corner = |x: bool, y: bool, z: bool| -> V {
        [
            if x { max[0] } else { min[0] },
            if y { max[1] } else { min[1] },
            if z { max[2] } else { min[2] },
        ]
    };
    let (f, t) = (false, true);
    vec![
        vec![
            corner(f, f, f),
            corner(f, f, t),
            corner(f, t, t),
            corner(f, t, f),
        ],
        vec![
            corner(t, f, f),
            corner(t, t, f),
            corner(t, t, t),
            corner(t, f, t),
        ],
        vec![
            corner(f, f, f),
            corner(t, f, f),
            corner(t, f, t),
            corner(f, f, t),
        ],
        vec![
            corner(f, t, f),
            corner(f, t, t),
            corner(t, t, t),
            corner(t, t, f),
        ],
        vec![
            corner(f, f, f),
            corner(f, t, f),
            corner(t, t, f),
            corner(t, f, f),
        ],
        vec![
            corner(f, f, t),
            corner(t, f, t),
            corner(t, t, t),
            corner(f, t, t),
        ],
    ]
}

/// The XML bytes of the wall polygons (`path` only names the file in errors).
pub(super) fn walls_bytes(path: &Path, polygons: &[WallPolygon]) -> Result<Vec<u8>, VtkError> {
    let mut points = Vec::new();
    let mut connectivity = Vec::new();
    let mut offsets = Vec::new();
    for (i, p) in polygons.iter().enumerate() {
        if p.vertices.len() < 3 {
            return Err(VtkError::Geometry {
                what: path.display().to_string(),
                why: format!(
                    "polygon {i} (wall {}) has {} vertices, at least 3 are needed",
                    p.wall,
                    p.vertices.len()
                ),
            });
        }
        for v in &p.vertices {
            connectivity.push((points.len() / 3) as u64);
            points.extend_from_slice(v);
        }
        offsets.push(connectivity.len() as u64);
    }
    let walls = polygons.iter().map(|p| p.wall).collect();
    let piece = PolyDataPiece {
        points: IOBuffer::F64(points),
        polys: (!polygons.is_empty()).then_some(VertexNumbers::XML {
            connectivity,
            offsets,
        }),
        data: Attributes {
            point: Vec::new(),
            cell: vec![scalars("wall", IOBuffer::U32(walls), Role::ActiveScalars)],
        },
        ..Default::default()
    };
    poly_data_bytes(path, "yadefoam walls", piece)
}

/// Write the walls to `path` (a `.vtp` file), replacing it atomically.
pub fn write_walls(path: &Path, polygons: &[WallPolygon]) -> Result<(), VtkError> {
    write_atomic(path, &walls_bytes(path, polygons)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Twice the signed area vector of a polygon (Newell's method).
    fn area_vector(p: &[V]) -> V {
        let mut s = [0.0; 3];
        for i in 0..p.len() {
            let c = cross(p[i], p[(i + 1) % p.len()]);
            for a in 0..3 {
                s[a] += c[a];
            }
        }
        s
    }

    #[test]
    fn horizontal_plane_cuts_the_box_in_a_square_facing_up() {
        let p = plane_polygon([0.0, 0.0, 0.5], [0.0, 0.0, 2.0], [0.0; 3], [1.0, 2.0, 3.0]).unwrap();
        assert_eq!(p.len(), 4);
        assert!(p.iter().all(|v| v[2] == 0.5));
        let a = area_vector(&p);
        // |a| = 2 × area (1 × 2), along +z.
        assert!((a[2] - 4.0).abs() < 1e-12 && a[0].abs() < 1e-12 && a[1].abs() < 1e-12);
    }

    #[test]
    fn oblique_plane_through_the_centre_of_a_cube_is_a_hexagon() {
        let n = [1.0, 1.0, 1.0];
        let p = plane_polygon([0.5; 3], n, [0.0; 3], [1.0; 3]).unwrap();
        assert_eq!(p.len(), 6);
        for v in &p {
            assert!((dot(sub(*v, [0.5; 3]), n)).abs() < 1e-12);
        }
        // Regular hexagon of side √2/2: area 3√3/2 · s² = 3√3/4.
        let a = area_vector(&p);
        let area = 0.5 * norm(a);
        assert!((area - 3.0 * 3f64.sqrt() / 4.0).abs() < 1e-12, "{area}");
        assert!(dot(a, n) > 0.0, "counter-clockwise about the normal");
    }

    #[test]
    fn plane_on_a_face_and_plane_outside() {
        let p = plane_polygon([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], [1.0; 3]).unwrap();
        assert_eq!(p.len(), 4, "the bottom face itself");
        assert!(plane_polygon([0.0, 0.0, 2.0], [0.0, 0.0, 1.0], [0.0; 3], [1.0; 3]).is_none());
        assert!(plane_polygon([0.0; 3], [0.0; 3], [0.0; 3], [1.0; 3]).is_none());
    }

    #[test]
    fn box_faces_point_outwards() {
        let (min, max) = ([0.0; 3], [1.0, 2.0, 3.0]);
        let centre = [0.5, 1.0, 1.5];
        for (i, f) in box_polygons(min, max).iter().enumerate() {
            let a = area_vector(f);
            let axis = i / 2;
            let sign = if i % 2 == 1 { 1.0 } else { -1.0 };
            assert!(a[axis] * sign > 0.0, "face {i}: {a:?}");
            assert!(dot(a, sub(f[0], centre)) > 0.0, "face {i} outward");
        }
    }

    #[test]
    fn a_degenerate_polygon_is_refused() {
        let e = walls_bytes(
            Path::new("walls.vtp"),
            &[WallPolygon {
                wall: 2,
                vertices: vec![[0.0; 3], [1.0, 0.0, 0.0]],
            }],
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "walls.vtp: polygon 0 (wall 2) has 2 vertices, at least 3 are needed"
        );
    }
}
