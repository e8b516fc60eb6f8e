//! Case-file sections of the fluid side: `[fluid]` (material), `[mesh]` (structured
//! Cartesian box) and `[cfd]` (numerics, boundary conditions, baffles) of the native porous
//! PISO solver (SPEC §1.3, §2).
//!
//! This module owns only the schema, its defaults and its validation; [`crate::cfd`] turns a
//! validated case into a solver. To add an option: add the field with a doc comment (meaning
//! and unit) and a `#[serde(default)]`, extend the `validate` of its section so that a bad
//! value yields a [`CaseError`] naming the key path, then read it in `crate::cfd`.
//!
//! ```toml
//! [fluid]
//! density = 1000.0
//! viscosity = 0.984e-3
//! [mesh]
//! origin = [0.0, 0.0, -0.002]
//! cells = [1, 1, 52]
//! lengths = [0.001, 0.001, 0.104]
//! [cfd.patches.xmin]
//! u = { type = "empty" }
//! p = { type = "empty" }
//! # ... xmax, ymin, ymax likewise
//! [cfd.patches.zmin]
//! u = { type = "superficial_inlet", value = [0.0, 0.0, 0.005] }
//! [cfd.patches.zmax]
//! u = { type = "zero_gradient" }
//! p = { type = "fixed_value", value = 0.0 }
//! ```

// Numerical kernels loop over several parallel per-cell / per-face arrays by index.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

use super::faces::FaceGrid;
pub use crate::box_face::BoxFace;
use crate::error::check;
use crate::error::CaseError;

/// `[fluid]`: the pore fluid (SPEC §1.3). Both keys are required: the cases use different
/// waters (SPEC §6 item 27).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSection {
    /// Fluid density ρ_f in kg/m³, > 0.
    pub density: f64,
    /// Dynamic viscosity μ in Pa·s, > 0.
    pub viscosity: f64,
}

impl FluidSection {
    /// Kinematic viscosity ν = μ/ρ_f in m²/s.
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity / self.density
    }

    /// Check `fluid.density` and `fluid.viscosity`.
    pub fn validate(&self) -> Result<(), CaseError> {
        check::positive("fluid.density", self.density)?;
        check::positive("fluid.viscosity", self.viscosity)
    }
}

/// `[mesh]`: a structured Cartesian box of `cells[0] × cells[1] × cells[2]` uniform cells.
/// Cell index = i + nx·(j + ny·k), i along x fastest; z is up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSection {
    /// Lower corner of the box in m.
    #[serde(default = "default_origin")]
    pub origin: Vec<f64>,
    /// Number of cells along x, y, z; each >= 1.
    pub cells: Vec<usize>,
    /// Box edge lengths along x, y, z in m; each > 0.
    pub lengths: Vec<f64>,
}

fn default_origin() -> Vec<f64> {
    vec![0.0; 3]
}

impl MeshSection {
    /// Check dimensions (three entries each), cell counts >= 1 and positive lengths.
    pub fn validate(&self) -> Result<(), CaseError> {
        vec3_len("mesh.origin", &self.origin)?;
        for (a, v) in self.origin.iter().enumerate() {
            check::finite(&format!("mesh.origin[{a}]"), *v)?;
        }
        if self.cells.len() != 3 {
            return Err(CaseError::invalid(
                "mesh.cells",
                format!("expected 3 entries [nx, ny, nz], got {}", self.cells.len()),
            ));
        }
        for (a, n) in self.cells.iter().enumerate() {
            if *n < 1 {
                return Err(CaseError::out_of_range(
                    format!("mesh.cells[{a}]"),
                    *n as f64,
                    ">= 1",
                ));
            }
        }
        if self
            .cells
            .iter()
            .try_fold(1usize, |acc, n| acc.checked_mul(*n))
            .is_none()
            || self.cells.iter().product::<usize>() > u32::MAX as usize
        {
            return Err(CaseError::invalid("mesh.cells", "too many cells"));
        }
        vec3_len("mesh.lengths", &self.lengths)?;
        for (a, v) in self.lengths.iter().enumerate() {
            check::positive(&format!("mesh.lengths[{a}]"), *v)?;
        }
        Ok(())
    }

    /// Cell size along axis `a` in m (valid after [`MeshSection::validate`]).
    pub fn spacing(&self, a: usize) -> f64 {
        self.lengths[a] / self.cells[a] as f64
    }
}

