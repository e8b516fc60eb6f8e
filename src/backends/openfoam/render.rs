//! Rendering of an OpenFOAM case folder for `porousIcoFoam` from the `box` template family
//! (`openfoam_case_templates/box`, embedded at compile time; placeholders are documented in
//! `openfoam_case_templates/README.md`).
//!
//! [`FoamCase`] describes a structured box mesh (the project's [`CellLayout`]), the fluid, the
//! numerics of SPEC §2.3, the boundary condition of each box side, named parts of sides
//! ([`FoamPart`]), internal no-flow baffles ([`FoamBaffle`]) and the initial fields;
//! [`render_box_case`] writes the folder. Units are SI with the pressure in Pa; the rendered
//! files hold the kinematic pressure p/ρ_f that the solver uses.
//!
//! Parts and baffles are made after `blockMesh` by OpenFOAM's own mesh utilities, from the
//! dictionaries of [`mesh_edit_dicts`] (`system/topoSetDict`, `system/createPatchDict`,
//! `system/createBafflesDict`; run by `super::mesh_edit`): `topoSet` selects the faces by
//! boxes around the face centres that [`FoamCase::part_faces`] / [`FoamCase::baffle_faces`]
//! compute here, `createPatch` moves the faces of each part into a patch of its own, and
//! `createBaffles` turns the faces of each baffle into two wall patches
//! `<name>_master` / `<name>_slave` (U = 0, ∂p/∂n = 0: no flow, SPEC §2.6). Neither changes
//! the cell order. The boundary entries of those patches are in the `@@<F>_EXTRA_PATCHES@@`
//! placeholders of the `0/` files.
//!
//! To add an option: add the placeholder to the template files, a field here, and its value
//! in [`box_values`]; the renderer rejects any placeholder left unreplaced.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use thiserror::Error;

use crate::backends::CellLayout;
use crate::case::fluid::{
    self, ArtificialViscosityKind, CfdSection, FluidSection, MeshSection, Preconditioner, Solvers,
    GEOMETRY_TOLERANCE,
};
pub use crate::case::fluid::{ArtificialViscosityScale, Convection, DragTreatment};

/// The `box` template: (path inside the case, text).
pub const BOX_TEMPLATE: &[(&str, &str)] = &[
    (
        "0/U",
        include_str!("../../../openfoam_case_templates/box/0/U"),
    ),
    (
        "0/p",
        include_str!("../../../openfoam_case_templates/box/0/p"),
    ),
    (
        "0/n",
        include_str!("../../../openfoam_case_templates/box/0/n"),
    ),
    (
        "0/nOld",
        include_str!("../../../openfoam_case_templates/box/0/nOld"),
    ),
    (
        "0/Ksl",
        include_str!("../../../openfoam_case_templates/box/0/Ksl"),
    ),
    (
        "0/Up",
        include_str!("../../../openfoam_case_templates/box/0/Up"),
    ),
    (
        "constant/transportProperties",
        include_str!("../../../openfoam_case_templates/box/constant/transportProperties"),
    ),
    (
        "system/blockMeshDict",
        include_str!("../../../openfoam_case_templates/box/system/blockMeshDict"),
    ),
    (
        "system/controlDict",
        include_str!("../../../openfoam_case_templates/box/system/controlDict"),
    ),
    (
        "system/fvSchemes",
        include_str!("../../../openfoam_case_templates/box/system/fvSchemes"),
    ),
    (
        "system/fvSolution",
        include_str!("../../../openfoam_case_templates/box/system/fvSolution"),
    ),
];

/// Names of the six box sides, in the order of [`FoamCase::patches`].
pub const SIDES: [&str; 6] = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];

/// A case that cannot be rendered.
#[derive(Debug, Error)]
pub enum RenderError {
    #[error("invalid OpenFOAM case: {0}")]
    Invalid(String),
    #[error("placeholder @@{name}@@ left unreplaced in {file}")]
    Unreplaced { file: String, name: String },
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Artificial viscosity of the momentum equation (SPEC §1.8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArtificialViscosity {
    None,
    /// Extra implicit Laplacian (Eq. 6.37 \[R\]).
    ImplicitLaplacian {
        c: f64,
        scale: ArtificialViscosityScale,
    },
    /// Explicit Stone–Norman tensor −∇·Q_art, Q_art = l²(∇·U)[∇U − (∇·U)I/3] where ∇·U < 0,
    /// from the start-of-step velocity (Eq. 6.36 \[R\]); `l_squared` in m².
    Explicit {
        l_squared: f64,
    },
}

/// Numerics of the porous PISO step (SPEC §2.2, §2.3).
#[derive(Debug, Clone, PartialEq)]
pub struct FoamNumerics {
    /// PISO correctors (2).
    pub n_correctors: usize,
    pub momentum_predictor: bool,
    pub convection: Convection,
    pub drag_treatment: DragTreatment,
    /// Rhie–Chow-type `ddtCorr(n, U, phi)` on the predicted flux.
    pub ddt_corr: bool,
    pub artificial_viscosity: ArtificialViscosity,
    /// Linear solvers of p (PCG) and U (PBiCGStab).
    pub solvers: Solvers,
}

impl Default for FoamNumerics {
    fn default() -> Self {
        FoamNumerics {
            n_correctors: 2,
            momentum_predictor: true,
            convection: Convection::Upwind,
            drag_treatment: DragTreatment::Implicit,
            ddt_corr: false,
            artificial_viscosity: ArtificialViscosity::None,
            solvers: Solvers::default(),
        }
    }
}

/// Velocity condition of a box side (SPEC §2.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocityBc {
    /// No normal direction (the side of a 1D/2D case with one cell across it).
    Empty,
    /// U = 0.
    Wall,
    /// Prescribed interstitial velocity U_b [m/s]; flux n_P U_b·S (n zero-gradient).
    FixedValue(Vector3<f64>),
    /// Prescribed superficial velocity u* [m/s]; flux u*·S (n = 1 on the side, so U_b = u*;
    /// exact when the adjacent cell is particle-free, as in every case of SPEC §4).
    SuperficialInlet(Vector3<f64>),
    /// ∂U/∂n = 0.
    ZeroGradient,
    /// No normal velocity (no flux), tangential components zero gradient (OpenFOAM `slip`).
    Slip,
}

/// Pressure condition of a box side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PressureBc {
    /// Must go with [`VelocityBc::Empty`].
    Empty,
    ZeroGradient,
    /// Excess pressure [Pa].
    FixedValue(f64),
}

/// Boundary conditions of one box side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoamPatch {
    pub u: VelocityBc,
    pub p: PressureBc,
}

