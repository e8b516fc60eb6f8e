//! `profile`: a fluid field along a vertical line of cells, heights from the bed base.
//! At given times (rows `t,z,value`: a time is written at the first step that reaches it
//! within half a step) or once at the end of the stage (rows `z,value`).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::line::VerticalLine;
use super::{
    file_name, pack, unpack, FluidView, ObserveError, Observer, ObserverState, StepView, Verdict,
};
use crate::case::observe::{LineSpec, ProfileField, ProfileSpec, StageName};
use crate::output::{RunDir, SeriesWriter};

/// What a checkpoint keeps of a [`Profile`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ProfileState {
    /// Index of the next time to write.
    next: usize,
}

/// The `profile` observer.
pub struct Profile {
    name: String,
    file: String,
    path: std::path::PathBuf,
    stage: StageName,
    field: ProfileField,
    times: Vec<f64>,
    at_stage_end: bool,
    next: usize,
    line_spec: LineSpec,
    line: Option<VerticalLine>,
    writer: Option<SeriesWriter>,
    values: Vec<f64>,
    scratch: Vec<f64>,
}

impl Profile {
    pub fn new(name: &str, spec: &ProfileSpec, out: &RunDir) -> Self {
        let mut times = spec.times.clone();
        times.sort_by(f64::total_cmp);
        let file = file_name(name, &spec.file);
        Profile {
            name: name.to_string(),
            path: out.file(&file),
            file,
            stage: spec.stage,
            field: spec.field,
            times,
            at_stage_end: spec.at_stage_end,
            next: 0,
            line_spec: spec.line.clone(),
            line: None,
            writer: None,
            values: Vec::new(),
            scratch: Vec::new(),
        }
    }

    fn err(&self, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, &self.file, e)
    }

    /// The field's values along the line into `self.values`.
    fn sample(&mut self, f: &FluidView, vertical: usize) {
        let Some(line) = &self.line else { return };
        let cell_field = cell_values(self.field, f, vertical, &mut self.scratch);
        line.sample(cell_field, &mut self.values);
    }
}

/// The cell values of `field` (velocity components along the vertical axis `vertical`),
/// computed into `scratch` when the field is not stored as such.
pub(crate) fn cell_values<'a>(
    field: ProfileField,
    f: &FluidView<'a>,
    vertical: usize,
    scratch: &'a mut Vec<f64>,
) -> &'a [f64] {
    match field {
        ProfileField::Pressure => f.pressure,
        ProfileField::Porosity => f.porosity,
        ProfileField::VelocityVertical | ProfileField::SuperficialVelocityVertical => {
            let superficial = field == ProfileField::SuperficialVelocityVertical;
            scratch.clear();
            scratch.extend(f.velocity.iter().zip(f.porosity).map(
                |(u, n): (&Vector3<f64>, &f64)| {
                    if superficial {
                        n * u[vertical]
                    } else {
                        u[vertical]
                    }
                },
            ));
            scratch
        }
    }
}

impl Observer for Profile {
    fn stage(&self) -> StageName {
        self.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            self.line = Some(VerticalLine::new(
                f.grid,
                view.run.vertical,
                view.run.bed_base,
                &self.line_spec,
            ));
        }
        let v = self.field.header();
        let header: Vec<&str> = if self.at_stage_end {
            vec!["z", v]
        } else {
            vec!["t", "z", v]
        };
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| self.err(e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if self.at_stage_end || self.next >= self.times.len() {
            return Ok(Verdict::Continue);
        }
        let Some(f) = view.fluid else {
            return Ok(Verdict::Continue);
        };
        let half = 0.5 * view.stage.step_dt;
        let mut sampled = false;
        while self.next < self.times.len() && view.t >= self.times[self.next] - half {
            if !sampled {
                self.sample(&f, view.run.vertical);
                sampled = true;
            }
            let t = self.times[self.next];
            let heights = self
                .line
                .as_ref()
                .map(|l| l.heights.clone())
                .unwrap_or_default();
            if let Some(w) = self.writer.as_mut() {
                for (z, v) in heights.iter().zip(&self.values) {
                    w.row(&[t, *z, *v])
                        .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
                }
            }
            self.next += 1;
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(&self.name, &ProfileState { next: self.next })
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: ProfileState = unpack(&self.name, state)?;
        self.next = state.next;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        _results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if self.at_stage_end {
            if let Some(f) = view.fluid {
                self.sample(&f, view.run.vertical);
                let heights = self
                    .line
                    .as_ref()
                    .map(|l| l.heights.clone())
                    .unwrap_or_default();
                if let Some(w) = self.writer.as_mut() {
                    for (z, v) in heights.iter().zip(&self.values) {
                        w.row(&[*z, *v])
                            .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
                    }
                }
            }
        }
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(e))?;
        }
        Ok(())
    }
}