/// `[cfd]`: numerics and boundary conditions of the porous PISO solver (SPEC §2.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CfdSection {
    /// Number of PISO pressure correctors per step, 1..=10 (SPEC §2.2: 2).
    pub n_correctors: usize,
    /// Solve the momentum predictor (SPEC §2.2 step 2).
    pub momentum_predictor: bool,
    /// Interpolation of U in the convection term `div(phi, U)` (SPEC §1.7).
    pub convection: Convection,
    /// How the drag −Ksl·(U − Ū_p) enters the momentum equation (SPEC §1.6).
    pub drag_treatment: DragTreatment,
    /// Pressure–velocity coupling of the PISO correctors (SPEC §2.3): the face-consistent
    /// scheme (default) or the source's cell-gradient form.
    pub pressure_velocity_coupling: PressureVelocityCoupling,
    /// Add the ddtPhiCorr-like (Rhie–Chow type) flux correction to phiHbyA (SPEC §2.3 \[U\]).
    pub rhie_chow: bool,
    /// Velocity magnitude in m/s above which a step is declared diverged (checked on the
    /// end-of-step velocity, in both fluid engines); > 0.
    pub max_velocity: f64,
    /// Artificial viscosity (SPEC §1.8); off by default.
    pub artificial_viscosity: ArtificialViscosity,
    /// Linear-solver controls, like OpenFOAM's fvSolution.
    pub solvers: Solvers,
    /// Boundary conditions of the six box faces; faces not listed are walls.
    pub patches: Patches,
    /// Internal no-flow baffles (SPEC §2.6, §4.4).
    pub baffles: Vec<Baffle>,
    /// A superficial inlet following a time table in this stage (set from `[inlet]` by the
    /// case for the run stage, never read from `[cfd]`): its face must carry a
    /// `superficial_inlet` condition, whose value the table replaces.
    #[serde(skip)]
    pub inlet_schedule: Option<crate::cfd::inlet_schedule::InletSchedule>,
}

impl Default for CfdSection {
    fn default() -> Self {
        CfdSection {
            n_correctors: 2,
            momentum_predictor: true,
            convection: Convection::Upwind,
            drag_treatment: DragTreatment::Implicit,
            pressure_velocity_coupling: PressureVelocityCoupling::FaceFlux,
            rhie_chow: false,
            max_velocity: 1.0e3,
            artificial_viscosity: ArtificialViscosity::default(),
            solvers: Solvers::default(),
            patches: Patches::default(),
            baffles: Vec::new(),
            inlet_schedule: None,
        }
    }
}

/// Interpolation scheme of the convected velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convection {
    /// `Gauss upwind` (SPEC §1.7).
    Upwind,
    /// `Gauss linear` (central differencing).
    Linear,
}

/// Pressure–velocity coupling of the PISO correctors (SPEC §2.3; equations in
/// `cfd::piso`'s module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureVelocityCoupling {
    /// Face-consistent: predicted flux Ĉ_f·interpolate(HbyA/(n rAU))·S with the harmonic
    /// face conductance Ĉ_f of n²rAU, and the cell velocity reconstructed from the face
    /// fluxes, U = reconstruct(φ)/n. No odd–even mode where n varies between cells.
    FaceFlux,
    /// The source's icoFoam form: flux interpolate(n HbyA)·S, linear interpolate(n² rAU),
    /// U = HbyA − rAU n ∇p with the cell-centred Gauss gradient.
    CellGradient,
}

/// Treatment of the fluid–particle exchange term (SPEC §1.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragTreatment {
    /// −Ksl·U on the matrix diagonal, Ksl·Ū_p in the source (`fvm::Sp`).
    Implicit,
    /// Ksl·(Ū_p − U_old) in the source, as in the dissertation (App. 3.A).
    Explicit,
}