impl FoamPatch {
    /// Impermeable wall: U = 0, ∂p/∂n = 0.
    pub const WALL: FoamPatch = FoamPatch {
        u: VelocityBc::Wall,
        p: PressureBc::ZeroGradient,
    };
    /// Side of a reduced-dimension case.
    pub const EMPTY: FoamPatch = FoamPatch {
        u: VelocityBc::Empty,
        p: PressureBc::Empty,
    };
}

/// A named part of a box side with conditions of its own (the sheet pile's ground surfaces
/// kb and hl, SPEC §4.4): the faces of `side` whose centres lie in [`from`, `to`] (inclusive,
/// with the case tolerance `GEOMETRY_TOLERANCE` of a cell size). Where the boxes of parts
/// of one side overlap, the later part wins; faces in no part keep the side's conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamPart {
    /// Patch name; unique, not a side name and not `<baffle>_master/_slave`.
    pub name: String,
    /// Index into [`SIDES`].
    pub side: usize,
    /// Lower corner of the selection box [m].
    pub from: Vector3<f64>,
    /// Upper corner of the selection box [m].
    pub to: Vector3<f64>,
    pub bc: FoamPatch,
}

/// An internal no-flow baffle: the internal faces normal to `axis` in the plane
/// `axis = position` whose centres lie in [`from`, `to`] (SPEC §2.6, §4.4 sheet pile). Both
/// sides become wall patches (`<name>_master` on the lower-coordinate side, `<name>_slave`)
/// with U = 0 and ∂p/∂n = 0, so no flux crosses. A face selected by several baffles belongs
/// to the first.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamBaffle {
    /// Base name of the two patches.
    pub name: String,
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Coordinate of the plane [m]; an interior cell-face plane.
    pub position: f64,
    pub from: Vector3<f64>,
    pub to: Vector3<f64>,
}

/// A cell field given as one value or per cell (cell order of [`CellLayout`]).
#[derive(Debug, Clone, PartialEq)]
pub enum CellValues<T> {
    Uniform(T),
    PerCell(Vec<T>),
}

/// Initial (time 0) fields.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamInitial {
    /// Interstitial velocity [m/s].
    pub velocity: CellValues<Vector3<f64>>,
    /// Excess pressure [Pa].
    pub pressure: CellValues<f64>,
    /// Porosity n [-].
    pub porosity: CellValues<f64>,
    /// Porosity at the start of the first step [-].
    pub porosity_old: CellValues<f64>,
    /// β/ρ_f [1/s].
    pub ksl: CellValues<f64>,
    /// Cell mean particle velocity [m/s].
    pub particle_velocity: CellValues<Vector3<f64>>,
}

impl Default for FoamInitial {
    /// Fluid at rest with p = 0, no particles.
    fn default() -> Self {
        FoamInitial {
            velocity: CellValues::Uniform(Vector3::zeros()),
            pressure: CellValues::Uniform(0.0),
            porosity: CellValues::Uniform(1.0),
            porosity_old: CellValues::Uniform(1.0),
            ksl: CellValues::Uniform(0.0),
            particle_velocity: CellValues::Uniform(Vector3::zeros()),
        }
    }
}

/// When time folders are written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WriteControl {
    /// Every N steps.
    TimeStep(u64),
    /// Every interval of simulated time [s].
    RunTime(f64),
}

/// Everything needed to render a `box` case.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamCase {
    pub layout: CellLayout,
    /// Fluid density ρ_f [kg/m³].
    pub density: f64,
    /// Dynamic viscosity μ [Pa·s].
    pub viscosity: f64,
    pub numerics: FoamNumerics,
    /// Time step [s] (the coupled mode takes it from each INPUT frame).
    pub dt: f64,
    /// End time [s] of a stand-alone run (ignored by the coupled mode).
    pub end_time: f64,
    pub write: WriteControl,
    /// Conditions of the sides in the order of [`SIDES`].
    pub patches: [FoamPatch; 6],
    /// Named parts of sides (made after blockMesh, see the module documentation).
    pub parts: Vec<FoamPart>,
    /// Internal no-flow baffles (made after blockMesh).
    pub baffles: Vec<FoamBaffle>,
    pub initial: FoamInitial,
    /// Print the solver's step log every N coupled steps.
    pub log_interval: u64,
    /// Coupled mode: how long the solver polls its input FIFO for the next frame before it
    /// blocks [s], 0 to 1 (`backends::placement`).
    pub spin_wait: f64,
    /// Velocity magnitude [m/s] above which the backend reports a diverged step.
    pub max_velocity: f64,
}

