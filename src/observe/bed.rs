//! `bed`: the particle bed as the fluid sees it, the quantities of a fluidization curve
//! (every coupled case has one, `case::observe::BedSpec`).
//!
//! Rows `t,superficial_velocity,pressure_drop,bed_height,porosity,top_height` every
//! `interval` steps, and at the end of the stage the results `<name>_pressure_drop_pa`,
//! `<name>_superficial_velocity_m_s`, `<name>_height_m`, `<name>_porosity`,
//! `<name>_top_height_m`, `<name>_buoyant_weight_pa`, `<name>_solid_volume_m3` and
//! `<name>_cross_section_m2` (`bed_…` for the default observer):
//!
//! * **pressure drop** Δp = p_in − p_out [Pa]: the mean *face* pressure of the inlet face
//!   minus that of the opposite (outlet) face of the mesh, each by the rule of its
//!   condition (OpenFOAM's patch value): the prescribed value on a `fixed_value` face, the
//!   adjacent cell's on a zero-gradient one (the inlet). Parts of a face are not looked
//!   at. The inlet is `[inlet].patch`, or without an inlet the mesh face below the bed
//!   (against gravity). p is the excess pressure (above hydrostatic, SPEC §1.3), so with
//!   clear fluid above the bed and a particle-free layer of cells at the inlet (where the
//!   cell value is the face value, ∂p/∂z = 0 without particles) Δp is the frictional drop
//!   across the bed: Ergun's law for a fixed bed, the buoyant weight per cross-section
//!   once it is fluidized.
//! * **superficial velocity** u* [m/s]: the prescribed inlet velocity at t (the solver
//!   imposes the face flux u*·A exactly); without an inlet, the mean n·U along the
//!   vertical of the cells at the outlet face.
//! * **bed height** H [m] = 2 (z̄_s − z_base): the height of the uniform bed with the same
//!   solid centroid z̄_s (the volume-weighted mean centre height of the free particles)
//!   above the base of the bed (`RunInfo::bed_base`). For a uniform bed of spheres on a
//!   floor this is its height, with the rough free surface counted at its mean; unlike the
//!   top of the highest particle it does not jump with one particle thrown up. The top of
//!   the highest particle above the base is `top_height`.
//! * **porosity** n̄ = 1 − V_s/(A·H), V_s the solid volume of the free particles, A the
//!   cross-section of the mesh normal to the vertical.
//! * **buoyant weight per cross-section** W = Σ (m_i − ρ_f V_i)|g| / A [Pa] (free
//!   particles), the pressure drop of a fluidized bed.

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{
    file_name, pack, unpack, FluidView, ObserveError, Observer, ObserverState, StepView, Verdict,
};
use crate::case::fluid::PressureBc;
use crate::case::observe::{BedSpec, StageName};
use crate::cfd::BoxFace;
use crate::coupling::porosity::sphere_volume;
use crate::coupling::CellGrid;
use crate::output::{RunDir, SeriesWriter};

/// How the face pressure of a mesh face is read.
#[derive(Debug, Clone, Copy, PartialEq)]
enum FacePressure {
    /// Prescribed [Pa].
    Fixed(f64),
    /// The mean of the adjacent cells.
    Cells,
}

/// The fixed geometry and constants of the bed, set at the start of the stage.
#[derive(Debug, Clone)]
struct BedGeometry {
    inlet: BoxFace,
    inlet_p: FacePressure,
    outlet_p: FacePressure,
    inlet_cells: Vec<usize>,
    outlet_cells: Vec<usize>,
    /// Cross-section normal to the vertical [m²].
    area: f64,
    /// Free particles.
    particles: Vec<usize>,
    volumes: Vec<f64>,
    solid_volume: f64,
    /// Buoyant weight per cross-section [Pa].
    weight: f64,
}

/// The cells adjacent to mesh face `face` (also the `packing` observer's).
pub(super) fn face_cells(grid: &CellGrid, face: BoxFace) -> Vec<usize> {
    let a = face.axis();
    let k = if face.is_high() { grid.dims[a] - 1 } else { 0 };
    (0..grid.dims.iter().product::<usize>())
        .filter(|&c| grid.ijk(c)[a] == k)
        .collect()
}

fn mean_of(cells: &[usize], p: &[f64]) -> f64 {
    cells.iter().map(|&c| p[c]).sum::<f64>() / cells.len().max(1) as f64
}

/// What a checkpoint keeps of a [`Bed`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct BedState {
    /// The last row written: [t, u*, Δp, H, n̄, top].
    last: Option<[f64; 6]>,
}

pub struct Bed {
    name: String,
    file: String,
    path: std::path::PathBuf,
    spec: BedSpec,
    geometry: Option<BedGeometry>,
    writer: Option<SeriesWriter>,
    last: Option<[f64; 6]>,
}

impl Bed {
    pub fn new(name: &str, spec: &BedSpec, out: &RunDir) -> Self {
        let file = file_name(name, &spec.file);
        Bed {
            name: name.to_string(),
            path: out.file(&file),
            file,
            spec: spec.clone(),
            geometry: None,
            writer: None,
            last: None,
        }
    }