/// `[cfd.artificial_viscosity]` (SPEC §1.8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArtificialViscosity {
    /// Which form, if any.
    pub kind: ArtificialViscosityKind,
    /// Coefficient c of the implicit form: a viscosity in m²/s when `scale = "constant"`,
    /// a squared length in m² multiplying |∇·U| when `scale = "abs_div_u"`; >= 0.
    pub c: f64,
    /// Scaling of the implicit coefficient.
    pub scale: ArtificialViscosityScale,
    /// Constant l2 of the explicit Stone–Norman form; >= 0. See `l2_meaning`.
    pub l2: f64,
    /// Whether `l2` is the length l in m (coefficient l2²) or l² itself in m².
    pub l2_meaning: L2Meaning,
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        ArtificialViscosity {
            kind: ArtificialViscosityKind::None,
            c: 0.04,
            scale: ArtificialViscosityScale::Constant,
            l2: 0.0022,
            l2_meaning: L2Meaning::Length,
        }
    }
}

impl ArtificialViscosity {
    /// The coefficient l² (m²) of the explicit form.
    pub fn l_squared(&self) -> f64 {
        match self.l2_meaning {
            L2Meaning::Length => self.l2 * self.l2,
            L2Meaning::LengthSquared => self.l2,
        }
    }
}

/// Form of the artificial viscosity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArtificialViscosityKind {
    /// Off.
    None,
    /// Extra implicit Laplacian −∇·(ν_art ∇U) (SPEC §1.8, Eq. 6.37 \[R\]).
    ImplicitLaplacian,
    /// Explicit tensor form −∇·Q_art of Stone & Norman (SPEC §1.8, Eq. 6.36 \[R\]).
    Explicit,
}

/// Scaling of the implicit artificial viscosity coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArtificialViscosityScale {
    /// ν_art = c.
    Constant,
    /// ν_art = c·|∇·U| (∇·U of the start-of-step velocity).
    AbsDivU,
}

/// Meaning of `l2` (SPEC §1.8 \[T/U\]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum L2Meaning {
    /// `l2` is the length l in m; the coefficient is l2².
    Length,
    /// `l2` is l² in m².
    LengthSquared,
}

/// `[cfd.solvers]`: controls of the pressure (`p`) and momentum (`u`) linear solvers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solvers {
    /// Pressure equation: preconditioned conjugate gradients (OpenFOAM PCG).
    pub p: SolverControls,
    /// Momentum equation: preconditioned BiCGStab (OpenFOAM PBiCGStab).
    pub u: SolverControls,
}

impl Default for Solvers {
    fn default() -> Self {
        Solvers {
            p: SolverControls {
                tolerance: 1e-10,
                rel_tol: 0.0,
                max_iterations: 1000,
                preconditioner: Preconditioner::Incomplete,
            },
            u: SolverControls {
                tolerance: 1e-10,
                rel_tol: 0.0,
                max_iterations: 1000,
                preconditioner: Preconditioner::Incomplete,
            },
        }
    }
}

/// `[cfd.solvers.p]` / `[cfd.solvers.u]`, like an fvSolution entry. The residual is
/// OpenFOAM's normalised one, Σ|b − Ax| / Σ(|Ax − Ax̄| + |b − Ax̄|).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverControls {
    /// Absolute tolerance on the normalised residual (dimensionless), in [0, 1).
    pub tolerance: f64,
    /// Tolerance relative to the initial residual, in [0, 1).
    pub rel_tol: f64,
    /// Iteration cap, >= 1.
    pub max_iterations: usize,
    /// Preconditioner.
    pub preconditioner: Preconditioner,
}

impl Default for SolverControls {
    fn default() -> Self {
        Solvers::default().p
    }
}

/// Preconditioner of a Krylov solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preconditioner {
    /// Diagonal incomplete factorisation: OpenFOAM DIC for the symmetric pressure matrix,
    /// DILU for the asymmetric momentum matrix.
    Incomplete,
    /// Diagonal (Jacobi) scaling.
    Jacobi,
    /// No preconditioning.
    None,
}

/// `[cfd.patches]`: one optional table per box face. A face that is not listed is a wall
/// (U fixed 0, p zero gradient).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Patches {
    /// Face x = x_min.
    pub xmin: Option<Patch>,
    /// Face x = x_max.
    pub xmax: Option<Patch>,
    /// Face y = y_min.
    pub ymin: Option<Patch>,
    /// Face y = y_max.
    pub ymax: Option<Patch>,
    /// Face z = z_min (bottom).
    pub zmin: Option<Patch>,
    /// Face z = z_max (top).
    pub zmax: Option<Patch>,
}

