//! Boundary conditions of the porous PISO solver, resolved face by face.
//!
//! Owns the translation of `[cfd.patches]` and `[[cfd.baffles]]` (SPEC §2.6) into a flat
//! list of [`Side`]s: every non-empty boundary face and both sides of every baffle face.
//! Each side knows its cell, its outward area vector, its velocity and pressure condition
//! and where its flux lives in `FlowState::phi`. Empty faces contribute nothing anywhere and
//! their directions carry no velocity component.
//!
//! To add a condition: add a variant to [`SideVelocity`] or [`SidePressure`], map it from
//! the case schema in [`Boundary::new`], and give it its value (`velocity_value`), its
//! per-component matrix behaviour (`component_fixed`) and its flux rule in `piso.rs`.

// Numerical kernels loop over several parallel per-cell / per-face arrays by index.
#![allow(clippy::needless_range_loop)]

use nalgebra::Vector3;

use super::mesh::StructuredMesh;
use crate::cfd::config::{CfdSection, PressureBc, VelocityBc};
use crate::cfd::BoxFace;
use crate::error::CaseError;

/// Velocity condition of one side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SideVelocity {
    /// Interstitial velocity fixed (m/s); flux n_P U_b·S.
    Fixed(Vector3<f64>),
    /// Superficial velocity u* (m/s); flux u*·S, value u*/n_P.
    Superficial(Vector3<f64>),
    /// Zero normal gradient; flux n_P HbyA_P·S (+ pressure correction).
    ZeroGradient,
    /// Normal component 0, tangential zero gradient; no flux.
    Slip,
    /// No-slip, no-flux wall of a baffle (U = 0, φ = 0).
    Baffle,
}

/// Pressure condition of one side (kinematic, m²/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SidePressure {
    /// Fixed kinematic pressure p/ρ_f.
    Fixed(f64),
    /// Zero normal gradient.
    ZeroGradient,
}

/// One boundary face (or one side of a baffle face) as seen from its cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Side {
    /// Global face index (into `FlowState::phi`).
    pub face: usize,
    /// Adjacent cell.
    pub cell: usize,
    /// Normal axis.
    pub axis: usize,
    /// Sign of the outward normal along `axis` (±1).
    pub sign: f64,
    /// Face area (m²).
    pub area: f64,
    /// 1/(distance from the cell centre to the face) (1/m).
    pub delta: f64,
    /// Velocity condition.
    pub u: SideVelocity,
    /// Pressure condition.
    pub p: SidePressure,
    /// Patch index into [`Boundary::patch_names`].
    pub patch: usize,
}

impl Side {
    /// Whether the flux through this side is carried in `FlowState::phi` (false for baffle
    /// sides, whose face flux is 0).
    pub fn owns_flux(&self) -> bool {
        !matches!(self.u, SideVelocity::Baffle)
    }

    /// Outward area vector S (m²).
    pub fn area_vector(&self) -> Vector3<f64> {
        let mut s = Vector3::zeros();
        s[self.axis] = self.sign * self.area;
        s
    }

    /// Whether velocity component `c` is of fixed-value type on this side.
    pub fn component_fixed(&self, c: usize) -> bool {
        match self.u {
            SideVelocity::Fixed(_) | SideVelocity::Superficial(_) | SideVelocity::Baffle => true,
            SideVelocity::ZeroGradient => false,
            SideVelocity::Slip => c == self.axis,
        }
    }

    /// Whether the velocity is fixed in all components (the side "fixes value" in
    /// OpenFOAM's sense).
    pub fn fixes_value(&self) -> bool {
        matches!(
            self.u,
            SideVelocity::Fixed(_) | SideVelocity::Superficial(_) | SideVelocity::Baffle
        )
    }

    /// Boundary value of U given the cell velocity `u_p` and cell porosity `n_p`.
    pub fn velocity_value(&self, u_p: &Vector3<f64>, n_p: f64) -> Vector3<f64> {
        match self.u {
            SideVelocity::Fixed(v) => v,
            SideVelocity::Superficial(v) => v / n_p,
            SideVelocity::ZeroGradient => *u_p,
            SideVelocity::Slip => {
                let mut v = *u_p;
                v[self.axis] = 0.0;
                v
            }
            SideVelocity::Baffle => Vector3::zeros(),
        }
    }

    /// Boundary value of the kinematic pressure given the cell value.
    pub fn pressure_value(&self, p_p: f64) -> f64 {
        match self.p {
            SidePressure::Fixed(v) => v,
            SidePressure::ZeroGradient => p_p,
        }
    }
}

/// All boundary conditions of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    sides: Vec<Side>,
    blocked: Vec<bool>,
    patch_names: Vec<String>,
    empty_axis: [bool; 3],
}

