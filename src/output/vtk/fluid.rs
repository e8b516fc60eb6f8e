//! The fluid mesh at one time as a VTK rectilinear grid (`.vtr`) with cell data.
//!
//! VTK numbers the cells of a structured grid with i (x) fastest, then j (y), then k (z):
//! cell id = i + nx·(j + ny·k), the project's cell index, so per-cell arrays are written in
//! their own order.

use std::path::Path;

use vtkio::model::{Attributes, Coordinates, DataSet, Extent, IOBuffer, RectilinearGridPiece};

use super::atomic::write_atomic;
use super::encode::{check_len, scalars, vectors, xml_bytes, Role};
use super::error::VtkError;

/// A structured box of cells: the node coordinates along each axis (strictly increasing,
/// `cells[a] + 1` nodes along axis a) [m].
#[derive(Debug, Clone, PartialEq)]
pub struct FluidGrid {
    nodes: [Vec<f64>; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl FluidGrid {
    /// Uniform cells: `cells[a]` cells of width `spacing[a]` from `origin[a]` along each axis.
    pub fn uniform(
        origin: [f64; 3],
        spacing: [f64; 3],
        cells: [usize; 3],
    ) -> Result<Self, VtkError> {
        for a in 0..3 {
            if cells[a] == 0 {
                return Err(geometry(format!(
                    "cells along {} must be at least 1, got 0",
                    AXES[a]
                )));
            }
            if !(spacing[a] > 0.0 && spacing[a].is_finite()) {
                return Err(geometry(format!(
                    "spacing along {} must be positive and finite, got {}",
                    AXES[a], spacing[a]
                )));
            }
            if !origin[a].is_finite() {
                return Err(geometry(format!(
                    "origin along {} must be finite, got {}",
                    AXES[a], origin[a]
                )));
            }
        }
        let nodes = std::array::from_fn(|a| {
            (0..=cells[a])
                .map(|i| origin[a] + i as f64 * spacing[a])
                .collect()
        });
        Self::from_nodes(nodes)
    }

    /// Any rectilinear (possibly graded) grid from its node coordinates along x, y and z.
    pub fn from_nodes(nodes: [Vec<f64>; 3]) -> Result<Self, VtkError> {
        for (a, c) in nodes.iter().enumerate() {
            if c.len() < 2 {
                return Err(geometry(format!(
                    "{} needs at least 2 node coordinates (1 cell), got {}",
                    AXES[a],
                    c.len()
                )));
            }
            if c.len() - 1 > i32::MAX as usize {
                return Err(geometry(format!(
                    "{} has {} cells, VTK allows at most {}",
                    AXES[a],
                    c.len() - 1,
                    i32::MAX
                )));
            }
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(geometry(format!(
                    "{} node coordinate {i} is not finite ({})",
                    AXES[a], c[i]
                )));
            }
            if let Some(i) = c.windows(2).position(|w| !(w[1] > w[0])) {
                return Err(geometry(format!(
                    "{} node coordinates must increase strictly, but {}[{}] = {} follows {}[{i}] = {}",
                    AXES[a],
                    AXES[a],
                    i + 1,
                    c[i + 1],
                    AXES[a],
                    c[i]
                )));
            }
        }
        Ok(FluidGrid { nodes })
    }

    /// Cells along x, y, z.
    pub fn cells(&self) -> [usize; 3] {
        std::array::from_fn(|a| self.nodes[a].len() - 1)
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells().iter().product()
    }

    /// Node coordinates along `axis` (0 = x, 1 = y, 2 = z) [m].
    pub fn nodes(&self, axis: usize) -> &[f64] {
        &self.nodes[axis]
    }
}

fn geometry(why: String) -> VtkError {
    VtkError::Geometry {
        what: "fluid grid".to_string(),
        why,
    }
}

/// The fluid fields at one time: one value per cell, in the project's cell order
/// i + nx·(j + ny·k). Vectors are `[x, y, z]`.
#[derive(Debug, Clone, Copy)]
pub struct FluidFrame<'a> {
    /// Porosity n [-] (`porosity`).
    pub porosity: &'a [f64],
    /// Interstitial fluid velocity U [m/s] (`U`, the active vectors).
    pub velocity: &'a [[f64; 3]],
    /// Excess pore pressure p (above hydrostatic) [Pa] (`p`, the active scalars).
    pub pressure: &'a [f64],
    /// Fluid–particle interaction coefficient β [kg m⁻³ s⁻¹] (`beta`).
    pub beta: &'a [f64],
}

