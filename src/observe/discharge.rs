//! `discharge`: the volumetric discharge through a plane of cell faces normal to an axis
//! (a mesh face, or a plane between two layers of cells), optionally restricted to the
//! faces whose centres lie in a box: the flow out of the downstream surface beside a sheet
//! pile, through a frit, across a layer of a column.
//!
//! Q = Σ_faces (n·U)_f · e_axis · A_f [m³/s], positive along +axis, where the superficial
//! velocity n·U at an interior face is the mean of its two cells' and at a mesh face that
//! of the cell behind it (the observer sees cell values, not the solver's face fluxes; the
//! two agree to the interpolation error, exactly for a uniform flow). Rows
//! `t,discharge,superficial_velocity` (Q / ΣA_f [m/s]) and, with `width_axis`, `per_width`
//! (Q / the extent of the faces along that axis [m²/s]). Results at the end of the stage:
//! `<name>_m3_s`, `<name>_superficial_velocity_m_s`, `<name>_per_width_m2_s`,
//! `<name>_plane_m` (the plane used) and `<name>_faces`.

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{
    file_name, pack, unpack, FluidView, ObserveError, Observer, ObserverState, StepView, Verdict,
};
use crate::case::observe::{Axis, DischargeSpec, StageName};
use crate::coupling::CellGrid;
use crate::output::{RunDir, SeriesWriter};

/// The faces of the plane: for each, the cell(s) whose superficial velocity it takes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FacePlane {
    /// (cell below, cell above) along the axis; one of them is `None` on a mesh face.
    pub faces: Vec<(Option<usize>, Option<usize>)>,
    /// Area of one face [m²].
    pub area: f64,
    /// Coordinate of the plane [m].
    pub at: f64,
    /// Extent of the faces along the width axis [m], if asked for.
    pub width: Option<f64>,
}

impl FacePlane {
    /// The boundary faces of the box side normal to `axis` (its upper end for a positive
    /// `sign`, else its lower end) whose centres lie in [`from`, `to`] (a `cfd.patches`
    /// part), with the discharge per metre along `width_axis` if given.
    pub fn of_side(
        grid: &CellGrid,
        axis: usize,
        sign: f64,
        from: [f64; 3],
        to: [f64; 3],
        width_axis: Option<Axis>,
    ) -> Self {
        let at = if sign > 0.0 {
            grid.origin[axis] + grid.dims[axis] as f64 * grid.spacing[axis]
        } else {
            grid.origin[axis]
        };
        FacePlane::new(
            grid,
            &DischargeSpec {
                stage: StageName::Run,
                file: None,
                interval: 1,
                axis: Axis::from_index(axis),
                at,
                min: Some(from),
                max: Some(to),
                width_axis,
            },
        )
    }

    pub fn new(grid: &CellGrid, spec: &DischargeSpec) -> Self {
        let a = spec.axis.index();
        let n = grid.dims[a];
        let f = ((spec.at - grid.origin[a]) / grid.spacing[a]).round();
        let f = if f.is_finite() {
            (f.max(0.0) as usize).min(n)
        } else {
            0
        };
        let others: Vec<usize> = (0..3).filter(|b| *b != a).collect();
        let inside = |ijk: [usize; 3]| -> bool {
            others.iter().all(|&b| {
                let c = grid.origin[b] + (ijk[b] as f64 + 0.5) * grid.spacing[b];
                spec.min.map_or(true, |lo| c >= lo[b]) && spec.max.map_or(true, |hi| c <= hi[b])
            })
        };
        let mut faces = Vec::new();
        let mut span: Option<(usize, usize)> = None;
        let (b0, b1) = (others[0], others[1]);
        for q in 0..grid.dims[b1] {
            for p in 0..grid.dims[b0] {
                let mut ijk = [0usize; 3];
                ijk[b0] = p;
                ijk[b1] = q;
                if !inside(ijk) {
                    continue;
                }
                let cell = |k: usize| {
                    let mut c = ijk;
                    c[a] = k;
                    grid.index(c[0], c[1], c[2])
                };
                let below = (f > 0).then(|| cell(f - 1));
                let above = (f < n).then(|| cell(f));
                faces.push((below, above));
                if let Some(w) = spec.width_axis {
                    let i = ijk[w.index()];
                    span = Some(span.map_or((i, i), |(lo, hi)| (lo.min(i), hi.max(i))));
                }
            }
        }
        let area = others.iter().map(|&b| grid.spacing[b]).product();
        let width = spec.width_axis.map(|w| {
            span.map_or(0.0, |(lo, hi)| {
                (hi - lo + 1) as f64 * grid.spacing[w.index()]
            })
        });
        FacePlane {
            faces,
            area,
            at: grid.origin[a] + f as f64 * grid.spacing[a],
            width,
        }
    }

    /// Q [m³/s] along +axis.
    pub fn discharge(&self, f: &FluidView, axis: usize) -> f64 {
        let q = |c: usize| f.porosity[c] * f.velocity[c][axis];
        self.faces
            .iter()
            .map(|&(b, t)| match (b, t) {
                (Some(b), Some(t)) => 0.5 * (q(b) + q(t)),
                (Some(c), None) | (None, Some(c)) => q(c),
                (None, None) => 0.0,
            })
            .sum::<f64>()
            * self.area
    }
}

