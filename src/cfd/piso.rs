//! One fluid step of the porous PISO algorithm (SPEC §2.3), the native counterpart of the
//! porous icoFoam variant.
//!
//! Per step, with n = porosity (new), nᵒ = porosity of the previous call, Ksl = β/ρ_f,
//! all pressures kinematic (p̃ = p/ρ_f):
//!
//! ```text
//! UEqn = (n U − nᵒ Uᵒ)/Δt + div(φᵒ, U) − laplacian(ν [+ ν_art], U) [+ div Q_art(Uᵒ)]
//!        == Ksl (Ū_p − U)        // implicit: Ksl on the diagonal; explicit: Ksl (Ū_p − Uᵒ)
//! predictor: solve UEqn == −n ∇p̃                               (PBiCGStab per component)
//! repeat n_correctors times:
//!     rAU = 1/A,  HbyA = rAU H(U)                                (OpenFOAM A(), H())
//!     face_flux (default, `cfd.pressure_velocity_coupling`):
//!         C = n² rAU,  C_f = 1/interpolate(1/C)                  (harmonic face conductance)
//!         φ_HbyA = C_f [interpolate(H/n − nᵒUᵒ/(n Δt))·S + interpolate(1/n) φᵒ/Δt]
//!         (H = HbyA/rAU; the time-derivative part of H is taken from the old face flux)
//!     cell_gradient (the source's icoFoam form):
//!         C_f = interpolate(n² rAU)
//!         φ_HbyA = interpolate(n HbyA)·S  [+ interpolate(n rAU)·ddtCorr]
//!     (boundary: BC fluxes; n_b HbyA_b·S on zero-gradient sides in both)
//!     solve laplacian(C_f, p̃) == div(φ_HbyA) + (n − nᵒ)/Δt      (PCG)
//!     φ = φ_HbyA − C_f snGrad(p̃) |S|
//!     face_flux:     U = reconstruct(φ)/n        (mean of the two a-face fluxes / (2|S_a| n))
//!     cell_gradient: U = HbyA − rAU n ∇p̃         (cell-centred Gauss gradient)
//!     update U boundary values
//! ```
//!
//! Why two schemes. In the cell-gradient form the face flux sees the compact pressure
//! difference across the face, while the cell velocity sees the Gauss gradient over 2Δ and
//! enters the next flux through interpolate(n HbyA) (HbyA ≈ Uᵒ when Δt ≪ n/Ksl). Where n
//! and Ksl jump between cells the two disagree: the cell superficial velocity
//! n_P U_P = −(n²/Ksl)_P ∇p_P alternates about u* (continuity fixes only the face mean of
//! interpolate(n HbyA)), and that alternation feeds an odd–even pressure mode that the
//! rAU-weighted compact term damps only at the rate Ksl Δt/n per step. The ddtCorr option
//! reduces this but its coupling coefficient switches itself off where the cell and face
//! velocities disagree most. In the face-flux form the flux obeys a momentum balance of its
//! own face, φ_f/C_f = interpolate(1/n) φᵒ_f/Δt + (interpolate(H/n − nᵒUᵒ/(nΔt)) − snGrad p̃)|S|
//! (the ddtCorr idea with coefficient 1: the time derivative is carried by the face flux, not
//! by interpolated cell velocities), and the cell velocity is the reconstruction of the face
//! fluxes, so it cannot carry a mode the fluxes do not. With the harmonic C_f, whose inverse
//! interpolate(1/(nΔt) + Ksl/n²) holds the Δt part, the steady drag-dominated 1D state is the
//! exact series (Darcy) law
//! −snGrad p̃ = u* (Ksl_P/n_P² + Ksl_N/n_N²)/2 at every face, independent of Δt, for any
//! porosity field (the cell-gradient form gives it only for uniform n).
//!
//! Discretisation: Euler implicit in time; Gauss linear interpolation (weights ½ on the
//! uniform mesh) except the convected U (upwind or linear, SPEC §1.7); cell gradients are
//! Gauss gradients with the boundary values of the conditions (`Side::pressure_value`);
//! orthogonal mesh, so snGrad = (x_N − x_P)·δ with δ = 1/Δ (1/(Δ/2) at boundaries).
//!
//! Coupling gradient (`pressure_gradient_pa`, the ∇p of the particle force −V_p ∇p, SPEC §1.5
//! Eq. 3.9): a Gauss gradient ∇p_P = (1/V) Σ_f p_f S_f with the boundary values of the
//! conditions on boundary faces (as the predictor's gradient). Internal face values:
//!
//! ```text
//! cell_gradient: p_f = (p_P + p_N)/2                           (Gauss linear, as the source)
//! face_flux:     p_f = [C_P (p_P + d x_P) + C_N (p_N − d x_N)] / (C_P + C_N)
//!                C = n² rAU,  d = Δ/2 (centre-to-face distance),
//!                x = (H/n − nᵒUᵒ/(n Δt))·ŝ + φᵒ_f/(n Δt |S|)  (cell values, ŝ = S/|S|)
//! ```
//!
//! The face_flux value is the face pressure of flux continuity: the face-flux equation above
//! is the series sum of the two half-cell balances φ_f/|S| = C_P [x_P − (p_f − p_P)/d] =
//! C_N [x_N − (p_N − p_f)/d] (adding their inverses gives φ_f/(C_f |S|) = interpolate(x) −
//! snGrad p̃ with the harmonic C_f), and p_f is the pressure for which both hold with the
//! same φ_f. x holds the explicit, Δt-part of the balance; without it (the plain
//! C-weighted mean) the value is right only where Ksl Δt/n ≫ 1. In the steady
//! drag-dominated bed the half-cell balance is p_P − p_f = d u* Ksl_P/n_P², so −∇p_P is the
//! Darcy gradient Ksl_P u*/n_P of the cell's own drag, also in a bed cell next to clear fluid
//! (whose face value is the clear cell's pressure) where the linear value, halfway to the
//! clear cell, misses part of the drop: Σ_P [−∇p_P (1 − n_P) + β_P U_P] V (the force on the
//! particles, SPEC §1.5) equals A Δp of the fluid across the bed. Before the first step the
//! linear value is used.
//!
//! Matrix coefficients, boundary `internalCoeffs`/`boundaryCoeffs`, `A()` (with the
//! component average of the boundary diagonal) and `H()` follow OpenFOAM's `fvMatrix`.
//! Components along empty directions are not solved and are held at zero.
//!
//! The ddtCorr option (`rhie_chow`, cell-gradient scheme only: the face-flux scheme carries the
//! time derivative on the face flux already) is the porous analogue of OpenFOAM's
//! `fvc::interpolate(rAU)*fvc::ddtCorr(U, phi)` \[U\]: it adds
//! `c_f · interpolate(n rAU)/Δt · (φᵒ − interpolate(nᵒ Uᵒ)·S)` with OpenFOAM's coupling
//! coefficient `c_f = 1 − min(|φ_corr|/(|φᵒ| + 1e-15), 1)` on interior faces and zero on
//! every boundary side. That is OpenFOAM v1912's `ddtCorr(rho, U, phi)`: it hands the
//! product `rho.oldTime()*U.oldTime()` to `fvcDdtPhiCoeff`, whose patches are all
//! `calculated`, and `calculatedFvPatchField::fixesValue()` is true, so the coefficient is
//! zeroed on every patch — a zero-gradient outlet too (the plain `ddtCorr(U, phi)` keeps it
//! there; in a 1D column the two agree, the outlet's φ_corr being zero).
//!
//! [`PisoSolver`] holds the mesh, the resolved boundary, the matrix pattern and scratch
//! buffers only: the physical state lives in [`FlowState`], so a step allocates nothing.
//! To add a term to the momentum equation, add its coefficients in
//! `PisoSolver::assemble_momentum` (cell part into `diag`/`source`, face part into
//! `upper`/`lower`, boundary part into `side_ic`/`side_bc`).

