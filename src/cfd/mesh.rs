//! Structured Cartesian finite-volume mesh: uniform cells in a box.
//!
//! Owns the geometry and the face addressing used by every other part of the solver.
//! Numbering (fixed, so that fields can be exchanged and checkpointed):
//!
//! * cell index c = i + nx·(j + ny·k), i along x fastest, z up;
//! * faces 0..n_internal: internal faces in OpenFOAM's upper-triangular order (ascending
//!   owner, then ascending neighbour; for each cell its +x, +y, +z face). The owner is the
//!   cell on the low side, the face normal points from owner to neighbour;
//! * faces n_internal..n_faces: boundary faces, box face by box face (xmin, xmax, ymin, ymax,
//!   zmin, zmax), each in ascending cell order; the normal points out of the domain.
//!
//! A graded or unstructured mesh would replace this type; the solver only uses the
//! accessors below (and assumes orthogonality: no non-orthogonal correction, SPEC §2.1).

// Numerical kernels loop over several parallel per-cell / per-face arrays by index.
#![allow(clippy::needless_range_loop)]

use std::ops::Range;

use nalgebra::Vector3;

use crate::cfd::config::MeshSection;
use crate::cfd::faces::{FaceGrid, GridFace};
use crate::cfd::BoxFace;
use crate::error::CaseError;

/// A cell addressed both by index and by (i, j, k).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CellId {
    /// Linear index i + nx·(j + ny·k).
    pub index: usize,
    /// Index along x.
    pub i: usize,
    /// Index along y.
    pub j: usize,
    /// Index along z.
    pub k: usize,
}

impl std::fmt::Display for CellId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cell {} (i={}, j={}, k={})",
            self.index, self.i, self.j, self.k
        )
    }
}

/// Uniform structured mesh of `nx × ny × nz` cells.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuredMesh {
    origin: Vector3<f64>,
    cells: [usize; 3],
    spacing: Vector3<f64>,
    n_cells: usize,
    /// Owner (low-side cell) of each internal face.
    owner: Vec<usize>,
    /// Neighbour (high-side cell) of each internal face.
    neighbour: Vec<usize>,
    /// Normal axis (0, 1, 2) of every face, internal and boundary.
    face_axis: Vec<u8>,
    /// Adjacent cell of each boundary face (indexed from 0 = first boundary face).
    boundary_cell: Vec<usize>,
    /// Start of each box face's block of boundary faces (global face index), plus the end.
    patch_start: [usize; 7],
    /// For every cell its six faces (−x, +x, −y, +y, −z, +z) as global face indices.
    cell_faces: Vec<[usize; 6]>,
}

impl StructuredMesh {
    /// Build the mesh of a validated `[mesh]` section.
    pub fn from_section(section: &MeshSection) -> Result<Self, CaseError> {
        section.validate()?;
        Ok(Self::new(
            Vector3::new(section.origin[0], section.origin[1], section.origin[2]),
            [section.cells[0], section.cells[1], section.cells[2]],
            Vector3::new(section.lengths[0], section.lengths[1], section.lengths[2]),
        ))
    }

