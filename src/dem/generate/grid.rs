//! The insertion grid of random sequential addition: spheres already placed, binned on a
//! uniform cell grid so that "does a sphere at c overlap any of them?" looks at the 27
//! cells around c only, O(1) per query at any filling.
//!
//! The cell size h is at least 2·r_q, r_q the largest radius that will be queried or
//! inserted as a "small" sphere: a small sphere (radius ≤ r_q) is stored in the cell of
//! its centre, and any sphere it can overlap has its centre in a neighbouring cell. A
//! larger sphere (an obstacle from an earlier generator, say) is stored in every cell
//! its box inflated by r_q touches, so it is met from any cell it can reach. The grid
//! covers the region's box plus one cell; the number of cells is kept below about eight
//! per expected sphere by enlarging h. Cell lists are singly linked through flat arrays
//! (no allocation per cell).

use nalgebra::Vector3;

const EMPTY: u32 = u32::MAX;

/// Spheres on a uniform cell grid (see the module documentation).
#[derive(Debug, Clone)]
pub struct SphereGrid {
    lo: Vector3<f64>,
    h: f64,
    dims: [usize; 3],
    r_query: f64,
    /// First entry of each cell (EMPTY if none).
    head: Vec<u32>,
    /// Next entry in the same cell, and the sphere an entry refers to.
    next: Vec<u32>,
    sphere_of: Vec<u32>,
    centre: Vec<Vector3<f64>>,
    radius: Vec<f64>,
}

impl SphereGrid {
    /// A grid over [lo, hi] (plus a margin of one cell) for queries of radius up to
    /// `r_query`, sized for about `expected` spheres.
    pub fn new(lo: Vector3<f64>, hi: Vector3<f64>, r_query: f64, expected: usize) -> Self {
        let mut h = 2.0 * r_query;
        let max_cells = 8 * expected.max(1) + 4096;
        let mut dims;
        loop {
            dims = [0usize; 3];
            let mut total = 1usize;
            for a in 0..3 {
                dims[a] = (((hi[a] - lo[a]) / h).floor().max(0.0) as usize).saturating_add(3);
                total = total.saturating_mul(dims[a]);
            }
            if total <= max_cells {
                break;
            }
            h *= 1.25;
        }
        SphereGrid {
            lo: lo.add_scalar(-h),
            h,
            dims,
            r_query,
            head: vec![EMPTY; dims[0] * dims[1] * dims[2]],
            next: Vec::new(),
            sphere_of: Vec::new(),
            centre: Vec::new(),
            radius: Vec::new(),
        }
    }

    /// Number of spheres stored.
    pub fn len(&self) -> usize {
        self.centre.len()
    }

    /// Whether the grid holds no sphere.
    pub fn is_empty(&self) -> bool {
        self.centre.is_empty()
    }

    fn index_along(&self, a: usize, x: f64) -> usize {
        let i = ((x - self.lo[a]) / self.h).floor();
        if i <= 0.0 {
            0
        } else {
            (i as usize).min(self.dims[a] - 1)
        }
    }

    fn cell(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    fn link(&mut self, cell: usize, sphere: u32) {
        self.next.push(self.head[cell]);
        self.sphere_of.push(sphere);
        self.head[cell] = (self.next.len() - 1) as u32;
    }

    /// Store a sphere. One that cannot reach the grid's box is ignored.
    pub fn insert(&mut self, c: Vector3<f64>, r: f64) {
        let reach = r + self.r_query;
        let hi = self.lo + Vector3::from(self.dims.map(|d| d as f64)) * self.h;
        if (0..3).any(|a| c[a] + reach < self.lo[a] || c[a] - reach > hi[a]) {
            return;
        }
        let id = self.centre.len() as u32;
        self.centre.push(c);
        self.radius.push(r);
        if r <= self.r_query {
            let cell = self.cell(
                self.index_along(0, c.x),
                self.index_along(1, c.y),
                self.index_along(2, c.z),
            );
            self.link(cell, id);
        } else {
            let lo: [usize; 3] = std::array::from_fn(|a| self.index_along(a, c[a] - reach));
            let up: [usize; 3] = std::array::from_fn(|a| self.index_along(a, c[a] + reach));
            for k in lo[2]..=up[2] {
                for j in lo[1]..=up[1] {
                    for i in lo[0]..=up[0] {
                        let cell = self.cell(i, j, k);
                        self.link(cell, id);
                    }
                }
            }
        }
    }

    /// Whether a sphere of radius `r` (≤ the query radius) at `c` overlaps a stored one
    /// (touching is not overlapping).
    pub fn overlaps(&self, c: &Vector3<f64>, r: f64) -> bool {
        debug_assert!(r <= self.r_query * (1.0 + 1e-12));
        let ci: [usize; 3] = std::array::from_fn(|a| self.index_along(a, c[a]));
        let lo: [usize; 3] = ci.map(|i| i.saturating_sub(1));
        let up: [usize; 3] = std::array::from_fn(|a| (ci[a] + 1).min(self.dims[a] - 1));
        for k in lo[2]..=up[2] {
            for j in lo[1]..=up[1] {
                for i in lo[0]..=up[0] {
                    let mut e = self.head[self.cell(i, j, k)];
                    while e != EMPTY {
                        let s = self.sphere_of[e as usize] as usize;
                        let reach = r + self.radius[s];
                        if (self.centre[s] - c).norm_squared() < reach * reach {
                            return true;
                        }
                        e = self.next[e as usize];
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::generate::stream::Stream;

    #[test]
    fn agrees_with_brute_force_including_large_obstacles() {
        let mut s = Stream::new(21);
        let lo = Vector3::zeros();
        let hi = Vector3::new(1.0, 1.0, 0.5);
        let mut grid = SphereGrid::new(lo, hi, 0.03, 500);
        let mut stored = Vec::new();
        for k in 0..400 {
            // A few large spheres, some centred outside the box.
            let r = if k % 50 == 0 {
                0.2
            } else {
                s.range(0.01, 0.03)
            };
            let c = Vector3::new(s.range(-0.2, 1.2), s.range(-0.2, 1.2), s.range(-0.2, 0.7));
            grid.insert(c, r);
            stored.push((c, r));
        }
        for _ in 0..5000 {
            let r = s.range(0.005, 0.03);
            let c = Vector3::new(s.uniform(), s.uniform(), 0.5 * s.uniform());
            let brute = stored.iter().any(|(x, rx)| (x - c).norm() < r + rx);
            assert_eq!(grid.overlaps(&c, r), brute, "at {c:?}, r = {r}");
        }
    }
}