/// What a checkpoint keeps of a [`Discharge`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct DischargeState {
    /// [Q [m³/s], Q/A [m/s], Q/width [m²/s]] of the last row written.
    last: Option<[f64; 3]>,
}

pub struct Discharge {
    name: String,
    file: String,
    path: std::path::PathBuf,
    spec: DischargeSpec,
    plane: Option<FacePlane>,
    writer: Option<SeriesWriter>,
    last: Option<[f64; 3]>,
}

impl Discharge {
    pub fn new(name: &str, spec: &DischargeSpec, out: &RunDir) -> Self {
        let file = file_name(name, &spec.file);
        Discharge {
            name: name.to_string(),
            path: out.file(&file),
            file,
            spec: spec.clone(),
            plane: None,
            writer: None,
            last: None,
        }
    }

    fn err(&self, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, &self.file, e)
    }

    /// [Q, Q/A, Q/width] of the step.
    fn measure(&self, view: &StepView) -> Option<[f64; 3]> {
        let (f, p) = (view.fluid.as_ref()?, self.plane.as_ref()?);
        let q = p.discharge(f, self.spec.axis.index());
        let total = p.area * p.faces.len() as f64;
        let per_width = p
            .width
            .map_or(f64::NAN, |w| if w > 0.0 { q / w } else { 0.0 });
        Some([q, if total > 0.0 { q / total } else { 0.0 }, per_width])
    }
}

impl Observer for Discharge {
    fn stage(&self) -> StageName {
        self.spec.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            self.plane = Some(FacePlane::new(f.grid, &self.spec));
        }
        let mut header = vec!["t", "discharge", "superficial_velocity"];
        if self.spec.width_axis.is_some() {
            header.push("per_width");
        }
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
        if let Some(m) = self.measure(view) {
            self.last = Some(m);
            let mut row = vec![view.t, m[0], m[1]];
            if self.spec.width_axis.is_some() {
                row.push(m[2]);
            }
            if let Some(w) = self.writer.as_mut() {
                w.row(&row)
                    .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
            }
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(&self.name, &DischargeState { last: self.last })
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: DischargeState = unpack(&self.name, state)?;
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
        let m = self.measure(view).or(self.last);
        if let (Some(m), Some(p)) = (m, &self.plane) {
            let n = &self.name;
            results.insert(format!("{n}_m3_s"), json!(m[0]));
            results.insert(format!("{n}_superficial_velocity_m_s"), json!(m[1]));
            if self.spec.width_axis.is_some() {
                results.insert(format!("{n}_per_width_m2_s"), json!(m[2]));
            }
            results.insert(format!("{n}_plane_m"), json!(p.at));
            results.insert(format!("{n}_faces"), json!(p.faces.len()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::observe::Axis;
    use nalgebra::Vector3;

    fn spec(at: f64) -> DischargeSpec {
        DischargeSpec {
            stage: StageName::Run,
            file: None,
            interval: 1,
            axis: Axis::Z,
            at,
            min: None,
            max: None,
            width_axis: Some(Axis::X),
        }
    }

    #[test]
    fn uniform_and_linear_flows_through_planes() {
        let grid = CellGrid {
            origin: Vector3::zeros(),
            spacing: Vector3::new(0.5, 1.0, 0.25),
            dims: [4, 1, 3],
        };
        let n = grid.dims.iter().product::<usize>();
        let porosity = vec![0.4; n];
        // n·U_z = 0.4 · (1 + k) in layer k: 0.4, 0.8, 1.2.
        let velocity: Vec<Vector3<f64>> = (0..n)
            .map(|c| Vector3::new(0.3, 0.0, 1.0 + grid.ijk(c)[2] as f64))
            .collect();
        let zeros = vec![0.0; n];
        let forces: Vec<Vector3<f64>> = Vec::new();
        let view = FluidView {
            grid: &grid,
            porosity: &porosity,
            velocity: &velocity,
            pressure: &zeros,
            ksl: &zeros,
            particle_forces: &forces,
            continuity_error: 0.0,
            max_courant: 0.0,
        };
        let area = 2.0 * 1.0;
        for (at, q) in [(0.0, 0.4), (0.26, 0.6), (0.5, 1.0), (0.75, 1.2), (9.0, 1.2)] {
            let p = FacePlane::new(&grid, &spec(at));
            assert_eq!(p.faces.len(), 4);
            assert!((p.discharge(&view, 2) - q * area).abs() < 1e-12, "at {at}");
            assert_eq!(p.width, Some(2.0));
        }
        let mut s = spec(0.5);
        s.min = Some([0.6, -1.0, 0.0]);
        s.max = Some([1.6, 1.0, 0.0]);
        let p = FacePlane::new(&grid, &s);
        assert_eq!(
            p.faces.len(),
            2,
            "the faces with centres at x = 0.75 and 1.25"
        );
        assert_eq!(p.width, Some(1.0));
    }
}