// Numerical kernels loop over several parallel per-cell / per-face arrays by index.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use super::boundary::{Boundary, Side, SidePressure, SideVelocity};
use super::fields::FlowState;
use super::linear_solver::{LduAddressing, LduMatrix, PBiCgStab, Pcg, SolverControls};
use super::mesh::{CellId, StructuredMesh};
use super::{CfdError, FluidInput};
use crate::cfd::config::{
    ArtificialViscosityKind, ArtificialViscosityScale, CfdSection, Convection, DragTreatment,
    FluidSection, MeshSection, PressureVelocityCoupling,
};

/// Added to |φ| in the ddtCorr coupling coefficient (OpenFOAM `SMALL`).
const DDT_COUPLING_SMALL: f64 = 1e-15;

/// Diagnostics of one fluid step.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    /// OpenFOAM "sum local" continuity error after the last corrector:
    /// Δt·Σ_P V_P |div(φ)_P + (n − nᵒ)_P/Δt| / Σ V (dimensionless).
    pub continuity_error: f64,
    /// OpenFOAM "global" continuity error: the same without the absolute value.
    pub continuity_error_global: f64,
    /// Largest interstitial Courant number 0.5·Σ_f|φᵒ_f|·Δt/(n V) at the start of the step.
    pub max_courant: f64,
    /// Pressure-solver iterations, summed over the correctors.
    pub p_iterations: usize,
    /// Normalised initial residual of the first pressure solve.
    pub p_initial_residual: f64,
    /// Normalised final residual of the last pressure solve.
    pub p_final_residual: f64,
    /// Whether every pressure solve met its tolerance.
    pub p_converged: bool,
    /// Momentum-predictor iterations (largest over the components; 0 without predictor).
    pub u_iterations: usize,
    /// Largest normalised initial residual of the momentum components.
    pub u_initial_residual: f64,
    /// Largest normalised final residual of the momentum components.
    pub u_final_residual: f64,
    /// Whether every momentum solve met its tolerance.
    pub u_converged: bool,
}

/// Numerical settings extracted from the case.
#[derive(Debug, Clone)]
struct Settings {
    nu: f64,
    density: f64,
    n_correctors: usize,
    momentum_predictor: bool,
    convection: Convection,
    drag: DragTreatment,
    coupling: PressureVelocityCoupling,
    rhie_chow: bool,
    max_velocity: f64,
    av_kind: ArtificialViscosityKind,
    av_c: f64,
    av_scale: ArtificialViscosityScale,
    av_l_squared: f64,
    p_controls: SolverControls,
    u_controls: SolverControls,
}

/// The coupling face pressure a `face_flux` step leaves for the next (per matrix face:
/// the weight w of the lower cell [-] and the offset o [m²/s²]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CarriedFaces {
    pub face_p_weight: Vec<f64>,
    pub face_p_offset: Vec<f64>,
}

/// Native porous PISO solver on a structured mesh.
#[derive(Debug, Clone)]
pub struct PisoSolver {
    mesh: StructuredMesh,
    boundary: Boundary,
    /// A superficial inlet following a time table (`cfd.inlet_schedule`).
    inlet: Option<crate::cfd::inlet_schedule::InletSchedule>,
    settings: Settings,
    /// Matrix faces = non-baffle internal faces.
    addr: LduAddressing,
    /// Global face index of each matrix face.
    mface: Vec<usize>,
    /// Normal axis of each matrix face.
    maxis: Vec<usize>,
    /// Solved velocity components.
    comps: Vec<usize>,
    volume: f64,
    area: [f64; 3],
    delta: [f64; 3],
    // --- scratch ---
    u_old: Vec<Vector3<f64>>,
    p_old: Vec<f64>,
    phi_old: Vec<f64>,
    side_ub: Vec<Vector3<f64>>,
    side_ic: Vec<Vector3<f64>>,
    side_bc: Vec<Vector3<f64>>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    lower: Vec<f64>,
    source: Vec<Vector3<f64>>,
    a_cell: Vec<f64>,
    rau: Vec<f64>,
    hbya: Vec<Vector3<f64>>,
    grad: Vec<Vector3<f64>>,
    grad_u: Vec<Matrix3<f64>>,
    div_u: Vec<f64>,
    nu_art: Vec<f64>,
    comp_diag: Vec<f64>,
    comp_rhs: Vec<f64>,
    comp_x: Vec<f64>,
    phi_hbya_face: Vec<f64>,
    phi_hbya_side: Vec<f64>,
    /// Face coefficient of the pressure Laplacian per matrix face (s): interpolate(n² rAU),
    /// linear or harmonic by the coupling scheme.
    face_gamma: Vec<f64>,
    /// Face pressure of the coupling gradient per matrix face, p_f = w p_P + (1 − w) p_N + o
    /// (module documentation, "Coupling gradient"): the weight w of the lower cell and the
    /// offset o (m²/s²) of the last completed `face_flux` step; w = ½, o = 0 (linear)
    /// before the first step and under `cell_gradient`.
    face_p_weight: Vec<f64>,
    face_p_offset: Vec<f64>,
    p_diag: Vec<f64>,
    p_off: Vec<f64>,
    p_rhs: Vec<f64>,
    side_gamma: Vec<f64>,
    pcg: Pcg,
    bicg: PBiCgStab,
}