impl FoamCase {
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.layout.dims.iter().product()
    }

    /// Checks the case; every error names the offending item.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Invalid(m));
        for a in 0..3 {
            if self.layout.dims[a] < 1 {
                return bad(format!("mesh dims[{a}] = 0"));
            }
            if !(self.layout.spacing[a] > 0.0 && self.layout.spacing[a].is_finite()) {
                return bad(format!("mesh spacing[{a}] = {}", self.layout.spacing[a]));
            }
            if !self.layout.origin[a].is_finite() {
                return bad(format!("mesh origin[{a}] is not finite"));
            }
        }
        for (name, v) in [("density", self.density), ("viscosity", self.viscosity)] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(format!("fluid {name} = {v}, must be > 0"));
            }
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return bad(format!("dt = {}, must be > 0", self.dt));
        }
        if !(self.end_time >= 0.0 && self.end_time.is_finite()) {
            return bad(format!("end_time = {}, must be >= 0", self.end_time));
        }
        match self.write {
            WriteControl::TimeStep(0) => return bad("write interval of 0 steps".into()),
            WriteControl::RunTime(t) if !(t > 0.0 && t.is_finite()) => {
                return bad(format!("write interval {t} s, must be > 0"))
            }
            _ => {}
        }
        if !(1..=20).contains(&self.numerics.n_correctors) {
            return bad(format!(
                "n_correctors = {}, allowed 1..=20",
                self.numerics.n_correctors
            ));
        }
        match self.numerics.artificial_viscosity {
            ArtificialViscosity::ImplicitLaplacian { c, .. } if !(c >= 0.0 && c.is_finite()) => {
                return bad(format!("artificial viscosity c = {c}, must be >= 0"));
            }
            ArtificialViscosity::Explicit { l_squared }
                if !(l_squared >= 0.0 && l_squared.is_finite()) =>
            {
                return bad(format!(
                    "explicit artificial viscosity l² = {l_squared}, must be >= 0"
                ));
            }
            _ => {}
        }
        if !(self.max_velocity > 0.0) {
            return bad(format!("max_velocity = {}, must be > 0", self.max_velocity));
        }
        for (name, c) in [
            ("p", &self.numerics.solvers.p),
            ("U", &self.numerics.solvers.u),
        ] {
            if !(0.0..1.0).contains(&c.tolerance)
                || !(0.0..1.0).contains(&c.rel_tol)
                || c.max_iterations < 1
            {
                return bad(format!(
                    "{name} solver: tolerance and rel_tol in [0, 1), max_iterations >= 1"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.spin_wait) {
            return bad(format!(
                "spin_wait = {}, must be in [0, 1] s",
                self.spin_wait
            ));
        }
        if self.log_interval == 0 {
            return bad("log_interval = 0, must be >= 1".into());
        }
        for (side, patch) in SIDES.iter().zip(&self.patches) {
            let axis = side_axis(side);
            let empty_u = patch.u == VelocityBc::Empty;
            let empty_p = patch.p == PressureBc::Empty;
            if empty_u != empty_p {
                return bad(format!("{side}: U and p must both be empty or both not"));
            }
            if empty_u && self.layout.dims[axis] != 1 {
                return bad(format!(
                    "{side}: empty side needs one cell along that axis, the mesh has {}",
                    self.layout.dims[axis]
                ));
            }
            let vals: Vec<f64> = match patch.u {
                VelocityBc::FixedValue(v) | VelocityBc::SuperficialInlet(v) => {
                    v.iter().copied().collect()
                }
                _ => vec![],
            };
            let p = match patch.p {
                PressureBc::FixedValue(p) => vec![p],
                _ => vec![],
            };
            if vals.iter().chain(&p).any(|v| !v.is_finite()) {
                return bad(format!("{side}: non-finite boundary value"));
            }
        }
        for a in 0..3 {
            let lo = self.patches[2 * a].u == VelocityBc::Empty;
            let hi = self.patches[2 * a + 1].u == VelocityBc::Empty;
            if lo != hi {
                return bad(format!(
                    "{} and {} must both be empty or both not",
                    SIDES[2 * a],
                    SIDES[2 * a + 1]
                ));
            }
        }
        self.validate_parts_and_baffles()?;
        let n = self.n_cells();
        let init = &self.initial;
        check_len("velocity", &init.velocity, n)?;
        check_len("pressure", &init.pressure, n)?;
        check_len("porosity", &init.porosity, n)?;
        check_len("porosity_old", &init.porosity_old, n)?;
        check_len("ksl", &init.ksl, n)?;
        check_len("particle_velocity", &init.particle_velocity, n)?;
        for (name, f) in [
            ("porosity", &init.porosity),
            ("porosity_old", &init.porosity_old),
        ] {
            if values(f).any(|&v| !(v > 0.0 && v <= 1.0)) {
                return bad(format!("initial {name} outside (0, 1]"));
            }
        }
        if values(&init.ksl).any(|&v| !(v >= 0.0 && v.is_finite())) {
            return bad("initial ksl must be finite and >= 0".into());
        }
        if values(&init.pressure).any(|v| !v.is_finite()) {
            return bad("initial pressure must be finite".into());
        }
        for (name, f) in [
            ("velocity", &init.velocity),
            ("particle_velocity", &init.particle_velocity),
        ] {
            if values(f).any(|v| !v.iter().all(|c| c.is_finite())) {
                return bad(format!("initial {name} must be finite"));
            }
        }
        Ok(())
    }
}

impl FoamCase {
    fn validate_parts_and_baffles(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Invalid(m));
        let mut names: Vec<String> = SIDES.iter().map(|s| s.to_string()).collect();
        for b in &self.baffles {
            if !is_foam_name(&b.name) {
                return bad(format!(
                    "baffle name `{}`: use letters, digits, `_`, `-`, `.`, starting with a letter",
                    b.name
                ));
            }
            for n in [baffle_patch(&b.name, 0), baffle_patch(&b.name, 1)] {
                if names.contains(&n) {
                    return bad(format!(
                        "baffle `{}`: patch name `{n}` is used twice",
                        b.name
                    ));
                }
                names.push(n);
            }
        }
        for part in &self.parts {
            if !is_foam_name(&part.name) {
                return bad(format!(
                    "part name `{}`: use letters, digits, `_`, `-`, `.`, starting with a letter",
                    part.name
                ));
            }
            if names.contains(&part.name) {
                return bad(format!("part name `{}` is used twice", part.name));
            }
            names.push(part.name.clone());
            if part.side >= 6 {
                return bad(format!(
                    "part `{}`: side {} is not 0..6",
                    part.name, part.side
                ));
            }
            if self.patches[part.side].u == VelocityBc::Empty {
                return bad(format!(
                    "part `{}`: side {} is empty",
                    part.name, SIDES[part.side]
                ));
            }
            if part.bc.u == VelocityBc::Empty || part.bc.p == PressureBc::Empty {
                return bad(format!("part `{}` cannot be empty", part.name));
            }
            let vals = [part.from, part.to];
            if vals.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
                return bad(format!("part `{}`: non-finite box", part.name));
            }
            if let PressureBc::FixedValue(p) = part.bc.p {
                if !p.is_finite() {
                    return bad(format!("part `{}`: non-finite pressure", part.name));
                }
            }
        }
        for (k, b) in self.baffles.iter().enumerate() {
            if b.axis > 2 {
                return bad(format!("baffle `{}`: axis {} is not 0..3", b.name, b.axis));
            }
            let a = b.axis;
            let h = self.layout.spacing[a];
            let s = (b.position - self.layout.origin[a]) / h;
            let m = s.round();
            if !((s - m).abs() <= GEOMETRY_TOLERANCE
                && m >= 1.0
                && m <= (self.layout.dims[a] as f64) - 1.0)
            {
                return bad(format!(
                    "baffle `{}`: position {} is not an interior cell-face plane",
                    b.name, b.position
                ));
            }
            if self.baffle_faces()[k] == 0 {
                return bad(format!(
                    "baffle `{}` selects no internal face (faces of earlier baffles excluded)",
                    b.name
                ));
            }
        }
        Ok(())
    }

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
    fn face_block(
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
    fn block_box(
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

    fn side_plane(&self, side: usize) -> f64 {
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

/// Patch names of the two sides of baffle `name` (0: lower-coordinate side, createBaffles'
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

/// A patch name OpenFOAM reads as a plain word.
fn is_foam_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

impl FoamCase {
    /// The OpenFOAM case of the fluid sections of a case file (`[fluid]`, `[mesh]`, `[cfd]`,
    /// validated by `crate::case`), starting from `initial`. Sides without a table are walls;
    /// `parts` become patches of their own, `cfd.baffles[k]` the wall pair `baffle<k>_master`
    /// / `baffle<k>_slave`.
    pub fn from_sections(
        fluid: &FluidSection,
        mesh: &MeshSection,
        cfd: &CfdSection,
        dt: f64,
        end_time: f64,
        write: WriteControl,
        initial: FoamInitial,
    ) -> Result<FoamCase, RenderError> {
        if mesh.origin.len() != 3 || mesh.cells.len() != 3 || mesh.lengths.len() != 3 {
            return Err(RenderError::Invalid(
                "mesh.origin, mesh.cells and mesh.lengths need 3 entries".into(),
            ));
        }
        let artificial_viscosity = match cfd.artificial_viscosity.kind {
            ArtificialViscosityKind::None => ArtificialViscosity::None,
            ArtificialViscosityKind::ImplicitLaplacian => ArtificialViscosity::ImplicitLaplacian {
                c: cfd.artificial_viscosity.c,
                scale: cfd.artificial_viscosity.scale,
            },
            ArtificialViscosityKind::Explicit => ArtificialViscosity::Explicit {
                l_squared: cfd.artificial_viscosity.l_squared(),
            },
        };
        let vec3 = |v: &[f64]| Vector3::new(v[0], v[1], v[2]);
        let u_bc = |u: &fluid::VelocityBc| match u {
            fluid::VelocityBc::FixedValue { value } if value.iter().all(|v| *v == 0.0) => {
                VelocityBc::Wall
            }
            fluid::VelocityBc::FixedValue { value } => VelocityBc::FixedValue(vec3(value)),
            fluid::VelocityBc::SuperficialInlet { value } => {
                VelocityBc::SuperficialInlet(vec3(value))
            }
            fluid::VelocityBc::ZeroGradient => VelocityBc::ZeroGradient,
            fluid::VelocityBc::Slip => VelocityBc::Slip,
            fluid::VelocityBc::Empty => VelocityBc::Empty,
        };
        let p_bc = |p: &fluid::PressureBc| match p {
            fluid::PressureBc::FixedValue { value } => PressureBc::FixedValue(*value),
            fluid::PressureBc::ZeroGradient => PressureBc::ZeroGradient,
            fluid::PressureBc::Empty => PressureBc::Empty,
        };
        let box3 = |v: &[f64]| {
            if v.len() == 3 {
                Ok(vec3(v))
            } else {
                Err(RenderError::Invalid(format!(
                    "a part or baffle box corner has {} entries, needs 3",
                    v.len()
                )))
            }
        };
        let mut patches = [FoamPatch::WALL; 6];
        let mut parts = Vec::new();
        for (side, patch) in patches.iter_mut().enumerate() {
            let Some(p) = cfd.patches.get(side) else {
                continue;
            };
            *patch = FoamPatch {
                u: u_bc(&p.u),
                p: p_bc(&p.p),
            };
            for part in &p.parts {
                parts.push(FoamPart {
                    name: part.name.clone(),
                    side,
                    from: box3(&part.from)?,
                    to: box3(&part.to)?,
                    bc: FoamPatch {
                        u: part.u.as_ref().map_or(patch.u, u_bc),
                        p: part.p.as_ref().map_or(patch.p, p_bc),
                    },
                });
            }
        }
        let baffles = cfd
            .baffles
            .iter()
            .enumerate()
            .map(|(k, b)| {
                Ok(FoamBaffle {
                    name: format!("baffle{k}"),
                    axis: b.axis.index(),
                    position: b.position,
                    from: box3(&b.from)?,
                    to: box3(&b.to)?,
                })
            })
            .collect::<Result<Vec<_>, RenderError>>()?;
        let dims = [mesh.cells[0], mesh.cells[1], mesh.cells[2]];
        let case = FoamCase {
            layout: CellLayout {
                origin: vec3(&mesh.origin),
                spacing: Vector3::new(
                    mesh.lengths[0] / dims[0].max(1) as f64,
                    mesh.lengths[1] / dims[1].max(1) as f64,
                    mesh.lengths[2] / dims[2].max(1) as f64,
                ),
                dims,
            },
            density: fluid.density,
            viscosity: fluid.viscosity,
            numerics: FoamNumerics {
                n_correctors: cfd.n_correctors,
                momentum_predictor: cfd.momentum_predictor,
                convection: cfd.convection,
                drag_treatment: cfd.drag_treatment,
                ddt_corr: cfd.rhie_chow,
                artificial_viscosity,
                solvers: cfd.solvers.clone(),
            },
            dt,
            end_time,
            write,
            patches,
            parts,
            baffles,
            initial,
            log_interval: 1,
            spin_wait: 0.0,
            max_velocity: cfd.max_velocity,
        };
        case.validate()?;
        Ok(case)
    }
}

fn side_axis(side: &str) -> usize {
    match side.as_bytes()[0] {
        b'x' => 0,
        b'y' => 1,
        _ => 2,
    }
}

fn values<T>(v: &CellValues<T>) -> Box<dyn Iterator<Item = &T> + '_> {
    match v {
        CellValues::Uniform(x) => Box::new(std::iter::once(x)),
        CellValues::PerCell(xs) => Box::new(xs.iter()),
    }
}

fn check_len<T>(name: &str, v: &CellValues<T>, n: usize) -> Result<(), RenderError> {
    match v {
        CellValues::PerCell(xs) if xs.len() != n => Err(RenderError::Invalid(format!(
            "initial {name} has {} values for {n} cells",
            xs.len()
        ))),
        _ => Ok(()),
    }
}

/// Scalar in OpenFOAM syntax (shortest exact round-trip form).
pub fn foam_scalar(v: f64) -> String {
    format!("{v:e}")
}

/// Vector in OpenFOAM syntax.
pub fn foam_vector(v: &Vector3<f64>) -> String {
    format!("({:e} {:e} {:e})", v.x, v.y, v.z)
}

/// `internalField` value of a scalar field.
pub fn scalar_field(v: &CellValues<f64>) -> String {
    match v {
        CellValues::Uniform(x) => format!("uniform {}", foam_scalar(*x)),
        CellValues::PerCell(xs) => {
            let mut s = format!("nonuniform List<scalar> {}\n(\n", xs.len());
            for x in xs {
                let _ = writeln!(s, "{x:e}");
            }
            s.push(')');
            s
        }
    }
}

/// `internalField` value of a vector field.
pub fn vector_field(v: &CellValues<Vector3<f64>>) -> String {
    match v {
        CellValues::Uniform(x) => format!("uniform {}", foam_vector(x)),
        CellValues::PerCell(xs) => {
            let mut s = format!("nonuniform List<vector> {}\n(\n", xs.len());
            for x in xs {
                s.push_str(&foam_vector(x));
                s.push('\n');
            }
            s.push(')');
            s
        }
    }
}

fn scale_values(v: &CellValues<f64>, k: f64) -> CellValues<f64> {
    match v {
        CellValues::Uniform(x) => CellValues::Uniform(x * k),
        CellValues::PerCell(xs) => CellValues::PerCell(xs.iter().map(|x| x * k).collect()),
    }
}

/// Boundary-condition bodies of one side for (U, p, n and nOld, Ksl and Up) and the
/// blockMesh patch type.
fn side_entries(patch: &FoamPatch, rho: f64) -> (&'static str, String, String, String, String) {
    const EMPTY: &str = "type empty;";
    const ZG: &str = "type zeroGradient;";
    let (kind, u, n) = match patch.u {
        VelocityBc::Empty => ("empty", EMPTY.to_string(), EMPTY.to_string()),
        VelocityBc::Wall => (
            "wall",
            "type fixedValue; value uniform (0 0 0);".to_string(),
            ZG.to_string(),
        ),
        VelocityBc::FixedValue(v) => (
            "patch",
            format!("type fixedValue; value uniform {};", foam_vector(&v)),
            ZG.to_string(),
        ),
        VelocityBc::SuperficialInlet(v) => (
            "patch",
            format!("type fixedValue; value uniform {};", foam_vector(&v)),
            "type fixedValue; value uniform 1;".to_string(),
        ),
        VelocityBc::ZeroGradient => ("patch", ZG.to_string(), ZG.to_string()),
        VelocityBc::Slip => ("patch", "type slip;".to_string(), ZG.to_string()),
    };
    let p = match patch.p {
        PressureBc::Empty => EMPTY.to_string(),
        PressureBc::ZeroGradient => ZG.to_string(),
        PressureBc::FixedValue(pa) => {
            format!("type fixedValue; value uniform {};", foam_scalar(pa / rho))
        }
    };
    let other = if kind == "empty" { EMPTY } else { ZG }.to_string();
    (kind, u, p, n, other)
}

/// Placeholder values of the `box` template for `case` (validated first).
pub fn box_values(case: &FoamCase) -> Result<BTreeMap<String, String>, RenderError> {
    case.validate()?;
    let mut v = BTreeMap::new();
    let mut set = |k: &str, s: String| {
        v.insert(k.to_string(), s);
    };
    let l = &case.layout;
    for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
        let lo = l.origin[a];
        let hi = lo + l.dims[a] as f64 * l.spacing[a];
        set(&format!("N{axis}"), l.dims[a].to_string());
        set(&format!("{axis}0"), foam_scalar(lo));
        set(&format!("{axis}1"), foam_scalar(hi));
    }
    set("DT", foam_scalar(case.dt));
    set("END_TIME", foam_scalar(case.end_time));
    let (wc, wi) = match case.write {
        WriteControl::TimeStep(n) => ("timeStep", n.to_string()),
        WriteControl::RunTime(t) => ("runTime", foam_scalar(t)),
    };
    set("WRITE_CONTROL", wc.into());
    set("WRITE_INTERVAL", wi);
    // The backend selects the FIFOs with -fifo <dir>; a stand-alone run stays file based.
    set("COUPLING_MODE", "none".into());
    set("COUPLING_INPUT", String::new());
    set("COUPLING_OUTPUT", String::new());
    set("COUPLING_LOG_INTERVAL", case.log_interval.to_string());
    set("COUPLING_SPIN_WAIT", format!("{:e}", case.spin_wait));
    let num = &case.numerics;
    set(
        "DIV_SCHEME",
        match num.convection {
            Convection::Upwind => "upwind",
            Convection::Linear => "linear",
        }
        .into(),
    );
    set(
        "MOMENTUM_PREDICTOR",
        if num.momentum_predictor { "yes" } else { "no" }.into(),
    );
    set("N_CORRECTORS", num.n_correctors.to_string());
    set("NU", foam_scalar(case.viscosity / case.density));
    set(
        "DRAG_TREATMENT",
        match num.drag_treatment {
            DragTreatment::Implicit => "implicit",
            DragTreatment::Explicit => "explicit",
        }
        .into(),
    );
    set("DDT_CORR", if num.ddt_corr { "yes" } else { "no" }.into());
    let (avt, avc, avs) = match num.artificial_viscosity {
        ArtificialViscosity::None => ("none", 0.0, "constant"),
        ArtificialViscosity::ImplicitLaplacian { c, scale } => (
            "implicitLaplacian",
            c,
            match scale {
                ArtificialViscosityScale::Constant => "constant",
                ArtificialViscosityScale::AbsDivU => "absDivU",
            },
        ),
        ArtificialViscosity::Explicit { l_squared } => ("explicit", l_squared, "constant"),
    };
    set("ART_VISC_TYPE", avt.into());
    set("ART_VISC_C", foam_scalar(avc));
    set("ART_VISC_SCALE", avs.into());
    for (key, c, incomplete) in [("P", &num.solvers.p, "DIC"), ("U", &num.solvers.u, "DILU")] {
        let pre = match c.preconditioner {
            Preconditioner::Incomplete => incomplete,
            Preconditioner::Jacobi => "diagonal",
            Preconditioner::None => "none",
        };
        set(&format!("{key}_PRECONDITIONER"), pre.into());
        set(&format!("{key}_TOLERANCE"), foam_scalar(c.tolerance));
        set(&format!("{key}_REL_TOL"), foam_scalar(c.rel_tol));
        set(&format!("{key}_MAX_ITER"), c.max_iterations.to_string());
    }
    let init = &case.initial;
    set("U_INTERNAL", vector_field(&init.velocity));
    set(
        "P_INTERNAL",
        scalar_field(&scale_values(&init.pressure, 1.0 / case.density)),
    );
    set("N_INTERNAL", scalar_field(&init.porosity));
    set("NOLD_INTERNAL", scalar_field(&init.porosity_old));
    set("KSL_INTERNAL", scalar_field(&init.ksl));
    set("UP_INTERNAL", vector_field(&init.particle_velocity));
    for (side, patch) in SIDES.iter().zip(&case.patches) {
        let s = side.to_uppercase();
        let (kind, u, p, n, other) = side_entries(patch, case.density);
        set(&format!("{s}_TYPE"), kind.into());
        set(&format!("U_{s}"), u);
        set(&format!("P_{s}"), p);
        set(&format!("N_{s}"), n.clone());
        set(&format!("NOLD_{s}"), n);
        set(&format!("KSL_{s}"), other.clone());
        set(&format!("UP_{s}"), other);
    }
    // Patches made after blockMesh: parts with faces, then both sides of each baffle.
    let mut extra: [String; 6] = Default::default();
    let mut add = |name: &str, patch: &FoamPatch| {
        let (_, u, p, n, other) = side_entries(patch, case.density);
        for (text, body) in extra.iter_mut().zip([&u, &p, &n, &n, &other, &other]) {
            let _ = write!(text, "\n    {name}\n    {{\n        {body}\n    }}");
        }
    };
    for (part, faces) in case.parts.iter().zip(case.part_faces()) {
        if faces > 0 {
            add(&part.name, &part.bc);
        }
    }
    for b in &case.baffles {
        add(&baffle_patch(&b.name, 0), &FoamPatch::WALL);
        add(&baffle_patch(&b.name, 1), &FoamPatch::WALL);
    }
    for (f, text) in ["U", "P", "N", "NOLD", "KSL", "UP"].iter().zip(extra) {
        set(&format!("{f}_EXTRA_PATCHES"), text);
    }
    Ok(v)
}

/// Header of a generated OpenFOAM dictionary.
fn dict_header(object: &str) -> String {
    let head = r#"/*--------------------------------*- C++ -*----------------------------------*\
  Generated by yadefoam (src/backends/openfoam/render.rs) for OpenFOAM v1912.
\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
"#;
    format!("{head}    object      {object};\n}}\n\n")
}

/// The dictionaries of the mesh edit after blockMesh, as (path in the case, text):
/// `system/topoSetDict` (a faceSet per part and per baffle, and a faceZone per baffle),
/// `system/createPatchDict` when a part has faces, `system/createBafflesDict` when there
/// are baffles. Empty when the case has neither.
pub fn mesh_edit_dicts(case: &FoamCase) -> Result<Vec<(String, String)>, RenderError> {
    case.validate()?;
    if !case.needs_mesh_edit() {
        return Ok(Vec::new());
    }
    let mut actions = String::new();
    let boxed = |(lo, hi): (Vector3<f64>, Vector3<f64>)| {
        format!("box {} {};", foam_vector(&lo), foam_vector(&hi))
    };
    let action = |out: &mut String, name: &str, kind: &str, act: &str, source: String| {
        let _ = write!(
            out,
            "    {{\n        name    {name};\n        type    {kind};\n        action  {act};\n        \
             {source}\n    }}\n"
        );
    };
    // Parts: the part's box minus the boxes of later parts of the same side.
    let part_faces = case.part_faces();
    let part_box = |q: usize| {
        let part = &case.parts[q];
        let a = part.side / 2;
        let tol = GEOMETRY_TOLERANCE * case.layout.spacing[a];
        let plane = case.side_plane(part.side);
        if plane < part.from[a] - tol || plane > part.to[a] + tol {
            return None;
        }
        case.face_block(a, &part.from, &part.to)
            .map(|block| case.block_box(a, plane, &block))
    };
    let mut patch_entries = String::new();
    for (q, part) in case.parts.iter().enumerate() {
        if part_faces[q] == 0 {
            continue;
        }
        let Some(b) = part_box(q) else { continue };
        action(
            &mut actions,
            &part.name,
            "faceSet",
            "new",
            format!("source  boxToFace;\n        {}", boxed(b)),
        );
        for r in (q + 1)..case.parts.len() {
            if case.parts[r].side != part.side {
                continue;
            }
            if let Some(b) = part_box(r) {
                action(
                    &mut actions,
                    &part.name,
                    "faceSet",
                    "subtract",
                    format!("source  boxToFace;\n        {}", boxed(b)),
                );
            }
        }
        let (kind, ..) = side_entries(&part.bc, case.density);
        let _ = write!(
            patch_entries,
            "    {{\n        name {};\n        patchInfo {{ type {kind}; }}\n        \
             constructFrom set;\n        set {};\n    }}\n",
            part.name, part.name
        );
    }
    // Baffles: the baffle's box minus the boxes of earlier baffles, as a faceZone.
    let baffle_box = |k: usize| {
        let b = &case.baffles[k];
        case.face_block(b.axis, &b.from, &b.to)
            .map(|block| case.block_box(b.axis, b.position, &block))
    };
    let mut baffle_entries = String::new();
    for (k, b) in case.baffles.iter().enumerate() {
        let set = format!("{}Faces", b.name);
        if let Some(bx) = baffle_box(k) {
            action(
                &mut actions,
                &set,
                "faceSet",
                "new",
                format!("source  boxToFace;\n        {}", boxed(bx)),
            );
        }
        for r in 0..k {
            if let Some(bx) = baffle_box(r) {
                action(
                    &mut actions,
                    &set,
                    "faceSet",
                    "subtract",
                    format!("source  boxToFace;\n        {}", boxed(bx)),
                );
            }
        }
        action(
            &mut actions,
            &b.name,
            "faceZoneSet",
            "new",
            format!("source  setToFaceZone;\n        faceSet {set};"),
        );
        let _ = write!(
            baffle_entries,
            "    {name}\n    {{\n        type        faceZone;\n        zoneName    {name};\n        \
             patchPairs {{ type wall; }}\n    }}\n",
            name = b.name
        );
    }
    let mut out = vec![(
        "system/topoSetDict".to_string(),
        format!(
            "{}// Face selections of the parts and baffles (boxes a quarter cell around the\n\
             // selected face centres).\nactions\n(\n{actions});\n",
            dict_header("topoSetDict")
        ),
    )];
    if !patch_entries.is_empty() {
        out.push((
            "system/createPatchDict".to_string(),
            format!(
                "{}// Each part's faces become a patch of its own; a side left without faces is\n\
                 // removed.\npointSync false;\n\npatches\n(\n{patch_entries});\n",
                dict_header("createPatchDict")
            ),
        ));
    }
    if !baffle_entries.is_empty() {
        out.push((
            "system/createBafflesDict".to_string(),
            format!(
                "{}// Internal no-flow baffles: both sides become wall patches <name>_master and\n\
                 // <name>_slave; the fields are rendered afterwards (0/).\n\
                 internalFacesOnly true;\nnoFields true;\n\nbaffles\n{{\n{baffle_entries}}}\n",
                dict_header("createBafflesDict")
            ),
        ));
    }
    Ok(out)
}

/// Writes `files` (path, text) below `dest`, replacing every `@@NAME@@` from `values`.
/// A placeholder without a value is an error (nothing is half-rendered silently).
pub fn render_template(
    files: &[(&str, &str)],
    values: &BTreeMap<String, String>,
    dest: &Path,
) -> Result<(), RenderError> {
    for (rel, text) in files {
        let mut out = String::with_capacity(text.len());
        let mut rest = *text;
        while let Some(start) = rest.find("@@") {
            out.push_str(&rest[..start]);
            let after = &rest[start + 2..];
            let end = after.find("@@").ok_or_else(|| RenderError::Unreplaced {
                file: rel.to_string(),
                name: after.chars().take(20).collect(),
            })?;
            let name = &after[..end];
            let value = values.get(name).ok_or_else(|| RenderError::Unreplaced {
                file: rel.to_string(),
                name: name.to_string(),
            })?;
            out.push_str(value);
            rest = &after[end + 2..];
        }
        out.push_str(rest);
        let path = dest.join(rel);
        let io = |source| RenderError::Io {
            path: path.clone(),
            source,
        };
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        std::fs::write(&path, out).map_err(io)?;
    }
    Ok(())
}

/// Renders `case` from the `box` template into `dest` (created if needed).
pub fn render_box_case(case: &FoamCase, dest: &Path) -> Result<(), RenderError> {
    let values = box_values(case)?;
    render_template(BOX_TEMPLATE, &values, dest)
}

/// Renders only the `0/` files of `case` into `dest` (after a mesh edit, which rewrites
/// them with default conditions on the patches it adds).
pub fn render_box_fields(case: &FoamCase, dest: &Path) -> Result<(), RenderError> {
    let values = box_values(case)?;
    let fields: Vec<(&str, &str)> = BOX_TEMPLATE
        .iter()
        .copied()
        .filter(|(path, _)| path.starts_with("0/"))
        .collect();
    render_template(&fields, &values, dest)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1D column of SPEC §4.3 as a box case.
    fn column() -> FoamCase {
        let mut patches = [FoamPatch::EMPTY; 6];
        patches[4] = FoamPatch {
            u: VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, 0.005)),
            p: PressureBc::ZeroGradient,
        };
        patches[5] = FoamPatch {
            u: VelocityBc::ZeroGradient,
            p: PressureBc::FixedValue(0.0),
        };
        FoamCase {
            layout: CellLayout {
                origin: Vector3::new(0.0, 0.0, -0.002),
                spacing: Vector3::new(0.001, 0.001, 0.002),
                dims: [1, 1, 52],
            },
            density: 1000.0,
            viscosity: 0.984e-3,
            numerics: FoamNumerics::default(),
            dt: 1e-5,
            end_time: 0.01,
            write: WriteControl::RunTime(0.005),
            patches,
            parts: vec![],
            baffles: vec![],
            initial: FoamInitial::default(),
            log_interval: 1,
            spin_wait: 0.0,
            max_velocity: 1e3,
        }
    }

    #[test]
    fn every_template_placeholder_gets_a_value() {
        let values = box_values(&column()).unwrap();
        for (file, text) in BOX_TEMPLATE {
            let mut rest = *text;
            while let Some(s) = rest.find("@@") {
                let after = &rest[s + 2..];
                let e = after.find("@@").unwrap();
                assert!(values.contains_key(&after[..e]), "{file}: {}", &after[..e]);
                rest = &after[e + 2..];
            }
        }
    }

    #[test]
    fn renders_column_conditions() {
        let dir = tempfile::tempdir().unwrap();
        let mut case = column();
        case.initial.pressure = CellValues::PerCell((0..52).map(|k| 10.0 * k as f64).collect());
        render_box_case(&case, dir.path()).unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
        let bm = read("system/blockMeshDict");
        assert!(bm.contains("(1 1 52)"), "{bm}");
        assert!(bm.contains("(0e0 0e0 -2e-3)"), "{bm}");
        // Upper corner origin + dims·spacing (−0.002 + 52·0.002 up to round-off).
        let z1: f64 = bm
            .split("(1e-3 1e-3 ")
            .nth(2)
            .and_then(|r| r.split(')').next())
            .and_then(|t| t.parse().ok())
            .expect("upper corner vertex");
        assert!((z1 - 0.102).abs() < 1e-15, "{z1}");
        assert!(!bm.contains("@@"));
        let n = read("0/n");
        // Superficial inlet: n = 1 on zmin so that the flux is u*·S.
        let zmin = &n[n.find("zmin").unwrap()..];
        assert!(zmin.starts_with("zmin\n    {\n        type fixedValue; value uniform 1;"));
        let p = read("0/p");
        // Pressure is rendered kinematic: 10 Pa / 1000 kg/m³.
        assert!(
            p.contains("nonuniform List<scalar> 52\n(\n0e0\n1e-2\n"),
            "{p}"
        );
        let tp = read("constant/transportProperties");
        assert!(tp.contains("nu              9.84e-7;"), "{tp}");
        assert!(read("system/fvSchemes").contains("Gauss upwind"));
    }

    #[test]
    fn invalid_cases_are_rejected() {
        let mut c = column();
        c.patches[0] = FoamPatch::WALL; // xmin wall, xmax empty
        assert!(matches!(c.validate(), Err(RenderError::Invalid(m)) if m.contains("xmin")));
        let mut c = column();
        c.layout.dims = [2, 1, 52]; // empty sides need one cell across
        assert!(c.validate().is_err());
        let mut c = column();
        c.initial.porosity = CellValues::PerCell(vec![0.5; 51]);
        assert!(matches!(c.validate(), Err(RenderError::Invalid(m)) if m.contains("51")));
        let mut c = column();
        c.initial.porosity = CellValues::Uniform(0.0);
        assert!(c.validate().is_err());
        let mut c = column();
        c.dt = 0.0;
        assert!(c.validate().is_err());
        let mut c = column();
        c.patches[5].p = PressureBc::Empty;
        assert!(c.validate().is_err());
    }

    #[test]
    fn missing_placeholder_value_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let e = render_template(&[("a", "x @@NOPE@@ y")], &BTreeMap::new(), dir.path());
        assert!(matches!(e, Err(RenderError::Unreplaced { name, .. }) if name == "NOPE"));
    }
}