impl Patches {
    /// The table of box face `face`, if listed.
    pub fn get(&self, face: BoxFace) -> Option<&Patch> {
        match face {
            BoxFace::Xmin => self.xmin.as_ref(),
            BoxFace::Xmax => self.xmax.as_ref(),
            BoxFace::Ymin => self.ymin.as_ref(),
            BoxFace::Ymax => self.ymax.as_ref(),
            BoxFace::Zmin => self.zmin.as_ref(),
            BoxFace::Zmax => self.zmax.as_ref(),
        }
    }

    /// The slot of box face `face` (to set or clear its table).
    pub fn get_mut(&mut self, face: BoxFace) -> &mut Option<Patch> {
        match face {
            BoxFace::Xmin => &mut self.xmin,
            BoxFace::Xmax => &mut self.xmax,
            BoxFace::Ymin => &mut self.ymin,
            BoxFace::Ymax => &mut self.ymax,
            BoxFace::Zmin => &mut self.zmin,
            BoxFace::Zmax => &mut self.zmax,
        }
    }

    /// The part named `name` and the box face it belongs to.
    pub fn part(&self, name: &str) -> Option<(BoxFace, &PatchPart)> {
        BoxFace::ALL.into_iter().find_map(|f| {
            self.get(f)
                .and_then(|p| p.parts.iter().find(|q| q.name == name))
                .map(|q| (f, q))
        })
    }

    /// The part named `name`, to change its conditions.
    pub fn part_mut(&mut self, name: &str) -> Option<&mut PatchPart> {
        [
            &mut self.xmin,
            &mut self.xmax,
            &mut self.ymin,
            &mut self.ymax,
            &mut self.zmin,
            &mut self.zmax,
        ]
        .into_iter()
        .flatten()
        .flat_map(|p| p.parts.iter_mut())
        .find(|q| q.name == name)
    }

    /// The names of all parts, in face order.
    pub fn part_names(&self) -> Vec<String> {
        BoxFace::ALL
            .into_iter()
            .filter_map(|f| self.get(f))
            .flat_map(|p| p.parts.iter().map(|q| q.name.clone()))
            .collect()
    }
}

/// Boundary conditions of one box face, optionally split into named parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Velocity condition; default: wall (fixed 0).
    #[serde(default = "VelocityBc::wall")]
    pub u: VelocityBc,
    /// Pressure condition; default zero gradient.
    #[serde(default)]
    pub p: PressureBc,
    /// Sub-patches overriding `u` and/or `p` on the faces whose centres lie in a box
    /// (e.g. the upstream and downstream ground surfaces kb, hl of the sheet pile, SPEC §4.4).
    /// Later parts win where boxes overlap.
    #[serde(default)]
    pub parts: Vec<PatchPart>,
}

/// `[[cfd.patches.<face>.parts]]`: a named part of a box face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchPart {
    /// Name used in reports (e.g. "kb"); must be unique and differ from the box-face names.
    pub name: String,
    /// Lower corner (m) of the box selecting face centres, inclusive.
    pub from: Vec<f64>,
    /// Upper corner (m) of the box, inclusive.
    pub to: Vec<f64>,
    /// Velocity condition of the part; default: that of the face.
    #[serde(default)]
    pub u: Option<VelocityBc>,
    /// Pressure condition of the part; default: that of the face.
    #[serde(default)]
    pub p: Option<PressureBc>,
}

/// Velocity boundary condition, written `{ type = "...", value = [...] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawBc<Vec<f64>>", into = "RawBc<Vec<f64>>")]
pub enum VelocityBc {
    /// Prescribed interstitial velocity U_b in m/s (3 entries); flux φ = n_P U_b·S.
    FixedValue {
        /// m/s
        value: Vec<f64>,
    },
    /// Prescribed superficial (Darcy) velocity u* in m/s (3 entries); flux φ = u*·S
    /// directly, boundary value U_b = u*/n_P (SPEC §2.6 \[U\]).
    SuperficialInlet {
        /// m/s
        value: Vec<f64>,
    },
    /// ∂U/∂n = 0.
    ZeroGradient,
    /// Normal component 0, tangential components zero gradient, no flux.
    Slip,
    /// Direction without extent (one cell, no equation along it); both opposite faces.
    Empty,
}

impl VelocityBc {
    /// The default wall: fixed (0, 0, 0).
    pub fn wall() -> Self {
        VelocityBc::FixedValue {
            value: vec![0.0; 3],
        }
    }

