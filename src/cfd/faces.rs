//! Face selection of patch parts and baffles (`[[cfd.patches.<face>.parts]]`,
//! `[[cfd.baffles]]`, SPEC §2.6, §4.4) on the structured grid: the one rule by which both
//! fluid engines decide which cell faces a part or a baffle holds. The native boundary
//! (`boundary.rs`) takes its faces from here, and the OpenFOAM backend writes the same faces
//! into its `topoSet` dictionary (`backends::openfoam::render`).
//!
//! The rule: a face belongs to a box [from, to] when its centre lies inside along the two
//! axes of its plane, with the tolerance [`GEOMETRY_TOLERANCE`] of a cell size. A part
//! selects faces of its box face (only if its box contains that face's plane); where parts of
//! one box face overlap, the later part wins. A baffle selects the internal faces of the
//! interior cell-face plane `axis = position`; a face of an earlier baffle stays with it.

use super::config::{CfdSection, MeshSection, GEOMETRY_TOLERANCE};
use super::BoxFace;

/// The two axes other than `axis`, in increasing order (the axes of a face's plane).
pub fn tangential(axis: usize) -> [usize; 2] {
    match axis {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

/// The geometry of a uniform structured grid that the selection needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceGrid {
    /// Lower corner of the box [m].
    pub origin: [f64; 3],
    /// Cell size along x, y, z [m].
    pub spacing: [f64; 3],
    /// Cells along x, y, z.
    pub cells: [usize; 3],
}

/// A cell face of the grid: normal `axis`, on the cell-face plane `plane` (0 and
/// `cells[axis]` are the box faces), at the cell indices `t` along the two tangential axes
/// ([`tangential`] order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GridFace {
    /// Normal axis, 0..3.
    pub axis: usize,
    /// Plane index along `axis`, 0..=cells[axis].
    pub plane: usize,
    /// Cell indices along the two tangential axes.
    pub t: [usize; 2],
}

/// A rectangle of faces on one plane: index ranges (inclusive) along the two tangential
/// axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceBlock {
    /// Normal axis, 0..3.
    pub axis: usize,
    /// Plane index along `axis`.
    pub plane: usize,
    /// (first, last) cell index along each tangential axis.
    pub t: [(usize, usize); 2],
}

/// The faces a part or baffle selects, resolved against the others.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceSelection {
    /// Faces of each part (order of the parts given), without those of later parts of the
    /// same box face, in ascending position ([`FaceGrid::position`]).
    pub parts: Vec<Vec<GridFace>>,
    /// Faces of each baffle (order given), without those of earlier baffles, ascending.
    pub baffles: Vec<Vec<GridFace>>,
    /// For each box face ([`BoxFace::index`]) and each of its faces (by position), the part
    /// that holds it.
    pub owners: [Vec<Option<usize>>; 6],
}

/// A part to select: the box face it belongs to and its box corners [m] (3 entries each).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartBox<'a> {
    pub face: BoxFace,
    pub from: &'a [f64],
    pub to: &'a [f64],
}

/// A baffle to select: normal axis, plane coordinate [m] and box corners [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaffleBox<'a> {
    pub axis: usize,
    pub position: f64,
    pub from: &'a [f64],
    pub to: &'a [f64],
}

impl FaceGrid {
    /// The grid of a validated `[mesh]` section.
    pub fn of_section(mesh: &MeshSection) -> Self {
        FaceGrid {
            origin: [mesh.origin[0], mesh.origin[1], mesh.origin[2]],
            spacing: [mesh.spacing(0), mesh.spacing(1), mesh.spacing(2)],
            cells: [mesh.cells[0], mesh.cells[1], mesh.cells[2]],
        }
    }

    /// Selection tolerance along `axis` [m].
    fn tolerance(&self, axis: usize) -> f64 {
        GEOMETRY_TOLERANCE * self.spacing[axis]
    }

    /// Coordinate [m] of cell-face plane `plane` along `axis`.
    pub fn plane_coordinate(&self, axis: usize, plane: usize) -> f64 {
        self.origin[axis] + plane as f64 * self.spacing[axis]
    }