#[cfg(test)]
mod section_tests {
    use super::*;

    fn sections(toml_text: &str) -> (FluidSection, MeshSection, CfdSection) {
        #[derive(serde::Deserialize)]
        struct Doc {
            fluid: FluidSection,
            mesh: MeshSection,
            cfd: CfdSection,
        }
        let d: Doc = toml::from_str(toml_text).unwrap();
        (d.fluid, d.mesh, d.cfd)
    }

    const COLUMN: &str = r#"
        [fluid]
        density = 1000.0
        viscosity = 0.984e-3
        [mesh]
        origin = [0.0, 0.0, -0.002]
        cells = [1, 1, 52]
        lengths = [0.001, 0.001, 0.104]
        [cfd]
        rhie_chow = true
        convection = "linear"
        [cfd.solvers.p]
        tolerance = 1e-9
        preconditioner = "jacobi"
        [cfd.patches.xmin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.xmax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.zmin]
        u = { type = "superficial_inlet", value = [0.0, 0.0, 0.005] }
        [cfd.patches.zmax]
        u = { type = "zero_gradient" }
        p = { type = "fixed_value", value = 0.0 }
    "#;

    #[test]
    fn column_sections_map_to_a_foam_case() {
        let (f, m, c) = sections(COLUMN);
        let case = FoamCase::from_sections(
            &f,
            &m,
            &c,
            1e-5,
            0.1,
            WriteControl::RunTime(0.01),
            FoamInitial::default(),
        )
        .unwrap();
        assert_eq!(case.layout.dims, [1, 1, 52]);
        assert!((case.layout.spacing.z - 0.002).abs() < 1e-15);
        assert_eq!(case.patches[0], FoamPatch::EMPTY);
        assert_eq!(
            case.patches[4].u,
            VelocityBc::SuperficialInlet(Vector3::new(0.0, 0.0, 0.005))
        );
        assert_eq!(case.patches[4].p, PressureBc::ZeroGradient);
        assert_eq!(case.patches[5].p, PressureBc::FixedValue(0.0));
        assert!(case.numerics.ddt_corr);
        let v = box_values(&case).unwrap();
        assert_eq!(v["DIV_SCHEME"], "linear");
        assert_eq!(v["DDT_CORR"], "yes");
        assert_eq!(v["P_PRECONDITIONER"], "diagonal");
        assert_eq!(v["P_TOLERANCE"], "1e-9");
        assert_eq!(v["U_PRECONDITIONER"], "DILU");
    }