impl PisoSolver {
    /// Build a solver from the case sections (validated here).
    pub fn from_case(
        fluid: &FluidSection,
        mesh: &MeshSection,
        cfd: &CfdSection,
    ) -> Result<Self, CfdError> {
        let m = StructuredMesh::from_section(mesh)?;
        Self::new(m, fluid, cfd)
    }

    /// Build a solver on `mesh`; `fluid` and `cfd` are validated (against `mesh`) here.
    pub fn new(
        mesh: StructuredMesh,
        fluid: &FluidSection,
        cfd: &CfdSection,
    ) -> Result<Self, CfdError> {
        fluid.validate()?;
        let mut boundary = Boundary::new(&mesh, cfd, fluid.density)?;
        let inlet = cfd.inlet_schedule.clone();
        if let Some(s) = &inlet {
            boundary.set_superficial(s.face, Vector3::from(s.vector_at(0.0)));
        }
        let av = &cfd.artificial_viscosity;
        let settings = Settings {
            nu: fluid.kinematic_viscosity(),
            density: fluid.density,
            n_correctors: cfd.n_correctors,
            momentum_predictor: cfd.momentum_predictor,
            convection: cfd.convection,
            drag: cfd.drag_treatment,
            coupling: cfd.pressure_velocity_coupling,
            rhie_chow: cfd.rhie_chow,
            max_velocity: cfd.max_velocity,
            av_kind: av.kind,
            av_c: av.c,
            av_scale: av.scale,
            av_l_squared: av.l_squared(),
            p_controls: cfd.solvers.p,
            u_controls: cfd.solvers.u,
        };
        let mut l = Vec::new();
        let mut u = Vec::new();
        let mut mface = Vec::new();
        let mut maxis = Vec::new();
        for f in 0..mesh.n_internal_faces() {
            if boundary.is_blocked(f) {
                continue;
            }
            let (o, n) = mesh.face_cells(f);
            l.push(o);
            u.push(n);
            mface.push(f);
            maxis.push(mesh.face_axis(f));
        }
        let nc = mesh.n_cells();
        let nf = mface.len();
        let ns = boundary.sides().len();
        let addr = LduAddressing::new(nc, l, u);
        let h = mesh.spacing();
        let comps: Vec<usize> = boundary.solved_components().collect();
        Ok(PisoSolver {
            volume: mesh.cell_volume(),
            area: [mesh.face_area(0), mesh.face_area(1), mesh.face_area(2)],
            delta: [1.0 / h.x, 1.0 / h.y, 1.0 / h.z],
            u_old: vec![Vector3::zeros(); nc],
            p_old: vec![0.0; nc],
            phi_old: vec![0.0; mesh.n_faces()],
            side_ub: vec![Vector3::zeros(); ns],
            side_ic: vec![Vector3::zeros(); ns],
            side_bc: vec![Vector3::zeros(); ns],
            diag: vec![0.0; nc],
            upper: vec![0.0; nf],
            lower: vec![0.0; nf],
            source: vec![Vector3::zeros(); nc],
            a_cell: vec![0.0; nc],
            rau: vec![0.0; nc],
            hbya: vec![Vector3::zeros(); nc],
            grad: vec![Vector3::zeros(); nc],
            grad_u: vec![Matrix3::zeros(); nc],
            div_u: vec![0.0; nc],
            nu_art: vec![0.0; nc],
            comp_diag: vec![0.0; nc],
            comp_rhs: vec![0.0; nc],
            comp_x: vec![0.0; nc],
            phi_hbya_face: vec![0.0; nf],
            phi_hbya_side: vec![0.0; ns],
            face_gamma: vec![0.0; nf],
            face_p_weight: vec![0.5; nf],
            face_p_offset: vec![0.0; nf],
            p_diag: vec![0.0; nc],
            p_off: vec![0.0; nf],
            p_rhs: vec![0.0; nc],
            side_gamma: vec![0.0; ns],
            pcg: Pcg::new(&addr, settings.p_controls.preconditioner),
            bicg: PBiCgStab::new(&addr, settings.u_controls.preconditioner),
            mesh,
            boundary,
            inlet,
            settings,
            addr,
            mface,
            maxis,
            comps,
        })
    }

    /// The mesh.
    pub fn mesh(&self) -> &StructuredMesh {
        &self.mesh
    }

    /// The resolved boundary conditions.
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// Fluid density ρ_f (kg/m³) the solver was built with.
    pub fn density(&self) -> f64 {
        self.settings.density
    }

    /// What a step carries to the next besides the [`FlowState`]: the coupling face
    /// pressure of the last `face_flux` step (for checkpoints).
    pub fn carried(&self) -> CarriedFaces {
        CarriedFaces {
            face_p_weight: self.face_p_weight.clone(),
            face_p_offset: self.face_p_offset.clone(),
        }
    }

    /// Put back what [`PisoSolver::carried`] returned (on this mesh).
    pub fn set_carried(&mut self, c: CarriedFaces) -> Result<(), CfdError> {
        if c.face_p_weight.len() != self.face_p_weight.len()
            || c.face_p_offset.len() != self.face_p_offset.len()
        {
            return Err(CfdError::StateSize {
                cells: self.mesh.n_cells(),
                faces: self.mesh.n_faces(),
            });
        }
        self.face_p_weight = c.face_p_weight;
        self.face_p_offset = c.face_p_offset;
        Ok(())
    }

