//! The native porous PISO solver (`crate::cfd`) behind [`CfdBackend`].

use nalgebra::Vector3;

use super::{BackendError, CellLayout, CfdBackend, FluidInput, FluidOutput};
use crate::case::fluid::{CfdSection, FluidSection, MeshSection};
use crate::cfd::{CfdError, FlowState, PisoSolver};

/// Native fluid engine: solver scratch, the flow state and the output buffers.
pub struct NativeCfd {
    solver: PisoSolver,
    state: FlowState,
    layout: CellLayout,
    out: FluidOutput,
    /// `cfd.max_velocity` [m/s], for divergence reports.
    max_velocity: f64,
}

impl NativeCfd {
    /// A fluid at rest (U = 0, p = 0) on the case mesh.
    pub fn new(
        fluid: &FluidSection,
        mesh: &MeshSection,
        cfd: &CfdSection,
    ) -> Result<Self, CfdError> {
        let solver = PisoSolver::from_case(fluid, mesh, cfd)?;
        let m = solver.mesh();
        let nc = m.n_cells();
        let state = solver.initial_state(vec![Vector3::zeros(); nc], &vec![1.0; nc])?;
        let layout = CellLayout {
            origin: m.origin(),
            spacing: m.spacing(),
            dims: m.cells(),
        };
        Ok(NativeCfd {
            solver,
            state,
            layout,
            max_velocity: cfd.max_velocity,
            out: FluidOutput {
                velocity: vec![Vector3::zeros(); nc],
                pressure: vec![0.0; nc],
                pressure_gradient: vec![Vector3::zeros(); nc],
                continuity_error: 0.0,
                max_courant: 0.0,
            },
        })
    }

    /// The solver state (for checkpoints and tests).
    pub fn state(&self) -> &FlowState {
        &self.state
    }
}

impl CfdBackend for NativeCfd {
    fn name(&self) -> &'static str {
        "native"
    }

    fn layout(&self) -> &CellLayout {
        &self.layout
    }

    fn step(&mut self, input: &FluidInput<'_>) -> Result<&FluidOutput, BackendError> {
        let fi = crate::cfd::FluidInput {
            porosity: input.porosity,
            porosity_old: input.porosity_old,
            ksl: input.ksl,
            particle_velocity: input.particle_velocity,
        };
        let report = self
            .solver
            .step(&mut self.state, &fi, input.dt)
            .map_err(|e| match e {
                // The step is reported by the caller; the detail names field and cell.
                CfdError::Diverged {
                    cell, field, value, ..
                } => BackendError::Diverged {
                    step: input.step,
                    detail: match field {
                        "U" if value.is_finite() => format!(
                            "|U| = {value:e} m/s above cfd.max_velocity = {:e} m/s in {cell}",
                            self.max_velocity
                        ),
                        "U" => format!("a U component is {value} in {cell}"),
                        "p" => format!("p = {value} Pa in {cell}"),
                        other => format!("{other} = {value} in {cell}"),
                    },
                },
                other => BackendError::Other(format!("native fluid solver: {other}")),
            })?;
        let rho = self.solver.density();
        self.out.velocity.copy_from_slice(self.state.velocity());
        self.state.pressure_pa(rho, &mut self.out.pressure);
        self.solver
            .pressure_gradient_pa(&self.state, &mut self.out.pressure_gradient);
        self.out.continuity_error = report.continuity_error;
        self.out.max_courant = report.max_courant;
        Ok(&self.out)
    }

    fn finish(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn save_state(&mut self) -> Result<Vec<u8>, BackendError> {
        rmp_serde::to_vec(&(&self.state, self.solver.carried()))
            .map_err(|e| BackendError::Other(format!("native fluid state: {e}")))
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), BackendError> {
        let bad = |e: String| BackendError::Other(format!("native fluid state: {e}"));
        let (flow, carried): (FlowState, crate::cfd::piso::CarriedFaces) =
            rmp_serde::from_slice(state).map_err(|e| bad(e.to_string()))?;
        if !flow.fits(self.solver.mesh()) {
            return Err(bad(format!(
                "the checkpointed fields do not fit the mesh of {} cells",
                self.solver.mesh().n_cells()
            )));
        }
        self.solver
            .set_carried(carried)
            .map_err(|e| bad(e.to_string()))?;
        self.state = flow;
        Ok(())
    }
}
