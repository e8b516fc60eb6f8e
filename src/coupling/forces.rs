//! Exchange fields per cell and fluid forces per particle (SPEC §1.4–§1.6, Eqs. 3.3, 3.8, 3.9).
//!
//! * Per cell ([`ExchangeFields`]): porosity n, mean particle velocity Ū_p, mean diameter d (from
//!   [`super::porosity`]), the interaction coefficient β evaluated with the cell slip
//!   |Ū_p − U| (SPEC §1.4 Re), β/(1−n), and K_sl = β/ρ_f [1/s]. Cells with no particles have
//!   β = 0 (pure fluid).
//! * Per particle: the fluid force
//!   f_D = [β/(1−n)] (U − u_p) V_p − V_p ∇p        (Eq. 3.9 / 6.9, ∇p of the excess pressure, Pa/m)
//!   with β, n, U, ∇p of the cell containing the centre (`centre` porosity), or, with the
//!   `divided` porosity, the sum over the cells the sphere overlaps of the same force on
//!   the volume V_p,c the cell holds (so that the particles receive exactly the momentum
//!   the cells' source takes from the fluid), and the explicit buoyancy
//!   f_B = −ρ_f V_p g (g the gravity vector). A particle whose centre is outside the mesh gets
//!   f_D = 0 and keeps f_B (SPEC §1.5 [U]).
//! * Momentum source on the fluid (SPEC §1.6): S = (β/ρ_f)(Ū_p − U) [m/s²], returned as the
//!   explicit part K_sl Ū_p and the implicit coefficient K_sl so the solver can treat −K_sl U on
//!   the matrix diagonal.
//!
//! All outputs go into caller buffers; nothing is allocated per call.

use nalgebra::Vector3;

use super::drag::DragLaw;
use super::grid::CellGrid;
use super::porosity::{sphere_box_volume, sphere_volume, CellFields, ParticleView, PorosityModel};
use super::{check_len, CouplingConfig, CouplingError, Fluid};

/// Per-cell exchange fields (one entry per cell).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExchangeFields {
    /// Porosity, mean particle velocity, mean diameter, solid volume.
    pub cells: CellFields,
    /// β [kg m⁻³ s⁻¹] (0 in empty cells).
    pub beta: Vec<f64>,
    /// β/(1−n) [kg m⁻³ s⁻¹] (0 in empty cells).
    pub beta_over_solid: Vec<f64>,
    /// K_sl = β/ρ_f [1/s].
    pub ksl: Vec<f64>,
}

impl ExchangeFields {
    /// Buffers for `n_cells` cells.
    pub fn new(n_cells: usize) -> Self {
        ExchangeFields {
            cells: CellFields::new(n_cells),
            beta: vec![0.0; n_cells],
            beta_over_solid: vec![0.0; n_cells],
            ksl: vec![0.0; n_cells],
        }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.beta.len()
    }
}

impl CouplingConfig {
    /// Bin the particles and evaluate β per cell with the cell fluid velocity `fluid_velocity`
    /// (interstitial U, one per cell).
    pub fn exchange_fields(
        &self,
        grid: &CellGrid,
        particles: &ParticleView,
        fluid_velocity: &[Vector3<f64>],
        fluid: &Fluid,
        out: &mut ExchangeFields,
    ) -> Result<(), CouplingError> {
        let nc = grid.n_cells();
        check_len("fluid_velocity", fluid_velocity.len(), nc)?;
        check_len("beta buffer", out.beta.len(), nc)?;
        check_len("beta_over_solid buffer", out.beta_over_solid.len(), nc)?;
        check_len("ksl buffer", out.ksl.len(), nc)?;
        self.porosity
            .compute(grid, particles, self.porosity_floor, &mut out.cells)?;
        for (c, u_c) in fluid_velocity.iter().enumerate() {
            if out.cells.occupied(c) {
                let n = out.cells.porosity[c];
                let d = out.cells.mean_diameter[c];
                let slip = (out.cells.mean_velocity[c] - u_c).norm();
                let bos = self.drag.beta_over_solid_fraction(n, d, slip, fluid);
                out.beta_over_solid[c] = bos;
                out.beta[c] = (1.0 - n) * bos;
            } else {
                out.beta_over_solid[c] = 0.0;
                out.beta[c] = 0.0;
            }
            out.ksl[c] = out.beta[c] / fluid.density;
        }
        Ok(())
    }

