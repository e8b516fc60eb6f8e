//! `trajectory`: the height of every particle at the start of the stage and after every
//! step (`trajectory.csv`: `t` and `z` for one particle, `z1`, `z2`, … otherwise), and as
//! results the final heights (`final_z_m`) and their mean over the second half of the rows
//! (`equilibrium_z_m`), read back from the file when the stage ends: the observer keeps no
//! rows in memory, and a checkpoint holds none (the file, rewound, is the state).

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{file_name, pack, unpack, ObserveError, Observer, ObserverState, StepView, Verdict};
use crate::case::observe::{StageName, TrajectorySpec};
use crate::output::{RunDir, SeriesWriter};

/// A recorded trajectory: times and the height of every particle.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// `z[row][particle]`.
    pub z: Vec<Vec<f64>>,
}

impl Trajectory {
    /// Read `trajectory.csv` (or another file of the same layout).
    pub fn read(path: &Path) -> Result<Self, std::io::Error> {
        let mut r = csv::Reader::from_path(path).map_err(std::io::Error::other)?;
        let mut out = Trajectory::default();
        for rec in r.records() {
            let rec = rec.map_err(std::io::Error::other)?;
            let mut vals = rec.iter().map(|s| {
                s.parse::<f64>()
                    .map_err(|e| std::io::Error::other(format!("{}: `{s}`: {e}", path.display())))
            });
            let Some(t) = vals.next() else { continue };
            out.t.push(t?);
            out.z.push(vals.collect::<Result<Vec<f64>, _>>()?);
        }
        Ok(out)
    }

    /// Final heights and the mean over the second half of the rows.
    pub fn results(&self) -> Value {
        let last = self.z.last().cloned().unwrap_or_default();
        let half = self.z.len() / 2;
        let tail = &self.z[half..];
        let mean: Vec<f64> = (0..last.len())
            .map(|p| tail.iter().map(|r| r[p]).sum::<f64>() / tail.len().max(1) as f64)
            .collect();
        json!({
            "final_z_m": last,
            "equilibrium_z_m": mean,
            "equilibrium_note": "mean over the second half of the run",
        })
    }
}

/// What a checkpoint keeps of a [`TrajectoryObserver`]: nothing but the file (its rows,
/// written with every digit, are read back for the results).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct TrajectoryState {}

/// The `trajectory` observer.
pub struct TrajectoryObserver {
    name: String,
    file: String,
    path: std::path::PathBuf,
    stage: StageName,
    writer: Option<SeriesWriter>,
    row: Vec<f64>,
}

impl TrajectoryObserver {
    pub fn new(name: &str, spec: &TrajectorySpec, out: &RunDir) -> Self {
        let file = file_name(name, &spec.file);
        TrajectoryObserver {
            name: name.to_string(),
            path: out.file(&file),
            file,
            stage: spec.stage,
            writer: None,
            row: Vec::new(),
        }
    }

    fn record(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let n = view.dem.positions().len();
        self.row.clear();
        self.row.push(view.t);
        self.row.extend((0..n).map(|i| view.height(i)));
        if let Some(w) = self.writer.as_mut() {
            w.row(&self.row)
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
        }
        Ok(())
    }
}

impl Observer for TrajectoryObserver {
    fn stage(&self) -> StageName {
        self.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let n = view.dem.positions().len();
        let cols: Vec<String> = if n == 1 {
            vec!["z".into()]
        } else {
            (1..=n).map(|i| format!("z{i}")).collect()
        };
        let mut header: Vec<&str> = vec!["t"];
        header.extend(cols.iter().map(String::as_str));
        self.writer = Some(
            SeriesWriter::start(&self.path, &header, view.stage.resumed)
                .map_err(|e| ObserveError::io(&self.name, &self.file, e))?,
        );
        if view.stage.resumed {
            // The start row is on disk; it and the rows since come with `restore`.
            return Ok(());
        }
        self.record(view)
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        self.record(view)?;
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        pack(&self.name, &TrajectoryState {})
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let TrajectoryState {} = unpack(&self.name, state)?;
        Ok(())
    }

    fn finish(
        &mut self,
        _view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        let traj = match self.writer.take() {
            Some(w) => {
                w.finish()
                    .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
                Trajectory::read(&self.path)
                    .map_err(|e| ObserveError::io(&self.name, &self.file, e))?
            }
            None => Trajectory::default(),
        };
        if let Value::Object(m) = traj.results() {
            results.extend(m);
        }
        Ok(())
    }
}