    /// Build a mesh of `cells` cells over the box `origin .. origin + lengths` (m).
    ///
    /// # Panics
    /// If a cell count is zero or a length is not positive (use [`Self::from_section`] for
    /// user input).
    pub fn new(origin: Vector3<f64>, cells: [usize; 3], lengths: Vector3<f64>) -> Self {
        assert!(cells.iter().all(|n| *n >= 1), "cell counts must be >= 1");
        assert!(lengths.iter().all(|l| *l > 0.0), "lengths must be > 0");
        let [nx, ny, nz] = cells;
        let n_cells = nx * ny * nz;
        let spacing = Vector3::new(
            lengths.x / nx as f64,
            lengths.y / ny as f64,
            lengths.z / nz as f64,
        );
        let mut owner = Vec::new();
        let mut neighbour = Vec::new();
        let mut face_axis = Vec::new();
        let mut cell_faces = vec![[usize::MAX; 6]; n_cells];
        let stride = [1, nx, nx * ny];
        for c in 0..n_cells {
            let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
            for a in 0..3 {
                if ijk[a] + 1 < cells[a] {
                    let f = owner.len();
                    owner.push(c);
                    neighbour.push(c + stride[a]);
                    face_axis.push(a as u8);
                    cell_faces[c][2 * a + 1] = f;
                    cell_faces[c + stride[a]][2 * a] = f;
                }
            }
        }
        let mut boundary_cell = Vec::new();
        let mut patch_start = [0; 7];
        let n_internal = owner.len();
        for face in BoxFace::ALL {
            let side = face.index();
            patch_start[side] = n_internal + boundary_cell.len();
            let a = face.axis();
            let high = face.is_high();
            for c in 0..n_cells {
                let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
                let on = if high {
                    ijk[a] + 1 == cells[a]
                } else {
                    ijk[a] == 0
                };
                if on {
                    cell_faces[c][side] = n_internal + boundary_cell.len();
                    boundary_cell.push(c);
                    face_axis.push(a as u8);
                }
            }
        }
        patch_start[6] = n_internal + boundary_cell.len();
        StructuredMesh {
            origin,
            cells,
            spacing,
            n_cells,
            owner,
            neighbour,
            face_axis,
            boundary_cell,
            patch_start,
            cell_faces,
        }
    }

    /// The `[mesh]` section describing this mesh.
    pub fn to_section(&self) -> MeshSection {
        MeshSection {
            origin: self.origin.iter().copied().collect(),
            cells: self.cells.to_vec(),
            lengths: (0..3)
                .map(|a| self.spacing[a] * self.cells[a] as f64)
                .collect(),
        }
    }

    /// Number of cells along x, y, z.
    pub fn cells(&self) -> [usize; 3] {
        self.cells
    }

    /// Total number of cells.
    pub fn n_cells(&self) -> usize {
        self.n_cells
    }

    /// Number of internal faces.
    pub fn n_internal_faces(&self) -> usize {
        self.owner.len()
    }

    /// Number of faces, internal and boundary (the length of `FlowState::phi`).
    pub fn n_faces(&self) -> usize {
        self.face_axis.len()
    }

    /// Lower corner of the box (m).
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// Cell size along x, y, z (m).
    pub fn spacing(&self) -> Vector3<f64> {
        self.spacing
    }

    /// Cell volume (m³); all cells are equal.
    pub fn cell_volume(&self) -> f64 {
        self.spacing.x * self.spacing.y * self.spacing.z
    }

    /// Area (m²) of a face normal to `axis`.
    pub fn face_area(&self, axis: usize) -> f64 {
        match axis {
            0 => self.spacing.y * self.spacing.z,
            1 => self.spacing.x * self.spacing.z,
            _ => self.spacing.x * self.spacing.y,
        }
    }

    /// (i, j, k) of cell `c`.
    pub fn cell_ijk(&self, c: usize) -> [usize; 3] {
        let [nx, ny, _] = self.cells;
        [c % nx, (c / nx) % ny, c / (nx * ny)]
    }