    /// Fluid force f_D (Eq. 3.9) and buoyancy f_B on every particle. `grad_p` is the cell-centred
    /// gradient of the excess pressure [Pa/m]; `gravity` the gravity vector [m/s²].
    #[allow(clippy::too_many_arguments)]
    pub fn particle_forces(
        &self,
        grid: &CellGrid,
        particles: &ParticleView,
        fields: &ExchangeFields,
        fluid_velocity: &[Vector3<f64>],
        grad_p: &[Vector3<f64>],
        fluid: &Fluid,
        gravity: &Vector3<f64>,
        drag_out: &mut [Vector3<f64>],
        buoyancy_out: &mut [Vector3<f64>],
    ) -> Result<(), CouplingError> {
        particles.check()?;
        let nc = grid.n_cells();
        let np = particles.len();
        check_len("fluid_velocity", fluid_velocity.len(), nc)?;
        check_len("grad_p", grad_p.len(), nc)?;
        check_len("exchange fields", fields.n_cells(), nc)?;
        check_len("drag_out", drag_out.len(), np)?;
        check_len("buoyancy_out", buoyancy_out.len(), np)?;
        let cell_force = |c: usize, v: f64, u_p: &Vector3<f64>| {
            fields.beta_over_solid[c] * v * (fluid_velocity[c] - u_p) - v * grad_p[c]
        };
        for p in 0..np {
            let (x, u_p, r) = (
                particles.positions[p],
                particles.velocities[p],
                particles.radii[p],
            );
            let vp = sphere_volume(r);
            buoyancy_out[p] = -fluid.density * vp * gravity;
            drag_out[p] = match self.porosity {
                PorosityModel::Centre => match grid.cell_of(&x) {
                    Some(c) => cell_force(c, vp, &u_p),
                    None => Vector3::zeros(),
                },
                // The force of each cell on the part of the sphere it holds, with the
                // volumes of the porosity: the particles receive exactly what the cells'
                // momentum source takes from the fluid.
                PorosityModel::Divided => {
                    let mut f = Vector3::zeros();
                    for k in grid.axis_range(2, x.z - r, x.z + r) {
                        for j in grid.axis_range(1, x.y - r, x.y + r) {
                            for i in grid.axis_range(0, x.x - r, x.x + r) {
                                let (lo, hi) = grid.bounds_ijk([i, j, k]);
                                let vc = sphere_box_volume(&x, r, &lo, &hi);
                                if vc > 0.0 {
                                    f += cell_force(grid.index(i, j, k), vc, &u_p);
                                }
                            }
                        }
                    }
                    f
                }
            };
        }
        Ok(())
    }
}

/// Momentum source on the fluid per cell (SPEC §1.6): `explicit` = K_sl Ū_p [m/s²] and
/// `implicit` = K_sl [1/s], so that S = explicit − implicit · U.
pub fn momentum_source(
    fields: &ExchangeFields,
    explicit: &mut [Vector3<f64>],
    implicit: &mut [f64],
) -> Result<(), CouplingError> {
    let nc = fields.n_cells();
    check_len("explicit source buffer", explicit.len(), nc)?;
    check_len("implicit source buffer", implicit.len(), nc)?;
    for c in 0..nc {
        implicit[c] = fields.ksl[c];
        explicit[c] = fields.ksl[c] * fields.cells.mean_velocity[c];
    }
    Ok(())
}
