//! The fluid solver state as plain data.
//!
//! [`FlowState`] is everything that carries over from one fluid step to the next; the
//! solver itself holds only scratch buffers. It (de)serialises with serde; with a format
//! that round-trips f64 exactly (TOML, binary formats, or serde_json with its
//! `float_roundtrip` feature) a checkpoint restores the run bitwise.
//! A new transported quantity would be added here as another per-cell vector.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::mesh::StructuredMesh;

/// State of the porous PISO solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlowState {
    /// Interstitial fluid velocity U per cell (m/s).
    pub u: Vec<Vector3<f64>>,
    /// Kinematic excess pressure p̃ = p/ρ_f per cell (m²/s², SPEC §1.3).
    pub p_kin: Vec<f64>,
    /// Superficial volumetric flux φ = (nU)_f·S_f per face (m³/s), internal faces then
    /// boundary faces in the numbering of [`StructuredMesh`]. Empty-patch and baffle faces
    /// carry 0.
    pub phi: Vec<f64>,
    /// Fluid time (s).
    pub time: f64,
    /// Number of completed fluid steps.
    pub step: u64,
}

impl FlowState {
    /// Fluid at rest: U = 0, p = 0, φ = 0, t = 0. (For a case with a prescribed inlet, use
    /// `PisoSolver::initial_state` to get boundary fluxes consistent with the conditions.)
    pub fn at_rest(mesh: &StructuredMesh) -> Self {
        FlowState {
            u: vec![Vector3::zeros(); mesh.n_cells()],
            p_kin: vec![0.0; mesh.n_cells()],
            phi: vec![0.0; mesh.n_faces()],
            time: 0.0,
            step: 0,
        }
    }

    /// Interstitial velocity per cell (m/s).
    pub fn velocity(&self) -> &[Vector3<f64>] {
        &self.u
    }

    /// Excess pressure of cell `c` in Pa.
    pub fn pressure_pa_at(&self, c: usize, density: f64) -> f64 {
        self.p_kin[c] * density
    }

    /// Fill `out` with the excess pressure per cell in Pa (p = ρ_f p̃).
    pub fn pressure_pa(&self, density: f64, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.p_kin.iter().map(|p| p * density));
    }

    /// Whether the vectors have the sizes `mesh` requires.
    pub fn fits(&self, mesh: &StructuredMesh) -> bool {
        self.u.len() == mesh.n_cells()
            && self.p_kin.len() == mesh.n_cells()
            && self.phi.len() == mesh.n_faces()
    }
}