    /// Index of the cell-face plane of box face `face` along its axis.
    pub fn box_face_plane(&self, face: BoxFace) -> usize {
        if face.is_high() {
            self.cells[face.axis()]
        } else {
            0
        }
    }

    /// Number of faces on a plane normal to `axis`.
    pub fn faces_per_plane(&self, axis: usize) -> usize {
        let [t1, t2] = tangential(axis);
        self.cells[t1] * self.cells[t2]
    }

    /// Position of a face within its plane, t[0] + cells[t1]·t[1]: the order of the native
    /// mesh's boundary faces of a box face (ascending cell index).
    pub fn position(&self, face: &GridFace) -> usize {
        face.t[0] + self.cells[tangential(face.axis)[0]] * face.t[1]
    }

    /// Centre of `face` [m].
    pub fn centre(&self, face: &GridFace) -> [f64; 3] {
        let mut x = [0.0; 3];
        x[face.axis] = self.plane_coordinate(face.axis, face.plane);
        for (t, m) in tangential(face.axis).into_iter().zip(face.t) {
            x[t] = self.origin[t] + (m as f64 + 0.5) * self.spacing[t];
        }
        x
    }

    /// Index range (inclusive) along axis `t` of the cell centres in [`lo`, `hi`], or `None`.
    pub fn centre_range(&self, t: usize, lo: f64, hi: f64) -> Option<(usize, usize)> {
        let tol = self.tolerance(t);
        let inside = |m: usize| {
            let c = self.origin[t] + (m as f64 + 0.5) * self.spacing[t];
            c >= lo - tol && c <= hi + tol
        };
        let first = (0..self.cells[t]).find(|m| inside(*m))?;
        let last = (0..self.cells[t]).rev().find(|m| inside(*m))?;
        Some((first, last))
    }

    /// The faces of plane `plane` normal to `axis` whose centres lie in the box
    /// [`from`, `to`] along the plane's axes, in ascending position.
    pub fn faces_in_box(
        &self,
        axis: usize,
        plane: usize,
        from: &[f64],
        to: &[f64],
    ) -> Vec<GridFace> {
        let [t1, t2] = tangential(axis);
        let (Some((a0, a1)), Some((b0, b1))) = (
            self.centre_range(t1, from[t1], to[t1]),
            self.centre_range(t2, from[t2], to[t2]),
        ) else {
            return Vec::new();
        };
        (b0..=b1)
            .flat_map(|m2| {
                (a0..=a1).map(move |m1| GridFace {
                    axis,
                    plane,
                    t: [m1, m2],
                })
            })
            .collect()
    }

    /// The faces part `part` selects on its own (before other parts take theirs): none if
    /// its box does not contain the plane of its box face.
    pub fn part_faces(&self, part: &PartBox) -> Vec<GridFace> {
        let a = part.face.axis();
        let plane = self.box_face_plane(part.face);
        let x = self.plane_coordinate(a, plane);
        let tol = self.tolerance(a);
        if x < part.from[a] - tol || x > part.to[a] + tol {
            return Vec::new();
        }
        self.faces_in_box(a, plane, part.from, part.to)
    }

    /// The cell-face plane of a baffle at `position` along `axis`, if it is an interior one.
    pub fn interior_plane(&self, axis: usize, position: f64) -> Option<usize> {
        let s = (position - self.origin[axis]) / self.spacing[axis];
        let m = s.round();
        ((s - m).abs() <= GEOMETRY_TOLERANCE && m >= 1.0 && m <= self.cells[axis] as f64 - 1.0)
            .then_some(m as usize)
    }

    /// The faces baffle `baffle` selects on its own: none unless its position is an interior
    /// cell-face plane.
    pub fn baffle_faces(&self, baffle: &BaffleBox) -> Vec<GridFace> {
        if baffle.axis > 2 {
            return Vec::new();
        }
        match self.interior_plane(baffle.axis, baffle.position) {
            Some(plane) => self.faces_in_box(baffle.axis, plane, baffle.from, baffle.to),
            None => Vec::new(),
        }
    }