impl FluidFrame<'_> {
    fn check(&self, path: &Path, grid: &FluidGrid) -> Result<(), VtkError> {
        let n = grid.n_cells();
        let per = "cell";
        check_len(path, "porosity", self.porosity.len(), n, per)?;
        check_len(path, "velocity", self.velocity.len(), n, per)?;
        check_len(path, "pressure", self.pressure.len(), n, per)?;
        check_len(path, "beta", self.beta.len(), n, per)
    }

    fn data_set(&self, grid: &FluidGrid) -> DataSet {
        // At most i32::MAX cells per axis (checked in `from_nodes`).
        let [nx, ny, nz] = grid.cells().map(|c| c as i32);
        // Superficial (Darcy) velocity n·U [m/s]: the flux per unit total area.
        let superficial: Vec<[f64; 3]> = self
            .porosity
            .iter()
            .zip(self.velocity)
            .map(|(n, u)| u.map(|c| n * c))
            .collect();
        let extent = Extent::Ranges([0..=nx, 0..=ny, 0..=nz]);
        let piece = RectilinearGridPiece {
            extent: extent.clone(),
            coords: Coordinates {
                x: IOBuffer::F64(grid.nodes[0].clone()),
                y: IOBuffer::F64(grid.nodes[1].clone()),
                z: IOBuffer::F64(grid.nodes[2].clone()),
            },
            data: Attributes {
                point: Vec::new(),
                cell: vec![
                    scalars(
                        "p",
                        IOBuffer::F64(self.pressure.to_vec()),
                        Role::ActiveScalars,
                    ),
                    vectors("U", self.velocity, Role::ActiveVectors),
                    scalars(
                        "porosity",
                        IOBuffer::F64(self.porosity.to_vec()),
                        Role::Plain,
                    ),
                    scalars("beta", IOBuffer::F64(self.beta.to_vec()), Role::Plain),
                    vectors("superficial_velocity", &superficial, Role::Plain),
                ],
            },
        };
        DataSet::RectilinearGrid {
            extent,
            meta: None,
            pieces: vec![vtkio::model::Piece::Inline(Box::new(piece))],
        }
    }
}

/// The XML bytes of a fluid frame (`path` only names the file in errors).
pub(super) fn fluid_bytes(
    path: &Path,
    grid: &FluidGrid,
    frame: &FluidFrame,
) -> Result<Vec<u8>, VtkError> {
    frame.check(path, grid)?;
    xml_bytes(path, "yadefoam fluid", frame.data_set(grid))
}

/// Write one fluid frame on `grid` to `path` (a `.vtr` file), replacing it atomically.
pub fn write_fluid(path: &Path, grid: &FluidGrid, frame: &FluidFrame) -> Result<(), VtkError> {
    write_atomic(path, &fluid_bytes(path, grid, frame)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_grid_has_one_more_node_than_cells() {
        let g = FluidGrid::uniform([1.0, 2.0, 3.0], [0.5, 0.25, 0.1], [3, 4, 5]).unwrap();
        assert_eq!(g.cells(), [3, 4, 5]);
        assert_eq!(g.n_cells(), 60);
        assert_eq!(g.nodes(0), &[1.0, 1.5, 2.0, 2.5]);
        assert_eq!(g.nodes(1).len(), 5);
        assert_eq!(g.nodes(2).len(), 6);
    }

    #[test]
    fn bad_grids_are_refused_with_the_axis_and_value() {
        let e = FluidGrid::uniform([0.0; 3], [1.0, 0.0, 1.0], [1, 1, 1])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "fluid grid: spacing along y must be positive and finite, got 0"
        );
        let e = FluidGrid::uniform([0.0; 3], [1.0; 3], [1, 0, 1])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "fluid grid: cells along y must be at least 1, got 0");
        let e = FluidGrid::from_nodes([vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, 2.0, 2.0]])
            .unwrap_err()
            .to_string();
        assert!(e.contains("z[2] = 2 follows z[1] = 2"), "{e}");
        let e = FluidGrid::from_nodes([vec![0.0, f64::NAN], vec![0.0, 1.0], vec![0.0, 1.0]])
            .unwrap_err()
            .to_string();
        assert!(e.contains("x node coordinate 1 is not finite"), "{e}");
    }

    #[test]
    fn a_field_of_the_wrong_length_is_named_with_the_file() {
        let g = FluidGrid::uniform([0.0; 3], [1.0; 3], [2, 1, 3]).unwrap();
        let v = [[0.0; 3]; 6];
        let s = [0.0; 6];
        let f = FluidFrame {
            porosity: &s,
            velocity: &v,
            pressure: &s[..5],
            beta: &s,
        };
        let e = fluid_bytes(Path::new("f.vtr"), &g, &f)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "f.vtr: `pressure` has 5 values, expected 6 (one per cell)"
        );
    }
}
