//! Lines of fluid cells: [`axis_line`], the cells along any axis through a point of the
//! two others; [`VerticalLine`], the cells stacked along the vertical axis through one
//! point of the horizontal plane, with their centre heights measured from the bed base.
//! Profiles are the cell values along it; a value at a height is interpolated linearly
//! between cell centres, extrapolated linearly from the two end cells between the end
//! centres and the mesh faces (so the value at a bed base on the inlet face is the face
//! value of a linear profile, not the first centre's), and held constant beyond the faces.

use crate::case::observe::LineSpec;
use crate::coupling::CellGrid;

/// The cells of the line of cells parallel to `axis` through `at` (the coordinates of the
/// two other axes, in axis order; default the mesh centre; clamped into the mesh), in
/// order along the axis, and their centre coordinates along it [m].
pub fn axis_line(grid: &CellGrid, axis: usize, at: Option<[f64; 2]>) -> (Vec<usize>, Vec<f64>) {
    let others: Vec<usize> = (0..3).filter(|a| *a != axis).collect();
    let mut ijk = [0usize; 3];
    for (slot, &a) in others.iter().enumerate() {
        let x = match at {
            Some(at) => at[slot],
            None => grid.origin[a] + 0.5 * grid.dims[a] as f64 * grid.spacing[a],
        };
        let f = ((x - grid.origin[a]) / grid.spacing[a]).floor();
        ijk[a] = if f.is_finite() {
            (f.max(0.0) as usize).min(grid.dims[a] - 1)
        } else {
            0
        };
    }
    let mut cells = Vec::with_capacity(grid.dims[axis]);
    let mut coords = Vec::with_capacity(grid.dims[axis]);
    for k in 0..grid.dims[axis] {
        ijk[axis] = k;
        let c = grid.index(ijk[0], ijk[1], ijk[2]);
        cells.push(c);
        coords.push(grid.centre(c)[axis]);
    }
    (cells, coords)
}

/// The cells of a vertical line, bottom to top.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalLine {
    /// Cell indices, bottom to top.
    pub cells: Vec<usize>,
    /// Centre heights above the bed base [m].
    pub heights: Vec<f64>,
    /// Heights of the bottom and top mesh faces above the bed base [m].
    pub faces: (f64, f64),
}

impl VerticalLine {
    /// The line through `spec.at` (default: the centre of the mesh in the horizontal
    /// plane), clamped into the mesh.
    pub fn new(grid: &CellGrid, vertical: usize, bed_base: f64, spec: &LineSpec) -> Self {
        let (cells, coords) = axis_line(grid, vertical, spec.at);
        let heights = coords.iter().map(|z| z - bed_base).collect();
        let lo = grid.origin[vertical] - bed_base;
        let hi = lo + grid.dims[vertical] as f64 * grid.spacing[vertical];
        VerticalLine {
            cells,
            heights,
            faces: (lo, hi),
        }
    }

    /// Values of `field` along the line into `out`.
    pub fn sample(&self, field: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.cells.iter().map(|&c| field[c]));
    }

    /// The value at height `h` above the bed base, from the values `v` along the line.
    pub fn value_at(&self, h: f64, v: &[f64]) -> f64 {
        let zc = &self.heights;
        if zc.is_empty() {
            return 0.0;
        }
        let m = zc.len();
        let lerp = |k: usize, h: f64| {
            let w = (h - zc[k]) / (zc[k + 1] - zc[k]);
            v[k] + w * (v[k + 1] - v[k])
        };
        if h <= zc[0] {
            return if m > 1 {
                lerp(0, h.max(self.faces.0))
            } else {
                v[0]
            };
        }
        for k in 0..m - 1 {
            if h <= zc[k + 1] {
                return lerp(k, h);
            }
        }
        if m > 1 {
            lerp(m - 2, h.min(self.faces.1))
        } else {
            v[m - 1]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn line_through_a_point_and_interpolation() {
        let grid = CellGrid {
            origin: Vector3::new(0.0, 0.0, -1.0),
            spacing: Vector3::new(1.0, 1.0, 1.0),
            dims: [3, 2, 4],
        };
        let l = VerticalLine::new(
            &grid,
            2,
            -1.0,
            &LineSpec {
                at: Some([2.5, 0.2]),
            },
        );
        assert_eq!(l.cells, vec![2, 8, 14, 20]);
        assert_eq!(l.heights, vec![0.5, 1.5, 2.5, 3.5]);
        let v = [10.0, 20.0, 30.0, 40.0];
        assert_eq!(l.faces, (0.0, 4.0));
        // Linear extrapolation to the faces (a linear profile's face values), held beyond.
        assert_eq!(l.value_at(0.0, &v), 5.0);
        assert_eq!(l.value_at(0.25, &v), 7.5);
        assert_eq!(l.value_at(-3.0, &v), 5.0);
        assert_eq!(l.value_at(1.0, &v), 15.0);
        assert_eq!(l.value_at(4.0, &v), 45.0);
        assert_eq!(l.value_at(9.0, &v), 45.0);
        // Default: the centre column (i = 1, j = 1).
        let c = VerticalLine::new(&grid, 2, 0.0, &LineSpec::default());
        assert_eq!(c.cells[0], 1 + 3);
        // Outside the mesh: clamped.
        let o = VerticalLine::new(
            &grid,
            2,
            0.0,
            &LineSpec {
                at: Some([-5.0, 9.0]),
            },
        );
        assert_eq!(o.cells[0], 3);
    }
}