    /// A state with velocity `u` (m/s, per cell; components along empty directions are set
    /// to zero), p = 0, and fluxes consistent with `u`, `porosity` and the boundary
    /// conditions (φ = interpolate(n U)·S inside, the condition's flux on the boundary).
    pub fn initial_state(
        &self,
        u: Vec<Vector3<f64>>,
        porosity: &[f64],
    ) -> Result<FlowState, CfdError> {
        let nc = self.mesh.n_cells();
        check_len("u", u.len(), nc)?;
        check_len("porosity", porosity.len(), nc)?;
        let mut state = FlowState::at_rest(&self.mesh);
        state.u = u;
        for v in state.u.iter_mut() {
            self.zero_empty(v);
        }
        for (mf, &f) in self.mface.iter().enumerate() {
            let (l, r) = (self.addr.lower_addr()[mf], self.addr.upper_addr()[mf]);
            let a = self.maxis[mf];
            state.phi[f] =
                0.5 * (porosity[l] * state.u[l][a] + porosity[r] * state.u[r][a]) * self.area[a];
        }
        for side in self.boundary.sides() {
            if !side.owns_flux() {
                continue;
            }
            let c = side.cell;
            let n = porosity[c];
            state.phi[side.face] = match side.u {
                SideVelocity::Fixed(v) => n * v[side.axis] * side.sign * side.area,
                SideVelocity::Superficial(v) => v[side.axis] * side.sign * side.area,
                SideVelocity::ZeroGradient => n * state.u[c][side.axis] * side.sign * side.area,
                SideVelocity::Slip | SideVelocity::Baffle => 0.0,
            };
        }
        Ok(state)
    }

    /// Advance `state` by one fluid step of length `dt` (s). On error `state` is left as it
    /// was before the call.
    pub fn step(
        &mut self,
        state: &mut FlowState,
        input: &FluidInput,
        dt: f64,
    ) -> Result<StepReport, CfdError> {
        if !state.fits(&self.mesh) {
            return Err(CfdError::StateSize {
                cells: self.mesh.n_cells(),
                faces: self.mesh.n_faces(),
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CfdError::InvalidTimeStep { dt });
        }
        self.check_input(input)?;
        if let Some(s) = &self.inlet {
            // u* at the new time of the step (as OpenFOAM's uniformFixedValue).
            let v = Vector3::from(s.vector_at(state.time + dt));
            self.boundary.set_superficial(s.face, v);
        }
        self.u_old.copy_from_slice(&state.u);
        self.p_old.copy_from_slice(&state.p_kin);
        self.phi_old.copy_from_slice(&state.phi);
        match self.advance(state, input, dt) {
            Ok(report) => {
                state.time += dt;
                state.step += 1;
                if self.settings.coupling == PressureVelocityCoupling::FaceFlux {
                    self.update_face_pressure(input, dt);
                }
                Ok(report)
            }
            Err(e) => {
                state.u.copy_from_slice(&self.u_old);
                state.p_kin.copy_from_slice(&self.p_old);
                state.phi.copy_from_slice(&self.phi_old);
                Err(e)
            }
        }
    }

    fn check_input(&self, input: &FluidInput) -> Result<(), CfdError> {
        let nc = self.mesh.n_cells();
        check_len("porosity", input.porosity.len(), nc)?;
        check_len("porosity_old", input.porosity_old.len(), nc)?;
        check_len("ksl", input.ksl.len(), nc)?;
        check_len("particle_velocity", input.particle_velocity.len(), nc)?;
        for c in 0..nc {
            for (field, v) in [
                ("porosity", input.porosity[c]),
                ("porosity_old", input.porosity_old[c]),
            ] {
                if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                    return Err(CfdError::InvalidInput {
                        field,
                        cell: self.mesh.cell_id(c),
                        value: v,
                        allowed: "(0, 1]",
                    });
                }
            }
            let k = input.ksl[c];
            if !(k.is_finite() && k >= 0.0) {
                return Err(CfdError::InvalidInput {
                    field: "ksl",
                    cell: self.mesh.cell_id(c),
                    value: k,
                    allowed: ">= 0 (finite)",
                });
            }
            let up = input.particle_velocity[c];
            if let Some(v) = up.iter().find(|v| !v.is_finite()) {
                return Err(CfdError::InvalidInput {
                    field: "particle_velocity",
                    cell: self.mesh.cell_id(c),
                    value: *v,
                    allowed: "finite",
                });
            }
        }
        Ok(())
    }

    fn advance(
        &mut self,
        state: &mut FlowState,
        input: &FluidInput,
        dt: f64,
    ) -> Result<StepReport, CfdError> {
        let mut report = StepReport {
            max_courant: self.max_courant(state, input.porosity, dt),
            p_converged: true,
            u_converged: true,
            ..StepReport::default()
        };
        let step = state.step + 1;
        self.update_side_velocity(&state.u, input.porosity);
        self.assemble_momentum(state, input, dt);

        if self.settings.momentum_predictor {
            self.pressure_gradient_kin(&state.p_kin);
            let v = self.volume;
            for ci in 0..self.comps.len() {
                let c = self.comps[ci];
                self.comp_diag.copy_from_slice(&self.diag);
                for cell in 0..self.source.len() {
                    self.comp_rhs[cell] =
                        self.source[cell][c] - input.porosity[cell] * v * self.grad[cell][c];
                    self.comp_x[cell] = state.u[cell][c];
                }
                for (s, side) in self.boundary.sides().iter().enumerate() {
                    self.comp_diag[side.cell] += self.side_ic[s][c];
                    self.comp_rhs[side.cell] += self.side_bc[s][c];
                }
                let m = LduMatrix {
                    addr: &self.addr,
                    diag: &self.comp_diag,
                    upper: &self.upper,
                    lower: &self.lower,
                };
                let perf = self.bicg.solve(
                    &m,
                    &mut self.comp_x,
                    &self.comp_rhs,
                    &self.settings.u_controls,
                );
                report.u_iterations = report.u_iterations.max(perf.iterations);
                report.u_initial_residual = report.u_initial_residual.max(perf.initial_residual);
                report.u_final_residual = report.u_final_residual.max(perf.final_residual);
                report.u_converged &= perf.converged;
                for cell in 0..self.source.len() {
                    state.u[cell][c] = self.comp_x[cell];
                }
            }
            self.update_side_velocity(&state.u, input.porosity);
        }

        // A = (diag + cmptAv(internalCoeffs))/V, rAU = 1/A (OpenFOAM fvMatrix::A()).
        self.a_cell.copy_from_slice(&self.diag);
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let ic = &self.side_ic[s];
            self.a_cell[side.cell] += (ic.x + ic.y + ic.z) / 3.0;
        }
        for c in 0..self.rau.len() {
            self.rau[c] = self.volume / self.a_cell[c];
        }