impl Boundary {
    /// Resolve the conditions of `cfd` (validated here against `mesh`) with fluid density
    /// `density` (kg/m³) to convert pressures to kinematic.
    pub fn new(mesh: &StructuredMesh, cfd: &CfdSection, density: f64) -> Result<Self, CaseError> {
        cfd.validate(&mesh.to_section())?;
        crate::error::check::positive("fluid.density", density)?;
        let mut patch_names: Vec<String> = BoxFace::ALL.iter().map(|f| f.to_string()).collect();
        let mut empty_axis = [false; 3];
        let mut sides = Vec::new();
        let h = mesh.spacing();
        // The faces of the parts and baffles: the rule the OpenFOAM backend shares.
        let selection = mesh.face_grid().select_section(cfd);
        // Index of the first part of the current box face in the selection's part order.
        let mut first_part = 0;
        for face in BoxFace::ALL {
            let axis = face.axis();
            let sign = face.sign();
            let default_patch;
            let patch = match cfd.patches.get(face) {
                Some(p) => p,
                None => {
                    default_patch = crate::cfd::config::Patch {
                        u: VelocityBc::wall(),
                        p: PressureBc::ZeroGradient,
                        parts: Vec::new(),
                    };
                    &default_patch
                }
            };
            let base = first_part;
            first_part += patch.parts.len();
            if matches!(patch.u, VelocityBc::Empty) {
                empty_axis[axis] = true;
                continue;
            }
            let part_ids: Vec<usize> = patch
                .parts
                .iter()
                .map(|part| {
                    patch_names.push(part.name.clone());
                    patch_names.len() - 1
                })
                .collect();
            let range = mesh.box_face_range(face);
            for f in range.clone() {
                // A face of a part takes the part's conditions, each defaulting to the face's.
                let (u_bc, p_bc, id) = match selection.owners[face.index()][f - range.start] {
                    Some(q) => {
                        let part = &patch.parts[q - base];
                        (
                            part.u.as_ref().unwrap_or(&patch.u),
                            part.p.as_ref().unwrap_or(&patch.p),
                            part_ids[q - base],
                        )
                    }
                    None => (&patch.u, &patch.p, face.index()),
                };
                let u = match u_bc {
                    VelocityBc::FixedValue { value } => {
                        SideVelocity::Fixed(Vector3::new(value[0], value[1], value[2]))
                    }
                    VelocityBc::SuperficialInlet { value } => {
                        SideVelocity::Superficial(Vector3::new(value[0], value[1], value[2]))
                    }
                    VelocityBc::ZeroGradient => SideVelocity::ZeroGradient,
                    VelocityBc::Slip => SideVelocity::Slip,
                    VelocityBc::Empty => {
                        return Err(CaseError::invalid(
                            format!("cfd.patches.{face}"),
                            "`empty` is not allowed here",
                        ))
                    }
                };
                let p = match p_bc {
                    PressureBc::FixedValue { value } => SidePressure::Fixed(value / density),
                    PressureBc::ZeroGradient => SidePressure::ZeroGradient,
                    PressureBc::Empty => {
                        return Err(CaseError::invalid(
                            format!("cfd.patches.{face}.p"),
                            "`empty` pressure with a non-empty velocity",
                        ))
                    }
                };
                sides.push(Side {
                    face: f,
                    cell: mesh.boundary_face_cell(f),
                    axis,
                    sign,
                    area: mesh.face_area(axis),
                    delta: 2.0 / h[axis],
                    u,
                    p,
                    patch: id,
                });
            }
        }
        let mut blocked = vec![false; mesh.n_internal_faces()];
        for (b, (baffle, faces)) in cfd.baffles.iter().zip(&selection.baffles).enumerate() {
            patch_names.push(format!("baffles[{b}]"));
            let id = patch_names.len() - 1;
            if faces.is_empty() {
                return Err(CaseError::invalid(
                    format!("cfd.baffles[{b}]"),
                    "selects no internal face",
                ));
            }
            let a = baffle.axis.index();
            let mut faces: Vec<usize> = faces.iter().map(|g| mesh.grid_face_index(g)).collect();
            faces.sort_unstable();
            for f in faces {
                blocked[f] = true;
                let (o, n) = mesh.face_cells(f);
                for (cell, sign) in [(o, 1.0), (n, -1.0)] {
                    sides.push(Side {
                        face: f,
                        cell,
                        axis: a,
                        sign,
                        area: mesh.face_area(a),
                        delta: 2.0 / h[a],
                        u: SideVelocity::Baffle,
                        p: SidePressure::ZeroGradient,
                        patch: id,
                    });
                }
            }
        }
        Ok(Boundary {
            sides,
            blocked,
            patch_names,
            empty_axis,
        })
    }

    /// Set the superficial velocity of every `superficial_inlet` side of box face `face`
    /// (not its parts) to `v` [m/s] (an inlet following a time table,
    /// [`crate::cfd::inlet_schedule`]).
    pub fn set_superficial(&mut self, face: BoxFace, v: Vector3<f64>) {
        for side in self.sides.iter_mut().filter(|s| s.patch == face.index()) {
            if let SideVelocity::Superficial(u) = &mut side.u {
                *u = v;
            }
        }
    }

    /// All sides: non-empty boundary faces in mesh order, then baffle sides.
    pub fn sides(&self) -> &[Side] {
        &self.sides
    }

    /// Whether internal face `f` is a baffle face (φ = 0, no coupling of its cells).
    pub fn is_blocked(&self, f: usize) -> bool {
        self.blocked[f]
    }

    /// Patch names: the six box faces (xmin … zmax), then the parts in order of appearance,
    /// then `baffles[i]`.
    pub fn patch_names(&self) -> &[String] {
        &self.patch_names
    }

    /// Index of the patch called `name`.
    pub fn patch_id(&self, name: &str) -> Option<usize> {
        self.patch_names.iter().position(|n| n == name)
    }

    /// Whether direction `axis` is empty (one cell, `empty` on both faces): no equation and
    /// no velocity component along it.
    pub fn is_empty_axis(&self, axis: usize) -> bool {
        self.empty_axis[axis]
    }

    /// Velocity components that are solved for (the non-empty directions).
    pub fn solved_components(&self) -> impl Iterator<Item = usize> + '_ {
        (0..3).filter(|a| !self.empty_axis[*a])
    }
}
