//! Rendering of an OpenFOAM case folder for `porousIcoFoam` from the `box` template family
//! (`openfoam_case_templates/box`, embedded at compile time; placeholders are documented in
//! `openfoam_case_templates/README.md`).
//!
//! [`FoamCase`] describes a structured box mesh (the project's [`CellLayout`]), the fluid, the
//! numerics of SPEC §2.3, the boundary condition of each box side and the initial fields;
//! [`render_box_case`] writes the folder. Units are SI with the pressure in Pa; the rendered
//! files hold the kinematic pressure p/ρ_f that the solver uses.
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

/// Artificial viscosity of the momentum equation (SPEC §1.8, implicit form only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArtificialViscosity {
    None,
    ImplicitLaplacian {
        c: f64,
        scale: ArtificialViscosityScale,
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
    pub initial: FoamInitial,
    /// Print the solver's step log every N coupled steps.
    pub log_interval: u64,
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
        if let ArtificialViscosity::ImplicitLaplacian { c, .. } = self.numerics.artificial_viscosity
        {
            if !(c >= 0.0 && c.is_finite()) {
                return bad(format!("artificial viscosity c = {c}, must be >= 0"));
            }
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
    /// The OpenFOAM case of the fluid sections of a case file (`[fluid]`, `[mesh]`, `[cfd]`,
    /// validated by `crate::case`), starting from `initial`. Sides without a table are walls.
    /// Not supported yet (error): sub-patches (`parts`), baffles, the explicit artificial
    /// viscosity.
    pub fn from_sections(
        fluid: &FluidSection,
        mesh: &MeshSection,
        cfd: &CfdSection,
        dt: f64,
        end_time: f64,
        write: WriteControl,
        initial: FoamInitial,
    ) -> Result<FoamCase, RenderError> {
        let unsupported = |what: String| {
            Err(RenderError::Invalid(format!(
                "{what} is not supported by the OpenFOAM backend yet"
            )))
        };
        if mesh.origin.len() != 3 || mesh.cells.len() != 3 || mesh.lengths.len() != 3 {
            return Err(RenderError::Invalid(
                "mesh.origin, mesh.cells and mesh.lengths need 3 entries".into(),
            ));
        }
        if !cfd.baffles.is_empty() {
            return unsupported("cfd.baffles".into());
        }
        let artificial_viscosity = match cfd.artificial_viscosity.kind {
            ArtificialViscosityKind::None => ArtificialViscosity::None,
            ArtificialViscosityKind::ImplicitLaplacian => ArtificialViscosity::ImplicitLaplacian {
                c: cfd.artificial_viscosity.c,
                scale: cfd.artificial_viscosity.scale,
            },
            ArtificialViscosityKind::Explicit => {
                return unsupported("cfd.artificial_viscosity.kind = \"explicit\"".into())
            }
        };
        let vec3 = |v: &[f64]| Vector3::new(v[0], v[1], v[2]);
        let mut patches = [FoamPatch::WALL; 6];
        for (side, patch) in patches.iter_mut().enumerate() {
            let Some(p) = cfd.patches.get(side) else {
                continue;
            };
            if !p.parts.is_empty() {
                return unsupported(format!("cfd.patches.{}.parts", SIDES[side]));
            }
            let u = match &p.u {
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
            let pbc = match p.p {
                fluid::PressureBc::FixedValue { value } => PressureBc::FixedValue(value),
                fluid::PressureBc::ZeroGradient => PressureBc::ZeroGradient,
                fluid::PressureBc::Empty => PressureBc::Empty,
            };
            *patch = FoamPatch { u, p: pbc };
        }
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
            initial,
            log_interval: 1,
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
    for f in ["U", "P", "N", "NOLD", "KSL", "UP"] {
        set(&format!("{f}_EXTRA_PATCHES"), String::new());
    }
    Ok(v)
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
            initial: FoamInitial::default(),
            log_interval: 1,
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
    fn unlisted_sides_are_walls_and_unsupported_items_are_named() {
        let (f, m, mut c) = sections(COLUMN);
        c.patches.ymax = None;
        c.patches.ymin = None;
        // A wall needs no minimum cell count across it.
        let case = FoamCase::from_sections(
            &f,
            &m,
            &c,
            1e-5,
            0.1,
            WriteControl::TimeStep(10),
            FoamInitial::default(),
        )
        .unwrap();
        assert_eq!(case.patches[2], FoamPatch::WALL);
        c.artificial_viscosity.kind = ArtificialViscosityKind::Explicit;
        let e = FoamCase::from_sections(
            &f,
            &m,
            &c,
            1e-5,
            0.1,
            WriteControl::TimeStep(10),
            FoamInitial::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("explicit"), "{e}");
    }
}