    #[test]
    fn unlisted_sides_are_walls_and_explicit_viscosity_maps() {
        let (f, m, mut c) = sections(COLUMN);
        c.patches.ymax = None;
        c.patches.ymin = None;
        let build = |c: &CfdSection| {
            FoamCase::from_sections(
                &f,
                &m,
                c,
                1e-5,
                0.1,
                WriteControl::TimeStep(10),
                FoamInitial::default(),
            )
        };
        // A wall needs no minimum cell count across it.
        let case = build(&c).unwrap();
        assert_eq!(case.patches[2], FoamPatch::WALL);
        assert!(!case.needs_mesh_edit());
        // Explicit Stone–Norman form: l2 = 0.0022 read as a length gives l² = 4.84e-6 m².
        c.artificial_viscosity.kind = ArtificialViscosityKind::Explicit;
        let case = build(&c).unwrap();
        let ArtificialViscosity::Explicit { l_squared } = case.numerics.artificial_viscosity else {
            panic!("{:?}", case.numerics.artificial_viscosity);
        };
        assert!((l_squared - 0.0022f64 * 0.0022).abs() < 1e-20);
        let v = box_values(&case).unwrap();
        assert_eq!(v["ART_VISC_TYPE"], "explicit");
        assert_eq!(v["ART_VISC_C"], foam_scalar(l_squared));
        c.artificial_viscosity.l2_meaning = fluid::L2Meaning::LengthSquared;
        let case = build(&c).unwrap();
        assert_eq!(
            case.numerics.artificial_viscosity,
            ArtificialViscosity::Explicit { l_squared: 0.0022 }
        );
    }

