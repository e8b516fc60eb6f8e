//! The per-step data exchange between a DEM engine and a fluid engine, on top of the
//! coupling physics of `crate::coupling` (which exists once and serves every backend
//! combination): particles → cells (n, Ū_p, β, Ksl), fluid → particles (f_D + f_B).
//! Buffers are allocated once; nothing is allocated per exchange.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::backends::{CellLayout, FluidOutput};
use crate::case::CoupledCase;
use crate::coupling::{CellGrid, CouplingConfig, ExchangeFields, Fluid, ParticleView};
use crate::dem::setup::DemSetup;

/// The evolving fields of an [`Exchange`] between two steps (a checkpoint).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExchangeState {
    fields: ExchangeFields,
    porosity_old: Vec<f64>,
    u: Vec<Vector3<f64>>,
    p: Vec<f64>,
    grad_p: Vec<Vector3<f64>>,
    drag: Vec<Vector3<f64>>,
    buoyancy: Vec<Vector3<f64>>,
}

/// Exchange state: the coupling model, the grid, per-cell fields and the last fluid fields.
#[derive(Clone)]
pub struct Exchange {
    cfg: CouplingConfig,
    grid: CellGrid,
    fluid: Fluid,
    gravity: Vector3<f64>,
    fields: ExchangeFields,
    porosity_old: Vec<f64>,
    u: Vec<Vector3<f64>>,
    p: Vec<f64>,
    grad_p: Vec<Vector3<f64>>,
    drag: Vec<Vector3<f64>>,
    buoyancy: Vec<Vector3<f64>>,
}

impl Exchange {
    /// Buffers for the fluid `layout` and the particles of `setup`.
    pub fn new(cc: &CoupledCase, layout: &CellLayout, setup: &DemSetup) -> Self {
        let grid = CellGrid {
            origin: layout.origin,
            spacing: layout.spacing,
            dims: layout.dims,
        };
        let nc = grid.n_cells();
        let np = setup.particles.len();
        Exchange {
            cfg: cc.coupling.config(),
            grid,
            fluid: Fluid {
                density: cc.fluid.density,
                viscosity: cc.fluid.viscosity,
            },
            gravity: setup.gravity,
            fields: ExchangeFields::new(nc),
            porosity_old: vec![1.0; nc],
            u: vec![Vector3::zeros(); nc],
            p: vec![0.0; nc],
            grad_p: vec![Vector3::zeros(); nc],
            drag: vec![Vector3::zeros(); np],
            buoyancy: vec![Vector3::zeros(); np],
        }
    }

    /// Particles → cells: porosity, mean velocity and diameter, and β with the stored
    /// (previous) fluid velocity (SPEC §2.2 step 1).
    pub fn bin(&mut self, positions: &[Vector3<f64>], velocities: &[Vector3<f64>], radii: &[f64]) {
        let view = ParticleView {
            positions,
            velocities,
            radii,
        };
        self.cfg
            .exchange_fields(&self.grid, &view, &self.u, &self.fluid, &mut self.fields)
            .expect("exchange buffers are sized at construction");
    }

    /// nᵒ ← n (after the fluid step that used n).
    pub fn roll(&mut self) {
        self.porosity_old
            .copy_from_slice(&self.fields.cells.porosity);
    }

    /// Keep the fluid fields of the last step.
    pub fn store_fluid(&mut self, out: &FluidOutput) {
        self.u.copy_from_slice(&out.velocity);
        self.p.copy_from_slice(&out.pressure);
        self.grad_p.copy_from_slice(&out.pressure_gradient);
    }

    /// A fluid at rest with p = 0 (start of a stage).
    pub fn reset_fluid(&mut self) {
        self.u.fill(Vector3::zeros());
        self.p.fill(0.0);
        self.grad_p.fill(Vector3::zeros());
    }

    /// Fluid → particles: f_D + f_B per particle into `out` (SPEC §1.5).
    pub fn particle_forces(
        &mut self,
        positions: &[Vector3<f64>],
        velocities: &[Vector3<f64>],
        radii: &[f64],
        out: &mut [Vector3<f64>],
    ) {
        let view = ParticleView {
            positions,
            velocities,
            radii,
        };
        self.cfg
            .particle_forces(
                &self.grid,
                &view,
                &self.fields,
                &self.u,
                &self.grad_p,
                &self.fluid,
                &self.gravity,
                &mut self.drag,
                &mut self.buoyancy,
            )
            .expect("exchange buffers are sized at construction");
        for ((o, d), b) in out.iter_mut().zip(&self.drag).zip(&self.buoyancy) {
            *o = d + b;
        }
    }

    /// The fluid force f_D of Eq. 3.9 (drag and excess-pressure force) of the last
    /// exchange, one per particle [N].
    pub fn drag(&self) -> &[Vector3<f64>] {
        &self.drag
    }

    /// The evolving fields (for a checkpoint).
    pub fn save(&self) -> ExchangeState {
        ExchangeState {
            fields: self.fields.clone(),
            porosity_old: self.porosity_old.clone(),
            u: self.u.clone(),
            p: self.p.clone(),
            grad_p: self.grad_p.clone(),
            drag: self.drag.clone(),
            buoyancy: self.buoyancy.clone(),
        }
    }

    /// Put back what [`Exchange::save`] returned; `Err` names the field whose size does
    /// not fit these cells and particles.
    pub fn restore(&mut self, s: ExchangeState) -> Result<(), String> {
        let (nc, np) = (self.grid.n_cells(), self.drag.len());
        let sizes = [
            ("porosity", s.fields.cells.porosity.len(), nc),
            ("Ksl", s.fields.ksl.len(), nc),
            ("nᵒ", s.porosity_old.len(), nc),
            ("U", s.u.len(), nc),
            ("p", s.p.len(), nc),
            ("∇p", s.grad_p.len(), nc),
            ("drag", s.drag.len(), np),
            ("buoyancy", s.buoyancy.len(), np),
        ];
        if let Some((name, got, want)) = sizes.iter().find(|(_, g, w)| g != w) {
            return Err(format!(
                "the checkpointed exchange field {name} has {got} values, not {want}"
            ));
        }
        self.fields = s.fields;
        self.porosity_old = s.porosity_old;
        self.u = s.u;
        self.p = s.p;
        self.grad_p = s.grad_p;
        self.drag = s.drag;
        self.buoyancy = s.buoyancy;
        Ok(())
    }

    /// The fluid cells.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }
    pub fn porosity(&self) -> &[f64] {
        &self.fields.cells.porosity
    }
    pub fn porosity_old(&self) -> &[f64] {
        &self.porosity_old
    }
    pub fn ksl(&self) -> &[f64] {
        &self.fields.ksl
    }
    pub fn particle_velocity(&self) -> &[Vector3<f64>] {
        &self.fields.cells.mean_velocity
    }
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }
    pub fn velocity(&self) -> &[Vector3<f64>] {
        &self.u
    }

    /// Mean porosity of the cells that hold particles (a solid fraction of at least 1 %, so
    /// that a sphere grazing a neighbour cell, as the volume-divided model counts it, does not
    /// make that cell part of the packing).
    pub fn mean_porosity_of_occupied_cells(&self) -> f64 {
        let c = &self.fields.cells;
        let vc = self.grid.cell_volume();
        let occ: Vec<f64> = (0..c.n_cells())
            .filter(|&i| c.solid_volume[i] >= 0.01 * vc)
            .map(|i| c.porosity[i])
            .collect();
        if occ.is_empty() {
            1.0
        } else {
            occ.iter().sum::<f64>() / occ.len() as f64
        }
    }
}