    fn validate(&self, key: &str) -> Result<(), CaseError> {
        match self {
            VelocityBc::FixedValue { value } | VelocityBc::SuperficialInlet { value } => {
                let key = format!("{key}.value");
                vec3_len(&key, value)?;
                for (a, v) in value.iter().enumerate() {
                    check::finite(&format!("{key}[{a}]"), *v)?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Pressure boundary condition, written `{ type = "...", value = ... }`; values are excess
/// pressures in Pa (SPEC §1.3).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawBc<f64>", into = "RawBc<f64>")]
pub enum PressureBc {
    /// Prescribed excess pressure in Pa.
    FixedValue {
        /// Pa
        value: f64,
    },
    /// ∂p/∂n = 0.
    #[default]
    ZeroGradient,
    /// Direction without extent; see [`VelocityBc::Empty`].
    Empty,
}

/// Table form of a boundary condition: `type` and an optional `value`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBc<V> {
    /// Condition type.
    #[serde(rename = "type")]
    pub kind: BcKind,
    /// Value, for the fixed types.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<V>,
}

/// Boundary-condition type names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BcKind {
    /// `fixed_value`
    FixedValue,
    /// `superficial_inlet` (velocity only)
    SuperficialInlet,
    /// `zero_gradient`
    ZeroGradient,
    /// `slip` (velocity only)
    Slip,
    /// `empty`
    Empty,
}

fn no_value<V>(raw: &RawBc<V>, name: &str) -> Result<(), String> {
    match raw.value {
        Some(_) => Err(format!("`{name}` takes no `value`")),
        None => Ok(()),
    }
}

impl TryFrom<RawBc<Vec<f64>>> for VelocityBc {
    type Error = String;
    fn try_from(raw: RawBc<Vec<f64>>) -> Result<Self, String> {
        Ok(match raw.kind {
            BcKind::FixedValue => VelocityBc::FixedValue {
                value: raw
                    .value
                    .ok_or("`fixed_value` needs `value = [ux, uy, uz]` (m/s)")?,
            },
            BcKind::SuperficialInlet => VelocityBc::SuperficialInlet {
                value: raw
                    .value
                    .ok_or("`superficial_inlet` needs `value = [ux, uy, uz]` (m/s)")?,
            },
            BcKind::ZeroGradient => {
                no_value(&raw, "zero_gradient")?;
                VelocityBc::ZeroGradient
            }
            BcKind::Slip => {
                no_value(&raw, "slip")?;
                VelocityBc::Slip
            }
            BcKind::Empty => {
                no_value(&raw, "empty")?;
                VelocityBc::Empty
            }
        })
    }
}

impl From<VelocityBc> for RawBc<Vec<f64>> {
    fn from(bc: VelocityBc) -> Self {
        let (kind, value) = match bc {
            VelocityBc::FixedValue { value } => (BcKind::FixedValue, Some(value)),
            VelocityBc::SuperficialInlet { value } => (BcKind::SuperficialInlet, Some(value)),
            VelocityBc::ZeroGradient => (BcKind::ZeroGradient, None),
            VelocityBc::Slip => (BcKind::Slip, None),
            VelocityBc::Empty => (BcKind::Empty, None),
        };
        RawBc { kind, value }
    }
}

impl TryFrom<RawBc<f64>> for PressureBc {
    type Error = String;
    fn try_from(raw: RawBc<f64>) -> Result<Self, String> {
        Ok(match raw.kind {
            BcKind::FixedValue => PressureBc::FixedValue {
                value: raw.value.ok_or("`fixed_value` needs `value` (Pa)")?,
            },
            BcKind::ZeroGradient => {
                no_value(&raw, "zero_gradient")?;
                PressureBc::ZeroGradient
            }
            BcKind::Empty => {
                no_value(&raw, "empty")?;
                PressureBc::Empty
            }
            BcKind::SuperficialInlet | BcKind::Slip => {
                return Err(
                    "pressure conditions are `fixed_value`, `zero_gradient` or `empty`".into(),
                )
            }
        })
    }
}

impl From<PressureBc> for RawBc<f64> {
    fn from(bc: PressureBc) -> Self {
        let (kind, value) = match bc {
            PressureBc::FixedValue { value } => (BcKind::FixedValue, Some(value)),
            PressureBc::ZeroGradient => (BcKind::ZeroGradient, None),
            PressureBc::Empty => (BcKind::Empty, None),
        };
        RawBc { kind, value }
    }
}

/// `[[cfd.baffles]]`: internal no-flow faces (φ = 0, ∂p/∂n = 0 and U = 0 on both sides):
/// the cell faces normal to `axis` lying in the plane `axis = position` whose centres lie
/// inside the box [`from`, `to`] (SPEC §4.4 sheet pile).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baffle {
    /// Normal direction of the baffle faces.
    pub axis: Axis,
    /// Coordinate of the baffle plane in m; must be an interior cell-face plane.
    pub position: f64,
    /// Lower corner (m) of the box selecting face centres, inclusive.
    pub from: Vec<f64>,
    /// Upper corner (m) of the box, inclusive.
    pub to: Vec<f64>,
}

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z (vertical, up)
    Z,
}

impl Axis {
    /// x, y, z.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// "x", "y" or "z".
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }

    /// The name of axis index `a` (0..3).
    pub fn name_of(a: usize) -> &'static str {
        Axis::ALL[a].name()
    }
}

/// Relative tolerance (of a cell size) used to decide that a coordinate lies on a face
/// plane or inside a selection box.
pub const GEOMETRY_TOLERANCE: f64 = 1e-6;

impl CfdSection {
    /// Check the numerics, the patches against `mesh` (which must be valid), the patch
    /// parts and the baffles.
    pub fn validate(&self, mesh: &MeshSection) -> Result<(), CaseError> {
        if !(1..=10).contains(&self.n_correctors) {
            return Err(CaseError::out_of_range(
                "cfd.n_correctors",
                self.n_correctors as f64,
                "1..=10",
            ));
        }
        check::positive("cfd.max_velocity", self.max_velocity)?;
        let av = &self.artificial_viscosity;
        check::non_negative("cfd.artificial_viscosity.c", av.c)?;
        check::non_negative("cfd.artificial_viscosity.l2", av.l2)?;
        for (name, s) in [("p", &self.solvers.p), ("u", &self.solvers.u)] {
            let key = format!("cfd.solvers.{name}");
            if !(s.tolerance.is_finite() && (0.0..1.0).contains(&s.tolerance)) {
                return Err(CaseError::out_of_range(
                    format!("{key}.tolerance"),
                    s.tolerance,
                    "[0, 1)",
                ));
            }
            if !(s.rel_tol.is_finite() && (0.0..1.0).contains(&s.rel_tol)) {
                return Err(CaseError::out_of_range(
                    format!("{key}.rel_tol"),
                    s.rel_tol,
                    "[0, 1)",
                ));
            }
            if s.max_iterations < 1 {
                return Err(CaseError::out_of_range(
                    format!("{key}.max_iterations"),
                    0.0,
                    ">= 1",
                ));
            }
        }
        self.validate_patches(mesh)?;
        for (b, baffle) in self.baffles.iter().enumerate() {
            validate_baffle(&format!("cfd.baffles[{b}]"), baffle, mesh)?;
        }
        if let Some(s) = &self.inlet_schedule {
            let key = format!("cfd.patches.{}", s.face);
            match self.patches.get(s.face) {
                Some(p) if matches!(p.u, VelocityBc::SuperficialInlet { .. }) => {}
                _ => {
                    return Err(CaseError::invalid(
                        key,
                        "an inlet time table needs a `superficial_inlet` velocity on its face",
                    ))
                }
            }
            s.validate("inlet.table")?;
        }
        Ok(())
    }