    /// The sheet pile of SPEC §4.4 (tests/cfd_sheet_pile.rs): zmax split into kb and hl,
    /// the pile on the x = 30 mm faces of the top three rows.
    const SHEET_PILE: &str = r#"
        [fluid]
        density = 1000.0
        viscosity = 1.004e-3
        [mesh]
        cells = [12, 1, 6]
        lengths = [0.060, 0.001, 0.028]
        [cfd.patches.ymin]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.ymax]
        u = { type = "empty" }
        p = { type = "empty" }
        [cfd.patches.zmax]
        u = { type = "zero_gradient" }
        p = { type = "fixed_value", value = 0.0 }
        [[cfd.patches.zmax.parts]]
        name = "kb"
        from = [0.0, 0.0, 0.028]
        to = [0.030, 0.001, 0.028]
        p = { type = "fixed_value", value = 200.0 }
        [[cfd.patches.zmax.parts]]
        name = "hl"
        from = [0.030, 0.0, 0.028]
        to = [0.060, 0.001, 0.028]
        [[cfd.baffles]]
        axis = "x"
        position = 0.030
        from = [0.0, 0.0, 0.014]
        to = [0.060, 0.001, 0.028]
    "#;

    fn build(c: &CfdSection) -> Result<FoamCase, RenderError> {
        let (f, m, _) = sections(SHEET_PILE);
        FoamCase::from_sections(
            &f,
            &m,
            c,
            1e-4,
            1.0,
            WriteControl::TimeStep(100),
            FoamInitial::default(),
        )
    }

    #[test]
    fn sheet_pile_parts_and_baffle_are_selected_like_the_native_solver() {
        let (_, _, c) = sections(SHEET_PILE);
        let case = build(&c).unwrap();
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
        let case = build(&c).unwrap();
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
        let case = build(&c).unwrap();
        assert_eq!(case.part_faces(), vec![3, 6, 3]);
        // kb's set is kb's box minus kb_right's.
        assert!(mesh_edit_dicts(&case).unwrap()[0]
            .1
            .contains("action  subtract;"));
    }

    #[test]
    fn bad_parts_and_baffles_are_named() {
        let (_, _, mut c) = sections(SHEET_PILE);
        c.patches.zmax.as_mut().unwrap().parts[0].name = "k b".into();
        assert!(matches!(build(&c), Err(RenderError::Invalid(m)) if m.contains("k b")));
        let (_, _, mut c) = sections(SHEET_PILE);
        c.patches.zmax.as_mut().unwrap().parts[0].name = "baffle0_slave".into();
        assert!(matches!(build(&c), Err(RenderError::Invalid(m)) if m.contains("twice")));
        let (_, _, mut c) = sections(SHEET_PILE);
        c.baffles.push(c.baffles[0].clone());
        // The second baffle's faces all belong to the first.
        assert!(
            matches!(build(&c), Err(RenderError::Invalid(m)) if m.contains("baffle1") && m.contains("no internal face"))
        );
        let (_, _, mut c) = sections(SHEET_PILE);
        c.baffles[0].position = 0.031;
        assert!(matches!(build(&c), Err(RenderError::Invalid(m)) if m.contains("interior")));
    }
}
