//! The faces of the parts of sides and of the baffles of a [`FoamCase`], and the patches the
//! mesh edit leaves (their names and face counts). The faces are selected by `cfd::faces`,
//! the rule the native solver's boundary uses, so both engines give a part or a baffle the
//! same faces.

use super::FoamCase;
use crate::cfd::faces::{BaffleBox, FaceGrid, FaceSelection, PartBox};
use crate::cfd::BoxFace;

impl FoamCase {
    /// The grid of the mesh, for the face selection.
    pub fn face_grid(&self) -> FaceGrid {
        let l = &self.layout;
        FaceGrid {
            origin: l.origin.into(),
            spacing: l.spacing.into(),
            cells: l.dims,
        }
    }

    /// The faces of every part (later parts of a side win) and baffle (earlier baffles keep
    /// their faces), in the order of `parts` and `baffles`; a baffle with an axis outside
    /// 0..3 selects none.
    pub fn face_selection(&self) -> FaceSelection {
        let parts: Vec<PartBox> = self
            .parts
            .iter()
            .map(|p| PartBox {
                face: p.side,
                from: p.from.as_slice(),
                to: p.to.as_slice(),
            })
            .collect();
        let baffles: Vec<BaffleBox> = self
            .baffles
            .iter()
            .map(|b| BaffleBox {
                axis: b.axis,
                position: b.position,
                from: b.from.as_slice(),
                to: b.to.as_slice(),
            })
            .collect();
        self.face_grid().select(&parts, &baffles)
    }

    /// Faces of each part after later parts have taken theirs, in the order of `parts`.
    /// A part with none is left out of the OpenFOAM case.
    pub fn part_faces(&self) -> Vec<usize> {
        self.face_selection().parts.iter().map(Vec::len).collect()
    }

    /// Faces of each side that belong to no part (0 for a side split entirely into parts:
    /// OpenFOAM then drops the side's patch), in the order of [`BoxFace::ALL`].
    pub fn side_faces_left(&self) -> [usize; 6] {
        self.face_selection()
            .owners
            .map(|owners| owners.iter().filter(|o| o.is_none()).count())
    }

    /// Faces of each baffle, faces of earlier baffles excluded, in the order of `baffles`.
    pub fn baffle_faces(&self) -> Vec<usize> {
        self.face_selection().baffles.iter().map(Vec::len).collect()
    }

    /// Whether blockMesh's mesh must be edited (parts or baffles).
    pub fn needs_mesh_edit(&self) -> bool {
        !self.baffles.is_empty() || self.part_faces().iter().any(|&n| n > 0)
    }

    /// Expected patches after the mesh edit with their face counts, in no particular order:
    /// the sides (dropped when split entirely into parts), the parts with faces, and both
    /// sides of each baffle.
    pub fn expected_patches(&self) -> Vec<(String, usize)> {
        let grid = self.face_grid();
        let mut out = Vec::new();
        let left = self.side_faces_left();
        let edited = self.needs_mesh_edit();
        for face in BoxFace::ALL {
            let n = if edited {
                left[face.index()]
            } else {
                grid.faces_per_plane(face.axis())
            };
            if n > 0 || !edited {
                out.push((face.to_string(), n));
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

/// Patch names of the two sides of baffle `name` (0: lower-coordinate side, createBaffles'
/// master; 1: the other).
pub fn baffle_patch(name: &str, side: usize) -> String {
    format!("{name}_{}", if side == 0 { "master" } else { "slave" })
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
    fn native_boundary_and_openfoam_case_hold_the_same_faces() {
        use crate::cfd::{Boundary, StructuredMesh};
        let (f, m, mut c) = sections(SHEET_PILE);
        // Overlapping parts too: a third part over the middle of the surface.
        let mut mid = c.patches.zmax.as_ref().unwrap().parts[0].clone();
        mid.name = "mid".into();
        mid.from[0] = 0.020;
        mid.to[0] = 0.040;
        c.patches.zmax.as_mut().unwrap().parts.push(mid);
        let case = sheet_pile(&c).unwrap();
        let mesh = StructuredMesh::from_section(&m).unwrap();
        let native = Boundary::new(&mesh, &c, f.density).unwrap();
        let selection = case.face_selection();
        let faces_of = |name: &str| -> Vec<usize> {
            let id = native.patch_id(name).unwrap();
            let mut v: Vec<usize> = native
                .sides()
                .iter()
                .filter(|s| s.patch == id)
                .map(|s| s.face)
                .collect();
            v.dedup();
            v
        };
        let openfoam = |faces: &[crate::cfd::faces::GridFace]| -> Vec<usize> {
            let mut v: Vec<usize> = faces.iter().map(|g| mesh.grid_face_index(g)).collect();
            v.sort_unstable();
            v
        };
        for (q, part) in case.parts.iter().enumerate() {
            assert_eq!(
                faces_of(&part.name),
                openfoam(&selection.parts[q]),
                "{}",
                part.name
            );
        }
        assert_eq!(case.part_faces(), vec![4, 4, 4]);
        assert_eq!(faces_of("baffles[0]"), openfoam(&selection.baffles[0]));
        assert_eq!(selection.baffles[0].len(), 3);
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
        // kb's set holds its three remaining faces (centres x = 2.5, 7.5, 12.5 mm): one box
        // ending a quarter cell past x = 12.5 mm, before kb_right's first centre.
        let topo = mesh_edit_dicts(&case).unwrap()[0].1.clone();
        let kb: Vec<&str> = topo
            .split("    {\n")
            .filter(|a| a.contains("name    kb;"))
            .collect();
        assert_eq!(kb.len(), 1, "{topo}");
        assert!(
            kb[0].contains("action  new;") && kb[0].contains("box (1.25e-3 2.5e-4 "),
            "{}",
            kb[0]
        );
        let x_hi: f64 = kb[0]
            .split(") (")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|x| x.parse().ok())
            .expect("box upper corner");
        assert!((x_hi - 0.01375).abs() < 1e-12, "{x_hi}");
        assert!(!topo.contains("subtract"), "{topo}");
    }
}