    /// Index of cell (i, j, k).
    pub fn cell_index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.cells[0] * (j + self.cells[1] * k)
    }

    /// Index and (i, j, k) of cell `c`.
    pub fn cell_id(&self, c: usize) -> CellId {
        let [i, j, k] = self.cell_ijk(c);
        CellId { index: c, i, j, k }
    }

    /// Centre of cell `c` (m).
    pub fn cell_centre(&self, c: usize) -> Vector3<f64> {
        let ijk = self.cell_ijk(c);
        Vector3::new(
            self.origin.x + (ijk[0] as f64 + 0.5) * self.spacing.x,
            self.origin.y + (ijk[1] as f64 + 0.5) * self.spacing.y,
            self.origin.z + (ijk[2] as f64 + 0.5) * self.spacing.z,
        )
    }

    /// The cell containing `point` (faces belong to the higher cell, the upper box faces to
    /// the last cell), or `None` outside the box.
    pub fn locate(&self, point: &Vector3<f64>) -> Option<usize> {
        let mut ijk = [0usize; 3];
        for a in 0..3 {
            let s = (point[a] - self.origin[a]) / self.spacing[a];
            if !(s >= 0.0 && s <= self.cells[a] as f64) {
                return None;
            }
            ijk[a] = (s.floor() as usize).min(self.cells[a] - 1);
        }
        Some(self.cell_index(ijk[0], ijk[1], ijk[2]))
    }

    /// Owner and neighbour cells of internal face `f`.
    pub fn face_cells(&self, f: usize) -> (usize, usize) {
        (self.owner[f], self.neighbour[f])
    }

    /// Owner cells of all internal faces.
    pub fn owners(&self) -> &[usize] {
        &self.owner
    }

    /// Neighbour cells of all internal faces.
    pub fn neighbours(&self) -> &[usize] {
        &self.neighbour
    }

    /// Normal axis (0, 1, 2) of face `f`.
    pub fn face_axis(&self, f: usize) -> usize {
        self.face_axis[f] as usize
    }

    /// Whether `f` is a boundary face.
    pub fn is_boundary_face(&self, f: usize) -> bool {
        f >= self.owner.len()
    }

    /// Cell adjacent to boundary face `f` (a global face index >= `n_internal_faces`).
    pub fn boundary_face_cell(&self, f: usize) -> usize {
        self.boundary_cell[f - self.owner.len()]
    }

    /// Global face indices of box face `face`, in ascending order of their cells.
    pub fn box_face_range(&self, face: BoxFace) -> Range<usize> {
        self.patch_start[face.index()]..self.patch_start[face.index() + 1]
    }

    /// Box face of boundary face `f`.
    pub fn box_face_of(&self, f: usize) -> BoxFace {
        BoxFace::ALL
            .into_iter()
            .find(|s| self.box_face_range(*s).contains(&f))
            .expect("not a boundary face")
    }

    /// The grid geometry of the face selection (`cfd::faces`).
    pub fn face_grid(&self) -> FaceGrid {
        FaceGrid {
            origin: self.origin.into(),
            spacing: self.spacing.into(),
            cells: self.cells,
        }
    }

    /// Global index of grid face `g` (a boundary face on the planes 0 and `cells[axis]`,
    /// else the internal face between the cells on either side of plane `g.plane`).
    pub fn grid_face_index(&self, g: &GridFace) -> usize {
        let a = g.axis;
        if g.plane == 0 || g.plane == self.cells[a] {
            let face = BoxFace::of_axis(a, g.plane != 0);
            return self.box_face_range(face).start + self.face_grid().position(g);
        }
        let mut ijk = [0; 3];
        ijk[a] = g.plane - 1;
        for (t, m) in crate::cfd::faces::tangential(a).into_iter().zip(g.t) {
            ijk[t] = m;
        }
        self.cell_faces[self.cell_index(ijk[0], ijk[1], ijk[2])][2 * a + 1]
    }

    /// Unit normal of face `f`: from owner to neighbour for internal faces, outward for
    /// boundary faces.
    pub fn face_normal(&self, f: usize) -> Vector3<f64> {
        let a = self.face_axis(f);
        let mut n = Vector3::zeros();
        n[a] = if self.is_boundary_face(f) && !self.box_face_of(f).is_high() {
            -1.0
        } else {
            1.0
        };
        n
    }

    /// Face area vector S_f = |S| n̂ (m²).
    pub fn face_area_vector(&self, f: usize) -> Vector3<f64> {
        self.face_normal(f) * self.face_area(self.face_axis(f))
    }

    /// Centre of face `f` (m).
    pub fn face_centre(&self, f: usize) -> Vector3<f64> {
        let a = self.face_axis(f);
        let (c, sign) = if self.is_boundary_face(f) {
            (self.boundary_face_cell(f), self.face_normal(f)[a])
        } else {
            (self.owner[f], 1.0)
        };
        let mut x = self.cell_centre(c);
        x[a] += 0.5 * sign * self.spacing[a];
        x
    }

    /// The six faces (−x, +x, −y, +y, −z, +z) of cell `c` as global face indices.
    pub fn cell_faces(&self, c: usize) -> &[usize; 6] {
        &self.cell_faces[c]
    }

    /// Neighbour of cell `c` across its face on `side` (0..6 as in [`Self::cell_faces`]).
    pub fn neighbour_of(&self, c: usize, side: usize) -> Option<usize> {
        let f = self.cell_faces[c][side];
        if self.is_boundary_face(f) {
            None
        } else if side % 2 == 1 {
            Some(self.neighbour[f])
        } else {
            Some(self.owner[f])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_geometry() {
        let m = StructuredMesh::new(
            Vector3::new(0.0, 0.0, 0.0),
            [3, 2, 4],
            Vector3::new(3.0, 1.0, 2.0),
        );
        assert_eq!(m.n_cells(), 24);
        // internal faces: x 2*2*4 + y 3*1*4 + z 3*2*3
        assert_eq!(m.n_internal_faces(), 16 + 12 + 18);
        assert_eq!(m.n_faces(), 46 + 2 * (8 + 12 + 6));
        assert_eq!(m.cell_index(1, 1, 2), 1 + 3 * (1 + 2 * 2));
        assert_eq!(m.cell_ijk(16), [1, 1, 2]);
        assert_eq!(m.cell_centre(16), Vector3::new(1.5, 0.75, 1.25));
        // upper-triangular ordering
        for f in 1..m.n_internal_faces() {
            let (o0, n0) = m.face_cells(f - 1);
            let (o1, n1) = m.face_cells(f);
            assert!(o0 < n0 && (o0 < o1 || (o0 == o1 && n0 < n1)));
        }
        for c in 0..m.n_cells() {
            for side in 0..6 {
                let f = m.cell_faces(c)[side];
                let x = m.face_centre(f);
                let d = x - m.cell_centre(c);
                assert!((d.norm() - 0.5 * m.spacing()[side / 2]).abs() < 1e-12);
                if m.is_boundary_face(f) {
                    assert_eq!(m.box_face_of(f).index(), side);
                    assert!(m.face_normal(f).dot(&d) > 0.0);
                    assert_eq!(m.boundary_face_cell(f), c);
                }
            }
        }
        assert_eq!(m.locate(&Vector3::new(1.5, 0.75, 1.25)), Some(16));
        assert_eq!(m.locate(&Vector3::new(3.0, 1.0, 2.0)), Some(23));
        assert_eq!(m.locate(&Vector3::new(-0.1, 0.5, 0.5)), None);
    }

    #[test]
    fn grid_faces_address_every_face() {
        let m = StructuredMesh::new(
            Vector3::new(-1.0, 0.5, 2.0),
            [3, 2, 4],
            Vector3::new(3.0, 1.0, 2.0),
        );
        let grid = m.face_grid();
        for f in 0..m.n_faces() {
            let a = m.face_axis(f);
            let x = m.face_centre(f);
            let h = m.spacing();
            let o = m.origin();
            let mut t = [0; 2];
            for (slot, b) in t.iter_mut().zip(crate::cfd::faces::tangential(a)) {
                *slot = ((x[b] - o[b]) / h[b]).floor() as usize;
            }
            let g = GridFace {
                axis: a,
                plane: ((x[a] - o[a]) / h[a]).round() as usize,
                t,
            };
            assert_eq!(m.grid_face_index(&g), f, "{g:?}");
            let c = grid.centre(&g);
            assert!((0..3).all(|k| (c[k] - x[k]).abs() < 1e-12), "{c:?} {x:?}");
        }
    }
}
