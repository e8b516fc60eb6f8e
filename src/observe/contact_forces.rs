//! `contact_forces`: the normal force (spring + dashpot, positive in compression) of chosen
//! contacts after every step, 0 while the two bodies do not touch. Rows `t` and one column
//! per pair (the two-particle stack of SPEC §4.2 writes `contacts.csv`: `t,F1w,F12,F2w`).

use serde_json::{Map, Value};

use super::{file_name, ObserveError, Observer, RunInfo, StepView, Verdict};
use crate::case::observe::{BodyRef, ContactForcesSpec, StageName};
use crate::output::{RunDir, SeriesWriter};

/// The `contact_forces` observer.
pub struct ContactForces {
    name: String,
    file: String,
    path: std::path::PathBuf,
    stage: StageName,
    /// Pairs as engine body indices (walls numbered `particles + wall`).
    pairs: Vec<(usize, usize)>,
    header: Vec<String>,
    writer: Option<SeriesWriter>,
}

fn body(b: &BodyRef, particles: usize) -> usize {
    match b {
        BodyRef::Particle(p) => *p,
        BodyRef::Named(w) => {
            particles
                + w.strip_prefix("wall:")
                    .and_then(|s| s.parse::<usize>().ok())
                    .expect("validated body name")
        }
    }
}

impl ContactForces {
    pub fn new(name: &str, spec: &ContactForcesSpec, run: &RunInfo, out: &RunDir) -> Self {
        let n = run.case.dem.particles.len();
        let pairs: Vec<(usize, usize)> = spec
            .pairs
            .iter()
            .map(|[a, b]| (body(a, n), body(b, n)))
            .collect();
        let names = spec.names.clone().unwrap_or_else(|| {
            pairs
                .iter()
                .map(|(a, b)| format!("F{a}_{b}"))
                .collect::<Vec<_>>()
        });
        let mut header = vec!["t".to_string()];
        header.extend(names);
        let file = file_name(name, &spec.file);
        ContactForces {
            name: name.to_string(),
            path: out.file(&file),
            file,
            stage: spec.stage,
            pairs,
            header,
            writer: None,
        }
    }
}

impl Observer for ContactForces {
    fn stage(&self) -> StageName {
        self.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        let f = view.dem.contact_forces();
        let get = |a: usize, b: usize| {
            f.iter()
                .find(|c| (c.a == a && c.b == b) || (c.a == b && c.b == a))
                .map(|c| c.normal_force)
                .unwrap_or(0.0)
        };
        let mut row = Vec::with_capacity(self.pairs.len() + 1);
        row.push(view.t);
        row.extend(self.pairs.iter().map(|&(a, b)| get(a, b)));
        if let Some(w) = self.writer.as_mut() {
            w.row(&row)
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
        }
        Ok(Verdict::Continue)
    }

    fn finish(
        &mut self,
        _view: &StepView,
        _results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if let Some(w) = self.writer.take() {
            w.finish()
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
        }
        Ok(())
    }
}
