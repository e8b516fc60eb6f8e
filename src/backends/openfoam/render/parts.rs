//! The faces of the parts of sides and of the baffles of a [`FoamCase`], and the patches the
//! mesh edit leaves (their names and face counts).

use nalgebra::Vector3;

use super::{FoamCase, SIDES};
use crate::case::fluid::GEOMETRY_TOLERANCE;

impl FoamCase {
    /// Index range (inclusive) along tangential axis `t` of the face centres inside
    /// [`lo`, `hi`] (tolerance `GEOMETRY_TOLERANCE` of a cell), or `None`.
    fn centre_range(&self, t: usize, lo: f64, hi: f64) -> Option<(usize, usize)> {
        let h = self.layout.spacing[t];
        let tol = GEOMETRY_TOLERANCE * h;
        let inside: Vec<usize> = (0..self.layout.dims[t])
            .filter(|m| {
                let c = self.layout.origin[t] + (*m as f64 + 0.5) * h;
                c >= lo - tol && c <= hi + tol
            })
            .collect();
        Some((*inside.first()?, *inside.last()?))
    }

    /// The faces of plane `axis` selected by the box [`from`, `to`]: index ranges along the
    /// two tangential axes (increasing axis order).
    pub(super) fn face_block(
        &self,
        axis: usize,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Option<[(usize, (usize, usize)); 2]> {
        let [t1, t2] = tangential(axis);
        Some([
            (t1, self.centre_range(t1, from[t1], to[t1])?),
            (t2, self.centre_range(t2, from[t2], to[t2])?),
        ])
    }

    /// The topoSet box of a face block on the plane `axis = plane`: a quarter cell around
    /// the plane and around the outermost selected face centres, so that it holds exactly
    /// the block's faces whatever the round-off of OpenFOAM's face centres.
    pub(super) fn block_box(
        &self,
        axis: usize,
        plane: f64,
        block: &[(usize, (usize, usize)); 2],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let l = &self.layout;
        let mut lo = Vector3::zeros();
        let mut hi = Vector3::zeros();
        lo[axis] = plane - 0.25 * l.spacing[axis];
        hi[axis] = plane + 0.25 * l.spacing[axis];
        for (t, (m0, m1)) in block {
            let h = l.spacing[*t];
            lo[*t] = l.origin[*t] + (*m0 as f64 + 0.25) * h;
            hi[*t] = l.origin[*t] + (*m1 as f64 + 0.75) * h;
        }
        (lo, hi)
    }

    pub(super) fn side_plane(&self, side: usize) -> f64 {
        let a = side / 2;
        let l = &self.layout;
        l.origin[a]
            + if side % 2 == 1 {
                l.dims[a] as f64 * l.spacing[a]
            } else {
                0.0
            }
    }

    /// For each face of `side` (index m1 + n1·m2 over the tangential axes), the part that
    /// owns it (the last whose box holds its centre), if any.
    fn side_owners(&self, side: usize) -> Vec<Option<usize>> {
        let [t1, t2] = tangential(side / 2);
        let (n1, n2) = (self.layout.dims[t1], self.layout.dims[t2]);
        let mut owner = vec![None; n1 * n2];
        for (q, part) in self.parts.iter().enumerate() {
            if part.side != side {
                continue;
            }
            let plane = self.side_plane(side);
            let a = side / 2;
            let tol = GEOMETRY_TOLERANCE * self.layout.spacing[a];
            if plane < part.from[a] - tol || plane > part.to[a] + tol {
                continue;
            }
            if let Some([(_, (a0, a1)), (_, (b0, b1))]) = self.face_block(a, &part.from, &part.to) {
                for m2 in b0..=b1 {
                    for m1 in a0..=a1 {
                        owner[m1 + n1 * m2] = Some(q);
                    }
                }
            }
        }
        owner
    }

    /// Faces of each part after later parts have taken theirs, in the order of `parts`.
    /// A part with none is left out of the OpenFOAM case.
    pub fn part_faces(&self) -> Vec<usize> {
        let mut count = vec![0; self.parts.len()];
        for side in 0..6 {
            for q in self.side_owners(side).into_iter().flatten() {
                count[q] += 1;
            }
        }
        count
    }

    /// Faces of each side that belong to no part (0 for a side split entirely into parts:
    /// OpenFOAM then drops the side's patch).
    pub fn side_faces_left(&self) -> [usize; 6] {
        let mut left = [0; 6];
        for (side, n) in left.iter_mut().enumerate() {
            *n = self
                .side_owners(side)
                .iter()
                .filter(|o| o.is_none())
                .count();
        }
        left
    }

    /// Faces of each baffle, faces of earlier baffles excluded, in the order of `baffles`.
    pub fn baffle_faces(&self) -> Vec<usize> {
        let mut taken: Vec<(usize, i64, usize, usize)> = Vec::new();
        let mut counts = Vec::with_capacity(self.baffles.len());
        for b in &self.baffles {
            let mut count = 0;
            if b.axis < 3 {
                let plane = ((b.position - self.layout.origin[b.axis])
                    / self.layout.spacing[b.axis])
                    .round() as i64;
                if let Some([(_, (a0, a1)), (_, (c0, c1))]) =
                    self.face_block(b.axis, &b.from, &b.to)
                {
                    for m2 in c0..=c1 {
                        for m1 in a0..=a1 {
                            let key = (b.axis, plane, m1, m2);
                            if !taken.contains(&key) {
                                taken.push(key);
                                count += 1;
                            }
                        }
                    }
                }
            }
            counts.push(count);
        }
        counts
    }

    /// Whether blockMesh's mesh must be edited (parts or baffles).
    pub fn needs_mesh_edit(&self) -> bool {
        !self.baffles.is_empty() || self.part_faces().iter().any(|&n| n > 0)
    }

    /// Expected patches after the mesh edit with their face counts, in no particular order:
    /// the sides (dropped when split entirely into parts), the parts with faces, and both
    /// sides of each baffle.
    pub fn expected_patches(&self) -> Vec<(String, usize)> {
        let l = &self.layout;
        let mut out = Vec::new();
        let left = self.side_faces_left();
        let edited = self.needs_mesh_edit();
        for (side, name) in SIDES.iter().enumerate() {
            let [t1, t2] = tangential(side / 2);
            let all = l.dims[t1] * l.dims[t2];
            let n = if edited { left[side] } else { all };
            if n > 0 || !edited {
                out.push((name.to_string(), n));
            }
        }
        for (part, n) in self.parts.iter().zip(self.part_faces()) {
            if n > 0 {
                out.push((part.name.clone(), n));
            }
        }
        for (b, n) in self.baffles.iter().zip(self.baffle_faces()) {
            out.push((baffle_patch(&b.name, 0), n));
            out.push((baffle_patch(&b.name, 1), n));
        }
        out
    }
}

/// master; 1: the other).
pub fn baffle_patch(name: &str, side: usize) -> String {
    format!("{name}_{}", if side == 0 { "master" } else { "slave" })
}

/// The two axes other than `axis`, in increasing order.
fn tangential(axis: usize) -> [usize; 2] {
    match axis {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

#[cfg(test)]
mod tests {
    use crate::backends::openfoam::render::fixtures::{sections, sheet_pile, SHEET_PILE};
    use crate::backends::openfoam::render::{box_values, mesh_edit_dicts, PressureBc};

    #[test]
    fn sheet_pile_parts_and_baffle_are_selected_like_the_native_solver() {
        let (_, _, c) = sections(SHEET_PILE);
        let case = sheet_pile(&c).unwrap();
        assert_eq!(case.parts.len(), 2);
        assert_eq!(case.parts[0].bc.p, PressureBc::FixedValue(200.0));
        // hl inherits the side's conditions.
        assert_eq!(case.parts[1].bc, case.patches[5]);
        // Face centres at x = 2.5 … 27.5 mm go to kb, 32.5 … 57.5 mm to hl; none is left.
        assert_eq!(case.part_faces(), vec![6, 6]);
        assert_eq!(case.side_faces_left()[5], 0);
        // Pile faces at z = 16.3, 21.0, 25.7 mm (box from z = 14 mm).
        assert_eq!(case.baffle_faces(), vec![3]);
        let mut want = case.expected_patches();
        want.sort();
        let names: Vec<&str> = want.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "baffle0_master",
                "baffle0_slave",
                "hl",
                "kb",
                "xmax",
                "xmin",
                "ymax",
                "ymin",
                "zmin"
            ]
        );
        let v = box_values(&case).unwrap();
        // kb: p = 200 Pa rendered kinematic; the baffle sides are walls.
        assert!(v["P_EXTRA_PATCHES"]
            .contains("kb\n    {\n        type fixedValue; value uniform 2e-1;"));
        assert!(v["U_EXTRA_PATCHES"]
            .contains("baffle0_slave\n    {\n        type fixedValue; value uniform (0 0 0);"));
        let dicts = mesh_edit_dicts(&case).unwrap();
        let names: Vec<&str> = dicts.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(
            names,
            [
                "system/topoSetDict",
                "system/createPatchDict",
                "system/createBafflesDict"
            ]
        );
        let topo = &dicts[0].1;
        // kb: a quarter cell (1.17 mm) around the plane z = 28 mm and a quarter cell (1.25 mm)
        // beyond the outermost face centres x = 2.5 and 27.5 mm.
        assert!(
            topo.contains("box (1.25e-3 2.5e-4 2.6833333333333338e-2) (2.875e-2 7.5e-4 2.916666666666667e-2);"),
            "{topo}"
        );
        assert!(topo.contains("source  setToFaceZone;"));
        assert!(dicts[2].1.contains("zoneName    baffle0;"));
    }

    #[test]
    fn later_parts_win_and_empty_parts_are_dropped() {
        let (_, _, mut c) = sections(SHEET_PILE);
        // A third part over the whole surface takes every face from kb and hl.
        let mut all = c.patches.zmax.as_ref().unwrap().parts[1].clone();
        all.name = "all".into();
        all.from = vec![0.0, 0.0, 0.028];
        c.patches.zmax.as_mut().unwrap().parts.push(all);
        let case = sheet_pile(&c).unwrap();
        assert_eq!(case.part_faces(), vec![0, 0, 12]);
        let patch_names: Vec<String> = case.expected_patches().into_iter().map(|p| p.0).collect();
        assert!(patch_names.contains(&"all".to_string()));
        assert!(!patch_names.contains(&"kb".to_string()));
        // Only the surviving part is written: kb and hl have no topoSet action and no entry.
        let dicts = mesh_edit_dicts(&case).unwrap();
        assert!(!dicts[0].1.contains("name    kb;"));
        assert!(!dicts[1].1.contains("name kb;"));
        assert!(!box_values(&case).unwrap()["P_EXTRA_PATCHES"].contains("kb"));
        // A part covering half of kb: kb keeps the 3 other faces, zmax keeps none.
        let (_, _, mut c) = sections(SHEET_PILE);
        let mut half = c.patches.zmax.as_ref().unwrap().parts[0].clone();
        half.name = "kb_right".into();
        half.from[0] = 0.015;
        c.patches.zmax.as_mut().unwrap().parts.push(half);
        let case = sheet_pile(&c).unwrap();
        assert_eq!(case.part_faces(), vec![3, 6, 3]);
        // kb's set is kb's box minus kb_right's.
        assert!(mesh_edit_dicts(&case).unwrap()[0]
            .1
            .contains("action  subtract;"));
    }
}