    /// Resolve `parts` (later parts of a box face win) and `baffles` (earlier baffles win).
    pub fn select(&self, parts: &[PartBox], baffles: &[BaffleBox]) -> FaceSelection {
        let mut owners: [Vec<Option<usize>>; 6] =
            BoxFace::ALL.map(|f| vec![None; self.faces_per_plane(f.axis())]);
        for (q, part) in parts.iter().enumerate() {
            for face in self.part_faces(part) {
                owners[part.face.index()][self.position(&face)] = Some(q);
            }
        }
        let mut selected = vec![Vec::new(); parts.len()];
        for face in BoxFace::ALL {
            let [t1, _] = tangential(face.axis());
            let n1 = self.cells[t1];
            let plane = self.box_face_plane(face);
            for (k, owner) in owners[face.index()].iter().enumerate() {
                if let Some(q) = owner {
                    selected[*q].push(GridFace {
                        axis: face.axis(),
                        plane,
                        t: [k % n1, k / n1],
                    });
                }
            }
        }
        let mut taken = std::collections::BTreeSet::new();
        let baffles = baffles
            .iter()
            .map(|b| {
                self.baffle_faces(b)
                    .into_iter()
                    .filter(|f| taken.insert(*f))
                    .collect()
            })
            .collect();
        FaceSelection {
            parts: selected,
            baffles,
            owners,
        }
    }

    /// The faces of the parts of `cfd.patches` (box-face order, then the order of each
    /// face's `parts`; see [`section_parts`]) and of `cfd.baffles`.
    pub fn select_section(&self, cfd: &CfdSection) -> FaceSelection {
        let parts: Vec<PartBox> = section_parts(cfd).map(|(_, part)| part).collect();
        let baffles: Vec<BaffleBox> = cfd
            .baffles
            .iter()
            .map(|b| BaffleBox {
                axis: b.axis.index(),
                position: b.position,
                from: &b.from,
                to: &b.to,
            })
            .collect();
        self.select(&parts, &baffles)
    }

    /// `faces` (all on one plane) as rectangles: runs along the first tangential axis,
    /// merged across consecutive rows with the same run. A rectangle of faces is one block.
    pub fn blocks(&self, faces: &[GridFace]) -> Vec<FaceBlock> {
        let Some(first) = faces.first() else {
            return Vec::new();
        };
        let (axis, plane) = (first.axis, first.plane);
        let [t1, t2] = tangential(axis);
        let (n1, n2) = (self.cells[t1], self.cells[t2]);
        let mut on = vec![false; n1 * n2];
        for f in faces {
            debug_assert!(f.axis == axis && f.plane == plane, "faces of one plane");
            on[self.position(f)] = true;
        }
        let mut blocks: Vec<FaceBlock> = Vec::new();
        for m2 in 0..n2 {
            let mut m1 = 0;
            while m1 < n1 {
                if !on[m1 + n1 * m2] {
                    m1 += 1;
                    continue;
                }
                let start = m1;
                while m1 + 1 < n1 && on[m1 + 1 + n1 * m2] {
                    m1 += 1;
                }
                let run = (start, m1);
                match blocks
                    .iter_mut()
                    .find(|b| b.t[0] == run && b.t[1].1 + 1 == m2)
                {
                    Some(b) => b.t[1].1 = m2,
                    None => blocks.push(FaceBlock {
                        axis,
                        plane,
                        t: [run, (m2, m2)],
                    }),
                }
                m1 += 1;
            }
        }
        blocks
    }
}

