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

impl VerticalLine {
    /// The pressure at height `h` from the cell pressures `p` along the line, with the
    /// face value between two cells under the series (Darcy) law of the fluid solvers'
    /// face fluxes: the flux through the face is the same from either side, so
    /// p_f = (p_k r_{k+1} + p_{k+1} r_k)/(r_k + r_{k+1}) with the cell resistances
    /// r = K_sl/n² (`ksl`, `porosity` along the line; both zero: the midpoint), and the
    /// pressure is linear in each half-cell. Over a clear cell below a bed the face value
    /// is the clear cell's (no drag between its centre and the face), which linear
    /// interpolation between the centres would underestimate by a quarter of a bed cell's
    /// drop. Beyond the end centres as [`VerticalLine::value_at`].
    pub fn pressure_at(&self, h: f64, p: &[f64], ksl: &[f64], porosity: &[f64]) -> f64 {
        let zc = &self.heights;
        let m = zc.len();
        if m < 2 || h <= zc[0] || h >= zc[m - 1] {
            return self.value_at(h, p);
        }
        let k = (0..m - 1).find(|&k| h <= zc[k + 1]).unwrap_or(m - 2);
        let r = |i: usize| {
            let c = self.cells[i];
            ksl[c] / (porosity[c] * porosity[c])
        };
        let (ra, rb) = (r(k), r(k + 1));
        let zf = 0.5 * (zc[k] + zc[k + 1]);
        let pf = if ra + rb > 0.0 {
            (p[k] * rb + p[k + 1] * ra) / (ra + rb)
        } else {
            0.5 * (p[k] + p[k + 1])
        };
        if h <= zf {
            p[k] + (pf - p[k]) * (h - zc[k]) / (zf - zc[k])
        } else {
            pf + (p[k + 1] - pf) * (h - zf) / (zc[k + 1] - zf)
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
        // The series law at a face: a clear cell (K_sl = 0) below a bed cell keeps its
        // own value at the face; equal resistances give the midpoint.
        let (ksl, n) = (vec![0.0, 4.0, 4.0, 4.0], vec![1.0, 0.5, 0.5, 0.5]);
        let (ksl_all, n_all) = (vec![1.0; 24], vec![1.0; 24]);
        let mut k24 = ksl_all.clone();
        let mut n24 = n_all.clone();
        for (i, &c) in l.cells.iter().enumerate() {
            k24[c] = ksl[i];
            n24[c] = n[i];
        }
        assert_eq!(l.pressure_at(1.0, &v, &k24, &n24), 10.0);
        assert_eq!(l.pressure_at(0.75, &v, &k24, &n24), 10.0);
        assert_eq!(l.pressure_at(1.25, &v, &k24, &n24), 15.0);
        assert_eq!(l.pressure_at(2.0, &v, &k24, &n24), 25.0);
        assert_eq!(l.pressure_at(2.0, &v, &ksl_all, &n_all), 25.0);
        assert_eq!(l.pressure_at(0.0, &v, &k24, &n24), 5.0);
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
