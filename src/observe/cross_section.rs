//! `cross_section`: a fluid field along a line of cells parallel to any axis (a
//! horizontal porosity or exit-velocity section, say), through a point of the two other
//! axes (default the mesh centre): at given times (rows `t,<axis>,value`, a time written at
//! the first step within half a step of it) or once at the end of the stage (rows
//! `<axis>,value`). Coordinates are the cell centres [m].

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::line::axis_line;
use super::profile::cell_values;
use super::{file_name, pack, unpack, ObserveError, Observer, ObserverState, StepView, Verdict};
use crate::case::observe::{CrossSectionSpec, StageName};
use crate::output::{RunDir, SeriesWriter};

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// What a checkpoint keeps of a [`CrossSection`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct CrossSectionState {
    /// Index of the next time to write.
    next: usize,
}

pub struct CrossSection {
    name: String,
    file: String,
    path: std::path::PathBuf,
    spec: CrossSectionSpec,
    times: Vec<f64>,
    next: usize,
    line: Option<(Vec<usize>, Vec<f64>)>,
    writer: Option<SeriesWriter>,
    scratch: Vec<f64>,
}

impl CrossSection {
    pub fn new(name: &str, spec: &CrossSectionSpec, out: &RunDir) -> Self {
        let mut times = spec.times.clone();
        times.sort_by(f64::total_cmp);
        let file = file_name(name, &spec.file);
        CrossSection {
            name: name.to_string(),
            path: out.file(&file),
            file,
            spec: spec.clone(),
            times,
            next: 0,
            line: None,
            writer: None,
            scratch: Vec::new(),
        }
    }

    fn err(&self, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, &self.file, e)
    }

    /// Write the line's values, with `t` first unless `None`.
    fn write(&mut self, view: &StepView, t: Option<f64>) -> Result<(), ObserveError> {
        let (Some(f), Some((cells, coords))) = (view.fluid, self.line.as_ref()) else {
            return Ok(());
        };
        let values = cell_values(self.spec.field, &f, view.run.vertical, &mut self.scratch);
        let rows: Vec<Vec<f64>> = cells
            .iter()
            .zip(coords)
            .map(|(&c, &x)| match t {
                Some(t) => vec![t, x, values[c]],
                None => vec![x, values[c]],
            })
            .collect();
        if let Some(w) = self.writer.as_mut() {
            for r in rows {
                w.row(&r)
                    .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
            }
        }
        Ok(())
    }
}

impl Observer for CrossSection {
    fn stage(&self) -> StageName {
        self.spec.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if let Some(f) = &view.fluid {
            self.line = Some(axis_line(f.grid, self.spec.axis.index(), self.spec.at));
        }
        let x = AXIS_NAMES[self.spec.axis.index()];
        let v = self.spec.field.header();
        let header: Vec<&str> = if self.spec.at_stage_end {
            vec![x, v]
        } else {
            vec!["t", x, v]
        };
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| self.err(e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        let half = 0.5 * view.stage.step_dt;
        while self.next < self.times.len() && view.t >= self.times[self.next] - half {
            self.write(view, Some(self.times[self.next]))?;
            self.next += 1;
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(&self.name, &CrossSectionState { next: self.next })
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: CrossSectionState = unpack(&self.name, state)?;
        self.next = state.next;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        _results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if self.spec.at_stage_end {
            self.write(view, None)?;
        }
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(e))?;
        }
        Ok(())
    }
}