/// The parts of `cfd.patches` with their box faces, in box-face order and then in the order
/// of each face's `parts` (the order of [`FaceSelection::parts`] for
/// [`FaceGrid::select_section`]).
pub fn section_parts(
    cfd: &CfdSection,
) -> impl Iterator<Item = (&super::config::PatchPart, PartBox<'_>)> {
    BoxFace::ALL.into_iter().flat_map(move |face| {
        cfd.patches.get(face).into_iter().flat_map(move |patch| {
            patch.parts.iter().map(move |part| {
                (
                    part,
                    PartBox {
                        face,
                        from: &part.from,
                        to: &part.to,
                    },
                )
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sheet-pile grid of SPEC §4.4: 12 × 1 × 6 cells over 60 × 1 × 28 mm.
    fn grid() -> FaceGrid {
        FaceGrid {
            origin: [0.0; 3],
            spacing: [0.005, 0.001, 0.028 / 6.0],
            cells: [12, 1, 6],
        }
    }

    #[test]
    fn later_parts_win_and_earlier_baffles_keep_their_faces() {
        let g = grid();
        let kb = PartBox {
            face: BoxFace::Zmax,
            from: &[0.0, 0.0, 0.028],
            to: &[0.030, 0.001, 0.028],
        };
        let right = PartBox {
            face: BoxFace::Zmax,
            from: &[0.015, 0.0, 0.028],
            to: &[0.060, 0.001, 0.028],
        };
        // A box that misses the plane of its face selects nothing.
        let below = PartBox {
            face: BoxFace::Zmax,
            from: &[0.0, 0.0, 0.0],
            to: &[0.060, 0.001, 0.027],
        };
        let pile = BaffleBox {
            axis: 0,
            position: 0.030,
            from: &[0.0, 0.0, 0.014],
            to: &[0.060, 0.001, 0.028],
        };
        let s = g.select(&[kb, right, below], &[pile, pile]);
        // kb: centres x = 2.5 … 27.5 mm, of which x >= 15 mm go to the later part.
        let xs = |q: usize| -> Vec<usize> { s.parts[q].iter().map(|f| f.t[0]).collect() };
        assert_eq!(xs(0), vec![0, 1, 2]);
        assert_eq!(xs(1), (3..12).collect::<Vec<_>>());
        assert!(s.parts[2].is_empty());
        assert!(s.parts[0].iter().all(|f| f.axis == 2 && f.plane == 6));
        assert_eq!(s.owners[BoxFace::Zmax.index()].iter().flatten().count(), 12);
        // The pile: x = 30 mm is plane 6; the face centres z = 16.3, 21.0, 25.7 mm.
        assert_eq!(
            s.baffles[0]
                .iter()
                .map(|f| (f.plane, f.t))
                .collect::<Vec<_>>(),
            vec![(6, [0, 3]), (6, [0, 4]), (6, [0, 5])]
        );
        assert!(s.baffles[1].is_empty());
        let c = g.centre(&s.baffles[0][0]);
        assert!((c[0] - 0.030).abs() < 1e-15 && (c[2] - 3.5 * 0.028 / 6.0).abs() < 1e-15);
        // Off-plane and boundary-plane baffles select nothing.
        for position in [0.031, 0.0, 0.060] {
            assert!(g.baffle_faces(&BaffleBox { position, ..pile }).is_empty());
        }
    }

    #[test]
    fn blocks_cover_exactly_the_faces() {
        // A 6 × 5 plane (normal y) with an L-shaped selection and a hole.
        let g = FaceGrid {
            origin: [0.0; 3],
            spacing: [1.0; 3],
            cells: [6, 2, 5],
        };
        let on = |i: usize, k: usize| (k < 2 && i < 5) || (k >= 2 && i < 2 && !(i == 1 && k == 3));
        let faces: Vec<GridFace> = (0..5)
            .flat_map(|k| (0..6).map(move |i| (i, k)))
            .filter(|(i, k)| on(*i, *k))
            .map(|(i, k)| GridFace {
                axis: 1,
                plane: 2,
                t: [i, k],
            })
            .collect();
        let blocks = g.blocks(&faces);
        let mut covered = Vec::new();
        for b in &blocks {
            for k in b.t[1].0..=b.t[1].1 {
                for i in b.t[0].0..=b.t[0].1 {
                    covered.push(GridFace {
                        axis: 1,
                        plane: 2,
                        t: [i, k],
                    });
                }
            }
        }
        covered.sort_by_key(|f| g.position(f));
        assert_eq!(covered, faces);
        // Rows 0–1 are one rectangle; rows 2, 4 (i = 0..1) merge only where runs match.
        assert_eq!(blocks.len(), 4, "{blocks:?}");
        let rect = g.faces_in_box(2, 0, &[0.0, 0.0, 0.0], &[3.0, 1.0, 0.0]);
        assert_eq!(g.blocks(&rect).len(), 1);
        assert!(g.blocks(&[]).is_empty());
    }
}