    fn validate_patches(&self, mesh: &MeshSection) -> Result<(), CaseError> {
        let mut any_fixed_p = false;
        let mut names: Vec<&str> = Vec::new();
        let grid = FaceGrid::of_section(mesh);
        for face in BoxFace::ALL {
            let axis = face.axis();
            let key = format!("cfd.patches.{face}");
            let Some(patch) = self.patches.get(face) else {
                continue;
            };
            patch.u.validate(&format!("{key}.u"))?;
            let u_empty = matches!(patch.u, VelocityBc::Empty);
            let p_empty = matches!(patch.p, PressureBc::Empty);
            if u_empty != p_empty {
                return Err(CaseError::invalid(
                    &key,
                    "`empty` must be given for both u and p, or for neither",
                ));
            }
            if u_empty {
                if mesh.cells[axis] != 1 {
                    return Err(CaseError::invalid(
                        format!("{key}.u"),
                        format!(
                            "`empty` needs exactly one cell along {} (mesh.cells[{axis}] = {})",
                            Axis::name_of(axis),
                            mesh.cells[axis]
                        ),
                    ));
                }
                let opposite = face.opposite();
                let opposite_empty = self
                    .patches
                    .get(opposite)
                    .is_some_and(|o| matches!(o.u, VelocityBc::Empty));
                if !opposite_empty {
                    return Err(CaseError::invalid(
                        format!("cfd.patches.{opposite}"),
                        format!("must be `empty` as well because {face} is `empty`"),
                    ));
                }
                if !patch.parts.is_empty() {
                    return Err(CaseError::invalid(
                        format!("{key}.parts"),
                        "an `empty` face cannot have parts",
                    ));
                }
                continue;
            }
            if let PressureBc::FixedValue { value } = patch.p {
                check::finite(&format!("{key}.p.value"), value)?;
                any_fixed_p = true;
            }
            for (q, part) in patch.parts.iter().enumerate() {
                let pkey = format!("{key}.parts[{q}]");
                if part.name.is_empty()
                    || BoxFace::from_name(&part.name).is_some()
                    || names.contains(&part.name.as_str())
                {
                    return Err(CaseError::invalid(
                        format!("{pkey}.name"),
                        format!(
                            "`{}`: part names must be non-empty, unique and differ from the box-face names",
                            part.name
                        ),
                    ));
                }
                names.push(&part.name);
                validate_box(&pkey, &part.from, &part.to)?;
                if let Some(u) = &part.u {
                    u.validate(&format!("{pkey}.u"))?;
                    if matches!(u, VelocityBc::Empty) {
                        return Err(CaseError::invalid(
                            format!("{pkey}.u"),
                            "a part cannot be `empty`",
                        ));
                    }
                }
                match &part.p {
                    Some(PressureBc::Empty) => {
                        return Err(CaseError::invalid(
                            format!("{pkey}.p"),
                            "a part cannot be `empty`",
                        ))
                    }
                    Some(PressureBc::FixedValue { value }) => {
                        check::finite(&format!("{pkey}.p.value"), *value)?;
                        any_fixed_p = true;
                    }
                    _ => {}
                }
                // The part must select at least one face of its box face.
                let plane = grid.plane_coordinate(axis, grid.box_face_plane(face));
                let tol = GEOMETRY_TOLERANCE * mesh.spacing(axis);
                if plane < part.from[axis] - tol || plane > part.to[axis] + tol {
                    return Err(CaseError::invalid(
                        &pkey,
                        format!(
                            "the box does not contain the plane of {face} ({} = {plane})",
                            Axis::name_of(axis)
                        ),
                    ));
                }
                if grid.faces_in_box(axis, 0, &part.from, &part.to).is_empty() {
                    return Err(CaseError::invalid(
                        &pkey,
                        "the box contains no face centre of this face",
                    ));
                }
            }
        }
        if !any_fixed_p {
            return Err(CaseError::invalid(
                "cfd.patches",
                "at least one patch (or part) needs p = { type = \"fixed_value\", ... }: \
                 the pressure equation has no reference cell (SPEC §2.3)",
            ));
        }
        Ok(())
    }
}

fn validate_baffle(key: &str, b: &Baffle, mesh: &MeshSection) -> Result<(), CaseError> {
    let a = b.axis.index();
    check::finite(&format!("{key}.position"), b.position)?;
    validate_box(key, &b.from, &b.to)?;
    let h = mesh.spacing(a);
    let grid = FaceGrid::of_section(mesh);
    if grid.interior_plane(a, b.position).is_none() {
        return Err(CaseError::invalid(
            format!("{key}.position"),
            format!(
                "{} must be an interior cell-face plane along {}: origin + m·{h} with 1 <= m <= {}",
                b.position,
                Axis::name_of(a),
                mesh.cells[a].saturating_sub(1)
            ),
        ));
    }
    if grid.faces_in_box(a, 0, &b.from, &b.to).is_empty() {
        return Err(CaseError::invalid(
            key,
            "the box [from, to] contains no face centre of the baffle plane inside the mesh",
        ));
    }
    Ok(())
}

