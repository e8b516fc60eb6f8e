//! The files of a coupled 1D-column run folder (the run-folder contract of
//! `orchestrator::coupled`) read into columns, and the interpolation used on them.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

/// One pressure profile: cell centres z [m] (from the bottom wall) and excess pressure p [Pa].
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Output time from the loading [s].
    pub t: f64,
    pub z: Vec<f64>,
    pub p: Vec<f64>,
}

/// Columns of `series.csv` used here.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    pub t: Vec<f64>,
    /// Excess pressure at the bottom wall [Pa].
    pub p_bottom: Vec<f64>,
    /// Top-particle displacement from the hydrostatic state, positive up [m].
    pub displacement: Vec<f64>,
}

/// The files of a coupled 1D-column run folder.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// `summary.json`.
    pub summary: Value,
    /// `pressure_profiles.csv`, grouped by output time, in file order.
    pub profiles: Vec<Profile>,
    /// `series.csv`.
    pub series: TimeSeries,
    /// `settlement.csv` (t, settlement positive downward), consolidation runs only.
    pub settlement: Option<(Vec<f64>, Vec<f64>)>,
    /// `porosity_profile.csv` (cell-centre z, n) of the hydrostatic state, if written.
    pub porosity: Option<(Vec<f64>, Vec<f64>)>,
}

/// Read named columns of a CSV file with a header row.
pub(crate) fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let headers = rdr.headers()?.clone();
    let idx = names
        .iter()
        .map(|n| {
            headers
                .iter()
                .position(|h| h.trim() == *n)
                .with_context(|| format!("{}: no column `{n}`", path.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        for (col, &i) in idx.iter().enumerate() {
            let field = rec.get(i).unwrap_or("").trim();
            let v: f64 = field.parse().with_context(|| {
                format!(
                    "{}: row {}, column `{}`: `{field}` is not a number",
                    path.display(),
                    line + 2,
                    names[col]
                )
            })?;
            out[col].push(v);
        }
    }
    Ok(out)
}

/// Two named columns of the CSV file at `path`, if the file exists.
fn read_optional_pair(path: &Path, names: [&str; 2]) -> Result<Option<(Vec<f64>, Vec<f64>)>> {
    if !path.is_file() {
        return Ok(None);
    }
    let mut c = read_columns(path, &names)?.into_iter();
    Ok(Some((
        c.next().unwrap_or_default(),
        c.next().unwrap_or_default(),
    )))
}

impl RunFiles {
    /// Read the run folder `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let sp = dir.join("summary.json");
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(&sp)
                .with_context(|| format!("cannot read {}", sp.display()))?,
        )
        .with_context(|| format!("{} is not valid JSON", sp.display()))?;
        let c = read_columns(&dir.join("pressure_profiles.csv"), &["t", "z", "p"])?;
        let mut profiles: Vec<Profile> = Vec::new();
        for ((&t, &z), &p) in c[0].iter().zip(&c[1]).zip(&c[2]) {
            match profiles.last_mut() {
                Some(pr) if pr.t == t => {
                    pr.z.push(z);
                    pr.p.push(p);
                }
                _ => profiles.push(Profile {
                    t,
                    z: vec![z],
                    p: vec![p],
                }),
            }
        }
        let s = read_columns(&dir.join("series.csv"), &["t", "p_bottom", "displacement"])?;
        let mut s = s.into_iter();
        let series = TimeSeries {
            t: s.next().unwrap_or_default(),
            p_bottom: s.next().unwrap_or_default(),
            displacement: s.next().unwrap_or_default(),
        };
        let settlement = read_optional_pair(&dir.join("settlement.csv"), ["t", "settlement"])?;
        let porosity = read_optional_pair(&dir.join("porosity_profile.csv"), ["z", "n"])?;
        Ok(RunFiles {
            summary,
            profiles,
            series,
            settlement,
            porosity,
        })
    }

    /// `results.<key>` of the summary as a number.
    pub fn result(&self, key: &str) -> Result<f64> {
        lookup(&self.summary["results"], key)
            .and_then(Value::as_f64)
            .with_context(|| format!("summary.json: results.{key} missing or not a number"))
    }

    /// Settlement of the top (positive downward) against time: `settlement.csv`, else the
    /// negated displacement of `series.csv`.
    pub fn settlement_series(&self) -> (Vec<f64>, Vec<f64>) {
        match &self.settlement {
            Some((t, s)) => (t.clone(), s.clone()),
            None => (
                self.series.t.clone(),
                self.series.displacement.iter().map(|d| -d).collect(),
            ),
        }
    }

    /// Time of the last series row [s] (the end of the loading stage).
    pub fn end_time(&self) -> f64 {
        self.series.t.last().copied().unwrap_or(0.0)
    }

    /// Excess pressure profile at time `t`: an output profile at `t`, else linear interpolation
    /// between the two profiles around `t` if they are at most `max_gap` apart; `None` otherwise.
    pub fn profile_at(&self, t: f64, max_gap: f64) -> Option<Profile> {
        let close = |a: f64| (a - t).abs() <= 1e-9 * t.abs().max(1e-3);
        if let Some(p) = self.profiles.iter().find(|p| close(p.t)) {
            return Some(p.clone());
        }
        let before = self
            .profiles
            .iter()
            .filter(|p| p.t < t)
            .max_by(|a, b| a.t.total_cmp(&b.t))?;
        let after = self
            .profiles
            .iter()
            .filter(|p| p.t > t)
            .min_by(|a, b| a.t.total_cmp(&b.t))?;
        if after.t - before.t > max_gap || before.z != after.z {
            return None;
        }
        let w = (t - before.t) / (after.t - before.t);
        Some(Profile {
            t,
            z: before.z.clone(),
            p: before
                .p
                .iter()
                .zip(&after.p)
                .map(|(a, b)| a + w * (b - a))
                .collect(),
        })
    }
}

/// Dotted-path lookup in a JSON tree (`fluid.density`, `mesh.lengths.0`).
pub(super) fn lookup<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(v, |node, seg| match node {
        Value::Object(m) => m.get(seg),
        Value::Array(a) => seg.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// Linear interpolation of (t, y) at `x`; `None` outside the sampled range (a relative slack of
/// 1e-6 at the ends accepts the rounding of the last step time).
pub fn interpolate(t: &[f64], y: &[f64], x: f64) -> Option<f64> {
    let (first, last) = (*t.first()?, *t.last()?);
    let slack = 1e-6 * x.abs().max(1e-9);
    if x < first - slack || x > last + slack {
        return None;
    }
    let x = x.clamp(first, last);
    let k = t.partition_point(|v| *v < x);
    if k == 0 || t[k] == x {
        return Some(y[k]);
    }
    let (t0, t1) = (t[k - 1], t[k]);
    Some(y[k - 1] + (y[k] - y[k - 1]) * (x - t0) / (t1 - t0))
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    #[test]
    fn interpolation_and_lookup() {
        let t = [0.0, 1.0, 2.0];
        let y = [0.0, 10.0, 30.0];
        assert_eq!(interpolate(&t, &y, 1.5), Some(20.0));
        assert_eq!(interpolate(&t, &y, 2.0), Some(30.0));
        assert_eq!(interpolate(&t, &y, 2.1), None);
        let v = json!({ "a": { "b": [1.0, 2.5] } });
        assert_eq!(lookup(&v, "a.b.1").and_then(Value::as_f64), Some(2.5));
        assert!(lookup(&v, "a.c").is_none());
    }
}
