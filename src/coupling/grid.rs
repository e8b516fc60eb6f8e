//! Structured, axis-aligned fluid cell grid (the fluid mesh as seen by the coupling).
//!
//! Cell (i, j, k) spans origin + [i, i+1)·Δx × [j, j+1)·Δy × [k, k+1)·Δz (half-open, so a point
//! on an interior face belongs to the cell above it and a point on the upper domain face is
//! outside). Cell numbering: index = i + nx·(j + ny·k), i along x fastest (COMMON rules).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::check;
use crate::error::CaseError;

/// A structured grid of `dims[0] × dims[1] × dims[2]` equal cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CellGrid {
    /// Lower corner of cell (0, 0, 0) [m].
    pub origin: Vector3<f64>,
    /// Cell size (Δx, Δy, Δz) [m].
    pub spacing: Vector3<f64>,
    /// Number of cells along x, y, z.
    pub dims: [usize; 3],
}

impl CellGrid {
    /// A validated grid (spacing > 0, dims ≥ 1, origin finite); `key` names it in errors.
    pub fn new(
        origin: Vector3<f64>,
        spacing: Vector3<f64>,
        dims: [usize; 3],
        key: &str,
    ) -> Result<Self, CaseError> {
        for a in 0..3 {
            check::finite(&format!("{key}.origin[{a}]"), origin[a])?;
            check::positive(&format!("{key}.spacing[{a}]"), spacing[a])?;
            if dims[a] == 0 {
                return Err(CaseError::out_of_range(
                    format!("{key}.dims[{a}]"),
                    0.0,
                    ">= 1",
                ));
            }
        }
        Ok(CellGrid {
            origin,
            spacing,
            dims,
        })
    }

    /// Total number of cells.
    pub fn n_cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Linear index of cell (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// (i, j, k) of a linear index.
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let nx = self.dims[0];
        let ny = self.dims[1];
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// (i, j, k) of the cell containing `p`, or `None` outside the grid.
    pub fn cell_ijk_of(&self, p: &Vector3<f64>) -> Option<[usize; 3]> {
        let mut ijk = [0usize; 3];
        for a in 0..3 {
            let f = ((p[a] - self.origin[a]) / self.spacing[a]).floor();
            if !(f >= 0.0 && f < self.dims[a] as f64) {
                return None;
            }
            ijk[a] = f as usize;
        }
        Some(ijk)
    }

    /// Linear index of the cell containing `p`, or `None` outside the grid.
    pub fn cell_of(&self, p: &Vector3<f64>) -> Option<usize> {
        self.cell_ijk_of(p).map(|[i, j, k]| self.index(i, j, k))
    }

    /// Volume of one cell [m³].
    pub fn cell_volume(&self) -> f64 {
        self.spacing.x * self.spacing.y * self.spacing.z
    }

    /// Centre of cell `index`.
    pub fn centre(&self, index: usize) -> Vector3<f64> {
        let [i, j, k] = self.ijk(index);
        self.origin
            + Vector3::new(
                (i as f64 + 0.5) * self.spacing.x,
                (j as f64 + 0.5) * self.spacing.y,
                (k as f64 + 0.5) * self.spacing.z,
            )
    }

    /// Lower and upper corners of cell (i, j, k).
    pub fn bounds_ijk(&self, ijk: [usize; 3]) -> (Vector3<f64>, Vector3<f64>) {
        let lo = self.origin
            + Vector3::new(
                ijk[0] as f64 * self.spacing.x,
                ijk[1] as f64 * self.spacing.y,
                ijk[2] as f64 * self.spacing.z,
            );
        (lo, lo + self.spacing)
    }

    /// Lower and upper corners of cell `index`.
    pub fn bounds(&self, index: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.bounds_ijk(self.ijk(index))
    }

    /// Range of cell indices along axis `a` touched by the interval [lo, hi], clamped to the
    /// grid (empty if it misses the grid).
    pub fn axis_range(&self, a: usize, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let n = self.dims[a] as f64;
        let f0 = ((lo - self.origin[a]) / self.spacing[a]).floor().max(0.0);
        let f1 = ((hi - self.origin[a]) / self.spacing[a])
            .floor()
            .min(n - 1.0);
        if f0.is_nan() || f1.is_nan() || f0 > f1 {
            return 0..0;
        }
        (f0 as usize)..(f1 as usize + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_lookup() {
        let g = CellGrid::new(
            Vector3::new(0.0, 0.0, -2e-3),
            Vector3::new(1e-3, 1e-3, 2e-3),
            [2, 3, 4],
            "grid",
        )
        .unwrap();
        assert_eq!(g.n_cells(), 24);
        for idx in 0..24 {
            let [i, j, k] = g.ijk(idx);
            assert_eq!(g.index(i, j, k), idx);
            assert_eq!(g.cell_of(&g.centre(idx)), Some(idx));
        }
        assert_eq!(g.index(1, 2, 3), 1 + 2 * (2 + 3 * 3));
        assert_eq!(g.cell_of(&Vector3::new(0.0, 0.0, -2e-3)), Some(0));
        assert_eq!(g.cell_of(&Vector3::new(2e-3, 0.0, 0.0)), None);
        assert_eq!(g.cell_of(&Vector3::new(-1e-9, 0.0, 0.0)), None);
        assert!((g.cell_volume() - 2e-9).abs() < 1e-24);
        assert!(CellGrid::new(
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 1.0),
            [1, 1, 1],
            "g"
        )
        .is_err());
    }
}
