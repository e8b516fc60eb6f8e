//! `series`: one CSV row of chosen quantities every `interval` steps of a stage, and the
//! values of the stage's last step as results.

use std::collections::BTreeMap;

use serde_json::{json, Map, Value};

use super::line::VerticalLine;
use super::{file_name, ObserveError, Observer, RunInfo, StepView, Verdict};
use crate::case::observe::{LineSpec, SeriesColumn, SeriesSpec, StageName};
use crate::output::{RunDir, SeriesWriter};

/// The default columns of a series.
pub fn default_columns(coupled: bool) -> Vec<SeriesColumn> {
    use SeriesColumn::*;
    if coupled {
        vec![
            T,
            PBottom,
            TopZ,
            Displacement,
            MaxContactForce,
            Ratio,
            ContinuityError,
            MaxCourant,
        ]
    } else {
        vec![T, TopZ, MaxContactForce, Ratio, KineticEnergy]
    }
}

/// The default results of a series: those of `bottom_excess_pressure_pa` (p_bottom),
/// `surface_displacement_m` (displacement) and `column_height_m` (column_height) whose
/// column is present.
pub fn default_results(columns: &[SeriesColumn]) -> BTreeMap<String, SeriesColumn> {
    [
        ("bottom_excess_pressure_pa", SeriesColumn::PBottom),
        ("surface_displacement_m", SeriesColumn::Displacement),
        ("column_height_m", SeriesColumn::ColumnHeight),
    ]
    .into_iter()
    .filter(|(_, c)| columns.contains(c))
    .map(|(k, c)| (k.to_string(), c))
    .collect()
}

/// The `series` observer.
pub struct Series {
    name: String,
    file: String,
    path: std::path::PathBuf,
    stage: StageName,
    interval: u64,
    columns: Vec<SeriesColumn>,
    header: Vec<String>,
    results: BTreeMap<String, SeriesColumn>,
    line_spec: LineSpec,
    line: Option<VerticalLine>,
    writer: Option<SeriesWriter>,
    row: Vec<f64>,
    p_line: Vec<f64>,
}

impl Series {
    pub fn new(name: &str, spec: &SeriesSpec, run: &RunInfo, out: &RunDir) -> Self {
        let coupled = run.case.coupled.is_some();
        let columns = spec
            .columns
            .clone()
            .unwrap_or_else(|| default_columns(coupled));
        let header = spec
            .header
            .clone()
            .unwrap_or_else(|| columns.iter().map(|c| c.header().to_string()).collect());
        let results = spec
            .results
            .clone()
            .unwrap_or_else(|| default_results(&columns));
        let file = file_name(name, &spec.file);
        Series {
            name: name.to_string(),
            path: out.file(&file),
            file,
            stage: spec.stage,
            interval: spec.interval,
            columns,
            header,
            results,
            line_spec: spec.line.clone(),
            line: None,
            writer: None,
            row: Vec::new(),
            p_line: Vec::new(),
        }
    }

    fn err(&self, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, &self.file, e)
    }

    /// The value of column `c` in `view`.
    fn value(&mut self, c: SeriesColumn, view: &StepView) -> f64 {
        let st = view.dem.stats();
        let top = view.stage.top_particle;
        match c {
            SeriesColumn::T => view.t,
            SeriesColumn::PBottom => match (&view.fluid, &self.line) {
                (Some(f), Some(line)) => {
                    line.sample(f.pressure, &mut self.p_line);
                    line.pressure_at(0.0, &self.p_line, f.ksl, f.porosity)
                }
                _ => f64::NAN,
            },
            SeriesColumn::TopZ => view.height(top),
            SeriesColumn::Displacement => view.height(top) - view.stage.top_z0,
            SeriesColumn::Settlement => view.stage.top_z0 - view.height(top),
            SeriesColumn::ColumnHeight => {
                view.height(top) + view.dem.radii()[top] - view.run.bed_base
            }
            SeriesColumn::MaxContactForce => st.max_contact_force,
            SeriesColumn::MaxUnbalancedForce => st.max_unbalanced_force,
            SeriesColumn::Ratio => st.ratio(),
            SeriesColumn::KineticEnergy => st.kinetic_energy,
            SeriesColumn::Contacts => st.contacts as f64,
            SeriesColumn::ContinuityError => view.fluid.map_or(f64::NAN, |f| f.continuity_error),
            SeriesColumn::MaxCourant => view.fluid.map_or(f64::NAN, |f| f.max_courant),
        }
    }
}

impl Observer for Series {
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
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        let w = SeriesWriter::start(&self.path, &header, view.stage.resumed)
            .map_err(|e| self.err(e))?;
        self.writer = Some(w);
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if view.step % self.interval != 0 {
            return Ok(Verdict::Continue);
        }
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        for k in 0..self.columns.len() {
            let v = self.value(self.columns[k], view);
            row.push(v);
        }
        let written = match self.writer.as_mut() {
            Some(w) => w.row(&row),
            None => Ok(()),
        };
        self.row = row;
        written.map_err(|e| self.err(e))?;
        Ok(Verdict::Continue)
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(e))?;
        }
        let wanted: Vec<(String, SeriesColumn)> =
            self.results.iter().map(|(k, c)| (k.clone(), *c)).collect();
        for (key, c) in wanted {
            let v = self.value(c, view);
            results.insert(key, json!(v));
        }
        Ok(())
    }
}