        for corr in 0..self.settings.n_correctors {
            self.compute_hbya(&state.u);
            self.compute_phi_hbya(input, dt);
            let perf = self.solve_pressure(state, input, dt);
            report.p_iterations += perf.iterations;
            if corr == 0 {
                report.p_initial_residual = perf.initial_residual;
            }
            report.p_final_residual = perf.final_residual;
            report.p_converged &= perf.converged;
            self.correct_flux(state);
            let (local, global) = self.continuity_errors(&state.phi, input, dt);
            report.continuity_error = local;
            report.continuity_error_global = global;
            match self.settings.coupling {
                PressureVelocityCoupling::FaceFlux => {
                    self.reconstruct_velocity(state, input.porosity);
                }
                PressureVelocityCoupling::CellGradient => {
                    self.pressure_gradient_kin(&state.p_kin);
                    for c in 0..state.u.len() {
                        let mut v = self.hbya[c] - self.grad[c] * (self.rau[c] * input.porosity[c]);
                        self.zero_empty(&mut v);
                        state.u[c] = v;
                    }
                }
            }
            self.update_side_velocity(&state.u, input.porosity);
        }
        // Divergence: the end-of-step fields only (see `check_velocity`).
        self.check_velocity(&state.u, step)?;
        self.check_pressure(&state.p_kin, step)?;
        Ok(report)
    }

    /// U = reconstruct(φ)/n (OpenFOAM `fvc::reconstruct`): on the Cartesian mesh the
    /// component along axis a is the mean of the fluxes through the cell's two a-faces
    /// (in the +a direction) over 2|S_a| n_P; baffle sides carry φ = 0; zero along empty
    /// directions. m/s.
    fn reconstruct_velocity(&self, state: &mut FlowState, n: &[f64]) {
        for v in state.u.iter_mut() {
            *v = Vector3::zeros();
        }
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let a = self.maxis[mf];
            let f = state.phi[self.mface[mf]];
            state.u[l[mf]][a] += f;
            state.u[r[mf]][a] += f;
        }
        for side in self.boundary.sides() {
            if side.owns_flux() {
                state.u[side.cell][side.axis] += state.phi[side.face] * side.sign;
            }
        }
        for c in 0..state.u.len() {
            for a in 0..3 {
                state.u[c][a] = if self.boundary.is_empty_axis(a) {
                    0.0
                } else {
                    state.u[c][a] / (2.0 * self.area[a]) / n[c]
                };
            }
        }
    }

    fn zero_empty(&self, v: &mut Vector3<f64>) {
        for a in 0..3 {
            if self.boundary.is_empty_axis(a) {
                v[a] = 0.0;
            }
        }
    }

    fn max_courant(&self, state: &FlowState, n: &[f64], dt: f64) -> f64 {
        let mut co: f64 = 0.0;
        for c in 0..self.mesh.n_cells() {
            let s: f64 = self
                .mesh
                .cell_faces(c)
                .iter()
                .map(|f| state.phi[*f].abs())
                .sum();
            co = co.max(0.5 * s * dt / (n[c] * self.volume));
        }
        co
    }

    fn update_side_velocity(&mut self, u: &[Vector3<f64>], n: &[f64]) {
        for (s, side) in self.boundary.sides().iter().enumerate() {
            self.side_ub[s] = side.velocity_value(&u[side.cell], n[side.cell]);
        }
    }

    /// Gauss gradient and divergence of U (with the current side values) into
    /// `grad_u` (∂_i U_j at (i, j)) and `div_u`.
    fn velocity_gradient(&mut self, u: &[Vector3<f64>]) {
        for g in self.grad_u.iter_mut() {
            *g = Matrix3::zeros();
        }
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let a = self.maxis[mf];
            let uf = (u[l[mf]] + u[r[mf]]) * (0.5 * self.area[a]);
            for j in 0..3 {
                self.grad_u[l[mf]][(a, j)] += uf[j];
                self.grad_u[r[mf]][(a, j)] -= uf[j];
            }
        }
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let ub = self.side_ub[s];
            for j in 0..3 {
                self.grad_u[side.cell][(side.axis, j)] += side.sign * side.area * ub[j];
            }
        }
        for c in 0..self.grad_u.len() {
            self.grad_u[c] /= self.volume;
            self.div_u[c] = self.grad_u[c].trace();
        }
    }

    fn assemble_momentum(&mut self, state: &FlowState, input: &FluidInput, dt: f64) {
        let v = self.volume;
        let nu = self.settings.nu;
        // Artificial viscosity fields from the start-of-step velocity (state.u = Uᵒ here,
        // and side_ub holds its boundary values).
        let av = self.settings.av_kind;
        let needs_grad = av == ArtificialViscosityKind::Explicit
            || (av == ArtificialViscosityKind::ImplicitLaplacian
                && self.settings.av_scale == ArtificialViscosityScale::AbsDivU);
        if needs_grad {
            self.velocity_gradient(&state.u);
        }
        for c in 0..self.nu_art.len() {
            self.nu_art[c] = match (av, self.settings.av_scale) {
                (
                    ArtificialViscosityKind::ImplicitLaplacian,
                    ArtificialViscosityScale::Constant,
                ) => self.settings.av_c,
                (ArtificialViscosityKind::ImplicitLaplacian, ArtificialViscosityScale::AbsDivU) => {
                    self.settings.av_c * self.div_u[c].abs()
                }
                _ => 0.0,
            };
        }
        let u_old = &self.u_old;
        // Cell terms. Euler ddt(n, U): (n U − nᵒ Uᵒ) V/Δt (SPEC §1.3, §2.1 Eq. 3.A.1; m⁴/s²
        // per unit U). Drag f_P = Ksl (Ū_p − U), Ksl = β/ρ_f in 1/s (SPEC §1.3, §1.6).
        for c in 0..self.diag.len() {
            let n = input.porosity[c];
            let n0 = input.porosity_old[c];
            let k = input.ksl[c];
            self.diag[c] = n * v / dt;
            self.source[c] = u_old[c] * (n0 * v / dt);
            match self.settings.drag {
                DragTreatment::Implicit => {
                    self.diag[c] += k * v;
                    self.source[c] += input.particle_velocity[c] * (k * v);
                }
                DragTreatment::Explicit => {
                    self.source[c] += (input.particle_velocity[c] - u_old[c]) * (k * v);
                }
            }
        }
        // Face terms: convection div(φᵒ, U) with the superficial flux φ (m³/s, SPEC §1.7,
        // §2.1) and −laplacian(ν + ν_art, U), ν = μ/ρ_f in m²/s (SPEC §1.3, §1.8).
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, n) = (l[mf], r[mf]);
            let a = self.maxis[mf];
            let flux = state.phi[self.mface[mf]];
            let w = match self.settings.convection {
                Convection::Upwind => {
                    if flux >= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                }
                Convection::Linear => 0.5,
            };
            let gamma = nu + 0.5 * (self.nu_art[o] + self.nu_art[n]);
            let d = gamma * self.area[a] * self.delta[a];
            let lower = -w * flux;
            let upper = lower + flux;
            self.lower[mf] = lower - d;
            self.upper[mf] = upper - d;
            self.diag[o] += -lower + d;
            self.diag[n] += -upper + d;
        }
        // Boundary terms (OpenFOAM internalCoeffs / boundaryCoeffs per component).
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let flux = if side.owns_flux() {
                state.phi[side.face]
            } else {
                0.0
            };
            let gamma = nu + self.nu_art[side.cell];
            let d = gamma * side.area * side.delta;
            let ub = self.side_ub[s];
            let mut ic = Vector3::zeros();
            let mut bc = Vector3::zeros();
            for c in 0..3 {
                if side.component_fixed(c) {
                    bc[c] = -flux * ub[c] + d * ub[c];
                    ic[c] = d;
                } else {
                    ic[c] = flux;
                }
            }
            self.side_ic[s] = ic;
            self.side_bc[s] = bc;
        }
        // Explicit artificial viscosity: source −= Σ_f S_f·Q_f (SPEC §1.8, Eq. 6.36 [R]).
        if av == ArtificialViscosityKind::Explicit {
            let l2 = self.settings.av_l_squared;
            // Q per cell, kept in grad_u.
            for c in 0..self.grad_u.len() {
                let div = self.div_u[c];
                self.grad_u[c] = if div < 0.0 {
                    (self.grad_u[c] - Matrix3::identity() * (div / 3.0)) * (l2 * div)
                } else {
                    Matrix3::zeros()
                };
            }
            for mf in 0..self.mface.len() {
                let (o, n) = (l[mf], r[mf]);
                let a = self.maxis[mf];
                let qf = (self.grad_u[o] + self.grad_u[n]) * 0.5;
                let sq: Vector3<f64> = qf.row(a).transpose() * self.area[a];
                self.source[o] -= sq;
                self.source[n] += sq;
            }
            for side in self.boundary.sides() {
                let q = self.grad_u[side.cell];
                let sq: Vector3<f64> = q.row(side.axis).transpose() * (side.sign * side.area);
                self.source[side.cell] -= sq;
            }
        }
    }

    /// HbyA = H/A with H = (b + boundary source + (cmptAv(ic) − ic)∘U_P − Σ a_N U_N)
    /// (OpenFOAM fvMatrix::H()).
    fn compute_hbya(&mut self, u: &[Vector3<f64>]) {
        self.hbya.copy_from_slice(&self.source);
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, n) = (l[mf], r[mf]);
            self.hbya[o] -= u[n] * self.upper[mf];
            self.hbya[n] -= u[o] * self.lower[mf];
        }
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let ic = self.side_ic[s];
            let av = (ic.x + ic.y + ic.z) / 3.0;
            let up = u[side.cell];
            self.hbya[side.cell] += self.side_bc[s]
                + Vector3::new((av - ic.x) * up.x, (av - ic.y) * up.y, (av - ic.z) * up.z);
        }
        for c in 0..self.hbya.len() {
            let mut h = self.hbya[c] / self.a_cell[c];
            for a in 0..3 {
                if self.boundary.is_empty_axis(a) {
                    h[a] = 0.0;
                }
            }
            self.hbya[c] = h;
        }
    }

    /// φ_HbyA per matrix face and boundary side, and the face coefficient C_f of the
    /// pressure Laplacian (module documentation; m³/s and s).
    fn compute_phi_hbya(&mut self, input: &FluidInput, dt: f64) {
        let n = input.porosity;
        let n0 = input.porosity_old;
        let face_flux = self.settings.coupling == PressureVelocityCoupling::FaceFlux;
        let rhie_chow = self.settings.rhie_chow && !face_flux;
        // Face-flux form: H/n without its time-derivative part nᵒUᵒ/(n Δt) (m/s²); that part
        // is carried by the old face flux instead.
        let h_rest = |c: usize, a: usize| {
            self.hbya[c][a] / (n[c] * self.rau[c]) - n0[c] * self.u_old[c][a] / (n[c] * dt)
        };
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, nb) = (l[mf], r[mf]);
            let a = self.maxis[mf];
            let f = self.mface[mf];
            let (co, cn) = (n[o] * n[o] * self.rau[o], n[nb] * n[nb] * self.rau[nb]);
            let mut phi = if face_flux {
                // C_f = 1/interpolate(1/(n² rAU)) (s);
                // φ_HbyA = C_f [interpolate(H/n − nᵒUᵒ/(n Δt))·S + interpolate(1/n) φᵒ/Δt].
                let gamma = 1.0 / (0.5 * (1.0 / co + 1.0 / cn));
                self.face_gamma[mf] = gamma;
                let h = 0.5 * (h_rest(o, a) + h_rest(nb, a));
                gamma * (h * self.area[a] + 0.5 * (1.0 / n[o] + 1.0 / n[nb]) * self.phi_old[f] / dt)
            } else {
                self.face_gamma[mf] = 0.5 * (co + cn);
                0.5 * (n[o] * self.hbya[o][a] + n[nb] * self.hbya[nb][a]) * self.area[a]
            };
            if rhie_chow {
                let phi0 = self.phi_old[f];
                let corr = phi0
                    - 0.5 * (n0[o] * self.u_old[o][a] + n0[nb] * self.u_old[nb][a]) * self.area[a];
                let coeff = 1.0 - (corr.abs() / (phi0.abs() + DDT_COUPLING_SMALL)).min(1.0);
                let nrau = 0.5 * (n[o] * self.rau[o] + n[nb] * self.rau[nb]);
                phi += coeff * nrau / dt * corr;
            }
            self.phi_hbya_face[mf] = phi;
        }
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let c = side.cell;
            let sa = side.sign * side.area;
            self.phi_hbya_side[s] = match side.u {
                SideVelocity::Fixed(v) => n[c] * v[side.axis] * sa,
                SideVelocity::Superficial(v) => v[side.axis] * sa,
                SideVelocity::ZeroGradient if face_flux => {
                    // The face values are the cell's (n, rAU, H and Uᵒ zero gradient).
                    let gamma = n[c] * n[c] * self.rau[c];
                    gamma * (h_rest(c, side.axis) * sa + self.phi_old[side.face] / (n[c] * dt))
                }
                // No ddtCorr on a boundary side (module documentation).
                SideVelocity::ZeroGradient => n[c] * self.hbya[c][side.axis] * sa,
                SideVelocity::Slip | SideVelocity::Baffle => 0.0,
            };
        }
    }

    /// Assemble and solve −laplacian(interpolate(n² rAU), p̃) = −(div φ_HbyA + (n − nᵒ)/Δt)
    /// (SPEC §2.2 Eq. 3.A.10 / 3.A.21, continuity SPEC §1.2 Eq. 3.1; the negated form is
    /// symmetric positive definite). p̃ in m²/s², rAU in s, fluxes in m³/s.
    fn solve_pressure(
        &mut self,
        state: &mut FlowState,
        input: &FluidInput,
        dt: f64,
    ) -> super::linear_solver::SolverPerformance {
        let n = input.porosity;
        let v = self.volume;
        for c in 0..self.p_diag.len() {
            self.p_diag[c] = 0.0;
            self.p_rhs[c] = -v * (n[c] - input.porosity_old[c]) / dt;
        }
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, nb) = (l[mf], r[mf]);
            let a = self.maxis[mf];
            let coef = self.face_gamma[mf] * self.area[a] * self.delta[a];
            self.p_off[mf] = -coef;
            self.p_diag[o] += coef;
            self.p_diag[nb] += coef;
            let phi = self.phi_hbya_face[mf];
            self.p_rhs[o] -= phi;
            self.p_rhs[nb] += phi;
        }
        for (s, side) in self.boundary.sides().iter().enumerate() {
            let c = side.cell;
            self.p_rhs[c] -= self.phi_hbya_side[s];
            if let SidePressure::Fixed(pb) = side.p {
                let coef = n[c] * n[c] * self.rau[c] * side.area * side.delta;
                self.side_gamma[s] = coef;
                self.p_diag[c] += coef;
                self.p_rhs[c] += coef * pb;
            } else {
                self.side_gamma[s] = 0.0;
            }
        }
        let m = LduMatrix {
            addr: &self.addr,
            diag: &self.p_diag,
            upper: &self.p_off,
            lower: &self.p_off,
        };
        self.pcg
            .solve(&m, &mut state.p_kin, &self.p_rhs, &self.settings.p_controls)
    }

    /// φ = φ_HbyA − pEqn.flux().
    fn correct_flux(&self, state: &mut FlowState) {
        let p = &state.p_kin;
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, nb) = (l[mf], r[mf]);
            // p_off = −γ|S|δ, so −pEqn.flux = p_off·(p_N − p_P).
            state.phi[self.mface[mf]] = self.phi_hbya_face[mf] + self.p_off[mf] * (p[nb] - p[o]);
        }
        for (s, side) in self.boundary.sides().iter().enumerate() {
            if !side.owns_flux() {
                continue;
            }
            let c = side.cell;
            state.phi[side.face] = match side.p {
                SidePressure::Fixed(pb) => self.phi_hbya_side[s] - self.side_gamma[s] * (pb - p[c]),
                SidePressure::ZeroGradient => self.phi_hbya_side[s],
            };
        }
    }

    /// (sum local, global) continuity errors of `phi`.
    fn continuity_errors(&mut self, phi: &[f64], input: &FluidInput, dt: f64) -> (f64, f64) {
        let res = &mut self.comp_rhs;
        for c in 0..res.len() {
            res[c] = self.volume * (input.porosity[c] - input.porosity_old[c]) / dt;
        }
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let f = phi[self.mface[mf]];
            res[l[mf]] += f;
            res[r[mf]] -= f;
        }
        for side in self.boundary.sides() {
            if side.owns_flux() {
                res[side.cell] += phi[side.face];
            }
        }
        let total = self.volume * res.len() as f64;
        let local: f64 = res.iter().map(|x| x.abs()).sum();
        let global: f64 = res.iter().sum();
        (dt * local / total, dt * global / total)
    }

    /// Gauss gradient of the kinematic pressure (linear face values) into `self.grad`.
    fn pressure_gradient_kin(&mut self, p: &[f64]) {
        let mut grad = std::mem::take(&mut self.grad);
        self.gauss_pressure_gradient(p, false, 1.0, &mut grad);
        self.grad = grad;
    }

    /// Weights and offsets of the face pressures of the coupling gradient from the last
    /// corrector of a `face_flux` step (module documentation, "Coupling gradient"):
    /// w = C_P/(C_P + C_N), o = (Δ/2)(C_P x_P − C_N x_N)/(C_P + C_N), with C = n² rAU (s) and
    /// x = (H/n − nᵒUᵒ/(n Δt))·ŝ + φᵒ/(n Δt |S|) (m/s², ŝ the face normal) of each cell.
    fn update_face_pressure(&mut self, input: &FluidInput, dt: f64) {
        let n = input.porosity;
        let n0 = input.porosity_old;
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, nb) = (l[mf], r[mf]);
            let a = self.maxis[mf];
            let phi0 = self.phi_old[self.mface[mf]] / (dt * self.area[a]);
            let x = |c: usize| {
                self.hbya[c][a] / (n[c] * self.rau[c]) - n0[c] * self.u_old[c][a] / (n[c] * dt)
                    + phi0 / n[c]
            };
            let (co, cn) = (n[o] * n[o] * self.rau[o], n[nb] * n[nb] * self.rau[nb]);
            let half = 0.5 / self.delta[a];
            self.face_p_weight[mf] = co / (co + cn);
            self.face_p_offset[mf] = half * (co * x(o) - cn * x(nb)) / (co + cn);
        }
    }

    /// Gauss gradient (1/V) Σ_f p_f S_f of `p` times `scale`. Internal face values: linear,
    /// (p_P + p_N)/2, if not `coupling`, else the coupling face pressure
    /// w p_P + (1 − w) p_N + o of the last step. Boundary faces: the condition's value.
    fn gauss_pressure_gradient(
        &self,
        p: &[f64],
        coupling: bool,
        scale: f64,
        out: &mut [Vector3<f64>],
    ) {
        for g in out.iter_mut() {
            *g = Vector3::zeros();
        }
        let (l, r) = (self.addr.lower_addr(), self.addr.upper_addr());
        for mf in 0..self.mface.len() {
            let (o, nb) = (l[mf], r[mf]);
            let a = self.maxis[mf];
            let pf = if coupling {
                let w = self.face_p_weight[mf];
                w * p[o] + (1.0 - w) * p[nb] + self.face_p_offset[mf]
            } else {
                0.5 * (p[o] + p[nb])
            } * self.area[a];
            out[o][a] += pf;
            out[nb][a] -= pf;
        }
        for side in self.boundary.sides() {
            let c = side.cell;
            out[c][side.axis] += side.pressure_value(p[c]) * side.sign * side.area;
        }
        let k = scale / self.volume;
        for g in out.iter_mut() {
            *g *= k;
        }
    }

    /// Cell-centred Gauss gradient of the excess pressure in Pa/m handed to the coupling,
    /// using the boundary values of the pressure conditions (fixed value, or the cell value
    /// on zero-gradient and baffle sides); zero along empty directions. Internal face
    /// pressures (module documentation, "Coupling gradient"): under `face_flux` the face
    /// pressure of flux continuity of the last step (`state` is the state that step left);
    /// linear (p_P + p_N)/2 under `cell_gradient` and before the first step. `out` is
    /// resized to the cell count.
    pub fn pressure_gradient_pa(&self, state: &FlowState, out: &mut Vec<Vector3<f64>>) {
        out.resize(self.mesh.n_cells(), Vector3::zeros());
        self.gauss_pressure_gradient(&state.p_kin, true, self.settings.density, out);
    }

    /// Net outward volumetric flux (m³/s) through patch `name` (box face, part or baffle).
    pub fn patch_flux(&self, state: &FlowState, name: &str) -> Option<f64> {
        let id = self.boundary.patch_id(name)?;
        Some(
            self.boundary
                .sides()
                .iter()
                .filter(|s| s.patch == id && s.owns_flux())
                .map(|s| state.phi[s.face])
                .sum(),
        )
    }

    /// Area-weighted mean face value of the excess pressure (Pa) on patch `name`: the fixed
    /// value, or the adjacent cell value on zero-gradient sides (OpenFOAM's patch value).
    pub fn patch_pressure_pa(&self, state: &FlowState, name: &str) -> Option<f64> {
        let id = self.boundary.patch_id(name)?;
        let (mut s, mut a) = (0.0, 0.0);
        for side in self.boundary.sides().iter().filter(|s| s.patch == id) {
            s += side.pressure_value(state.p_kin[side.cell]) * side.area;
            a += side.area;
        }
        (a > 0.0).then(|| s / a * self.settings.density)
    }

    /// Boundary sides belonging to patch `name`.
    pub fn patch_sides<'a>(&'a self, name: &str) -> impl Iterator<Item = &'a Side> + 'a {
        let id = self.boundary.patch_id(name);
        self.boundary
            .sides()
            .iter()
            .filter(move |s| Some(s.patch) == id)
    }

    /// Divergence of the end-of-step velocity: the first cell (by index) with |U| NaN or
    /// above `cfd.max_velocity`, then (`check_pressure`) the first with a non-finite p. Only
    /// the fields the step hands back are checked, in this order, as the OpenFOAM backend
    /// checks the fields of porousIcoFoam's OUTPUT frame, so that both solvers name the same
    /// step and cell. The predictor's velocity is an intermediate field (under `face_flux` it
    /// enters the step only through H, and with explicit drag it can exceed the limit a step
    /// before the corrected velocity does), and so are the fields of the earlier correctors.
    fn check_velocity(&self, u: &[Vector3<f64>], step: u64) -> Result<(), CfdError> {
        let lim = self.settings.max_velocity;
        for (c, v) in u.iter().enumerate() {
            let m = v.norm();
            if m.is_nan() || m > lim {
                let value = v.iter().copied().find(|x| !x.is_finite()).unwrap_or(m);
                return Err(CfdError::Diverged {
                    step,
                    cell: self.mesh.cell_id(c),
                    field: "U",
                    value,
                });
            }
        }
        Ok(())
    }

    fn check_pressure(&self, p: &[f64], step: u64) -> Result<(), CfdError> {
        if let Some(c) = p.iter().position(|x| !x.is_finite()) {
            return Err(CfdError::Diverged {
                step,
                cell: self.mesh.cell_id(c),
                field: "p",
                value: p[c] * self.settings.density,
            });
        }
        Ok(())
    }

    /// Cell identification for messages.
    pub fn cell_id(&self, c: usize) -> CellId {
        self.mesh.cell_id(c)
    }
}

fn check_len(field: &'static str, got: usize, expected: usize) -> Result<(), CfdError> {
    if got == expected {
        Ok(())
    } else {
        Err(CfdError::InputSize {
            field,
            expected,
            got,
        })
    }
}