fn validate_box(key: &str, from: &[f64], to: &[f64]) -> Result<(), CaseError> {
    vec3_len(&format!("{key}.from"), from)?;
    vec3_len(&format!("{key}.to"), to)?;
    for a in 0..3 {
        check::finite(&format!("{key}.from[{a}]"), from[a])?;
        check::finite(&format!("{key}.to[{a}]"), to[a])?;
        if from[a] > to[a] {
            return Err(CaseError::invalid(
                format!("{key}.to[{a}]"),
                format!("must be >= from[{a}] = {}", from[a]),
            ));
        }
    }
    Ok(())
}

fn vec3_len<T>(key: &str, v: &[T]) -> Result<(), CaseError> {
    if v.len() == 3 {
        Ok(())
    } else {
        Err(CaseError::invalid(
            key,
            format!("expected 3 entries [x, y, z], got {}", v.len()),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column() -> (FluidSection, MeshSection, CfdSection) {
        crate::cfd::fixtures::sections(crate::cfd::fixtures::COLUMN)
    }

    #[test]
    fn column_case_is_valid() {
        let (f, m, c) = column();
        f.validate().unwrap();
        m.validate().unwrap();
        c.validate(&m).unwrap();
        assert_eq!(c.patches.zmin.as_ref().unwrap().p, PressureBc::ZeroGradient);
    }

    #[test]
    fn errors_name_the_key() {
        let (mut f, mut m, mut c) = column();
        f.viscosity = -1.0;
        assert_eq!(f.validate().unwrap_err().key, "fluid.viscosity");
        m.cells[2] = 0;
        assert_eq!(m.validate().unwrap_err().key, "mesh.cells[2]");
        m.cells[2] = 52;
        c.patches.zmin.as_mut().unwrap().u = VelocityBc::SuperficialInlet { value: vec![0.0] };
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.patches.zmin.u.value");
        c.patches.zmin.as_mut().unwrap().u = VelocityBc::wall();
        c.patches.zmax.as_mut().unwrap().p = PressureBc::ZeroGradient;
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.patches");
        c.patches.zmax.as_mut().unwrap().p = PressureBc::FixedValue { value: 0.0 };
        c.patches.xmax = None;
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.patches.xmax");
    }

    #[test]
    fn baffle_must_lie_on_an_interior_face_plane() {
        let (_, mut m, mut c) = column();
        m.cells = vec![12, 1, 6];
        m.origin = vec![0.0; 3];
        m.lengths = vec![0.06, 0.001, 0.028];
        c.patches.xmin = None;
        c.patches.xmax = None;
        let mut b = Baffle {
            axis: Axis::X,
            position: 0.030,
            from: vec![0.0, 0.0, 0.014],
            to: vec![0.06, 0.001, 0.028],
        };
        c.baffles = vec![b.clone()];
        c.validate(&m).unwrap();
        b.position = 0.031;
        c.baffles = vec![b.clone()];
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.baffles[0].position");
        b.position = 0.060;
        c.baffles = vec![b.clone()];
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.baffles[0].position");
        b.position = 0.030;
        b.from = vec![0.0, 0.0, 0.1];
        b.to = vec![0.0, 0.0, 0.2];
        c.baffles = vec![b];
        assert_eq!(c.validate(&m).unwrap_err().key, "cfd.baffles[0]");
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let r: Result<CfdSection, _> = toml::from_str("n_corectors = 2");
        assert!(r.is_err());
        let r: Result<Patch, _> = toml::from_str(r#"u = { type = "zero_gradient", value = 1.0 }"#);
        assert!(r.is_err());
        let r: Result<Patch, _> =
            toml::from_str(r#"u = { type = "fixed_value", valu = [0, 0, 0] }"#);
        assert!(r.is_err());
        let r: Result<Patch, _> = toml::from_str(r#"p = { type = "slip" }"#);
        assert!(r.is_err());
        let r: Patch = toml::from_str(r#"p = { type = "fixed_value", value = 200.0 }"#).unwrap();
        assert_eq!(r.p, PressureBc::FixedValue { value: 200.0 });
        assert_eq!(r.u, VelocityBc::wall());
        let back = toml::to_string(&r).unwrap();
        assert_eq!(toml::from_str::<Patch>(&back).unwrap(), r);
    }
}
