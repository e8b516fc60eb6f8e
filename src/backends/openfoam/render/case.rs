//! [`FoamCase`]: everything needed to render a `box` case (the mesh layout, the fluid, the
//! numerics of SPEC §2.3, the conditions of the box sides, parts of sides, baffles and the
//! initial fields).

use nalgebra::Vector3;

use crate::backends::CellLayout;
use crate::case::fluid::Solvers;
pub use crate::case::fluid::{
    ArtificialViscosityScale, Convection, DragTreatment, PressureVelocityCoupling,
};
use crate::cfd::BoxFace;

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
    /// Pressure–velocity coupling of the correctors (`pressureVelocityCoupling`).
    pub coupling: PressureVelocityCoupling,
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
            coupling: PressureVelocityCoupling::FaceFlux,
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
/// with the case tolerance `GEOMETRY_TOLERANCE` of a cell size; `cfd::faces`). Where the
/// boxes of parts of one side overlap, the later part wins; faces in no part keep the side's
/// conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamPart {
    /// Patch name; unique, not a side name and not `<baffle>_master/_slave`.
    pub name: String,
    /// The side it is a part of.
    pub side: BoxFace,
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
    /// Conditions of the sides in the order of [`BoxFace::ALL`] (index [`BoxFace::index`]).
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
    /// MPI ranks of the solver (1: a serial run; P > 1: decomposePar into P slabs along
    /// the axis with the most cells, then `mpirun -np P porousIcoFoam -parallel`).
    pub procs: usize,
    /// A superficial inlet following a time table (rendered as `uniformFixedValue` with a
    /// `table` of the inlet velocity over the stage time; the face's conditions are
    /// otherwise those of its `SuperficialInlet`).
    pub inlet_schedule: Option<crate::cfd::inlet_schedule::InletSchedule>,
}

impl FoamCase {
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.layout.dims.iter().product()
    }

    /// The axis the ranks of a parallel run split (the one with the most cells; the last
    /// of equals, which keeps each rank's cells contiguous in the cell order).
    pub fn decompose_axis(&self) -> usize {
        let d = self.layout.dims;
        (0..3).rev().max_by_key(|&a| (d[a], a)).unwrap_or(2)
    }
}