    fn err(&self, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, &self.file, e)
    }

    fn geometry(view: &StepView, grid: &CellGrid) -> Option<BedGeometry> {
        let case = view.run.case;
        let cc = case.coupled.as_ref()?;
        let vertical = view.run.vertical;
        let inlet = cc
            .inlet
            .as_ref()
            .and_then(|i| BoxFace::from_name(&i.patch))
            .unwrap_or_else(|| {
                // The face below the bed: against gravity.
                BoxFace::of_axis(vertical, case.dem.gravity[vertical] > 0.0)
            });
        let outlet = inlet.opposite();
        let cfd = cc.cfd_for_stage(view.stage.stage == StageName::Run);
        let rule = |f: BoxFace| match cfd.patches.get(f) {
            Some(p) => match p.p {
                PressureBc::FixedValue { value } => FacePressure::Fixed(value),
                _ => FacePressure::Cells,
            },
            None => FacePressure::Cells,
        };
        let a = inlet.axis();
        let area: f64 = (0..3)
            .filter(|&b| b != a)
            .map(|b| grid.spacing[b] * grid.dims[b] as f64)
            .product();
        let particles: Vec<usize> = (0..case.dem.particles.len())
            .filter(|&i| !case.dem.particles[i].fixed)
            .collect();
        let volumes: Vec<f64> = particles
            .iter()
            .map(|&i| sphere_volume(case.dem.particles[i].radius))
            .collect();
        let solid_volume = volumes.iter().sum();
        let g = case.dem.gravity.norm();
        let rho_f = cc.fluid.density;
        let weight = particles
            .iter()
            .zip(&volumes)
            .map(|(&i, v)| (case.dem.mass(i) - rho_f * v) * g)
            .sum::<f64>()
            / area;
        Some(BedGeometry {
            inlet,
            inlet_p: rule(inlet),
            outlet_p: rule(outlet),
            inlet_cells: face_cells(grid, inlet),
            outlet_cells: face_cells(grid, outlet),
            area,
            particles,
            volumes,
            solid_volume,
            weight,
        })
    }

    /// [u*, Δp, H, n̄, top] of the step.
    fn measure(&self, view: &StepView, f: &FluidView) -> Option<[f64; 5]> {
        let g = self.geometry.as_ref()?;
        let face_p = |rule: FacePressure, cells: &[usize]| match rule {
            FacePressure::Fixed(v) => v,
            FacePressure::Cells => mean_of(cells, f.pressure),
        };
        let dp = face_p(g.inlet_p, &g.inlet_cells) - face_p(g.outlet_p, &g.outlet_cells);
        let up = -g.inlet.sign(); // the inward normal of the inlet along its axis
        let a = g.inlet.axis();
        let u = match view
            .run
            .case
            .coupled
            .as_ref()
            .and_then(|c| c.inlet.as_ref())
        {
            Some(i) if view.stage.stage == StageName::Run => i.velocity_at(view.t),
            _ => {
                g.outlet_cells
                    .iter()
                    .map(|&c| f.porosity[c] * f.velocity[c][a] * up)
                    .sum::<f64>()
                    / g.outlet_cells.len().max(1) as f64
            }
        };
        let pos = view.dem.positions();
        let radii = view.dem.radii();
        let base = view.run.bed_base;
        let (mut zv, mut top) = (0.0, f64::NEG_INFINITY);
        for (&i, v) in g.particles.iter().zip(&g.volumes) {
            let z = pos[i][a] * up;
            zv += v * z;
            top = top.max(z + radii[i]);
        }
        let base = base * up;
        let h = if g.solid_volume > 0.0 {
            2.0 * (zv / g.solid_volume - base)
        } else {
            0.0
        };
        let n = if h > 0.0 {
            1.0 - g.solid_volume / (g.area * h)
        } else {
            1.0
        };
        Some([u, dp, h, n, top - base])
    }
}

impl Observer for Bed {
    fn stage(&self) -> StageName {
        self.spec.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            self.geometry = Self::geometry(view, f.grid);
        }
        let header = [
            "t",
            "superficial_velocity",
            "pressure_drop",
            "bed_height",
            "porosity",
            "top_height",
        ];
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| self.err(e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if view.step % self.spec.interval != 0 {
            return Ok(Verdict::Continue);
        }
        let Some(f) = &view.fluid else {
            return Ok(Verdict::Continue);
        };
        if let Some(m) = self.measure(view, f) {
            let row = [view.t, m[0], m[1], m[2], m[3], m[4]];
            self.last = Some(row);
            if let Some(w) = self.writer.as_mut() {
                w.row(&row)
                    .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
            }
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(&self.name, &BedState { last: self.last })
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: BedState = unpack(&self.name, state)?;
        self.last = state.last;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(e))?;
        }
        let m = view
            .fluid
            .as_ref()
            .and_then(|f| self.measure(view, f))
            .or(self.last.map(|r| [r[1], r[2], r[3], r[4], r[5]]));
        if let (Some(m), Some(g)) = (m, &self.geometry) {
            let n = &self.name;
            results.insert(format!("{n}_superficial_velocity_m_s"), json!(m[0]));
            results.insert(format!("{n}_pressure_drop_pa"), json!(m[1]));
            results.insert(format!("{n}_height_m"), json!(m[2]));
            results.insert(format!("{n}_porosity"), json!(m[3]));
            results.insert(format!("{n}_top_height_m"), json!(m[4]));
            results.insert(format!("{n}_buoyant_weight_pa"), json!(g.weight));
            results.insert(format!("{n}_solid_volume_m3"), json!(g.solid_volume));
            results.insert(format!("{n}_cross_section_m2"), json!(g.area));
        }
        Ok(())
    }
}
