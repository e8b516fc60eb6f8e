//! Cross-validation of backend combinations on the 1D column cases: a run folder is
//! compared with the native/native run of the same case file: surface displacement, bottom
//! pressure and settlement, and the pressure profiles as an RMS over the pressure scale (the
//! final bottom pressure for seepage, P0 for consolidation), with the acceptance criteria
//! `cross_combination` and `cross_profile_rms` of `reference/<case>/reference.toml`.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use super::column::{CONSOLIDATION_CASE, SEEPAGE_CASE};
use super::reference_files::ReferenceValues;
use super::report::{Check, Report};

fn summary(dir: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .with_context(|| format!("no summary.json in {}", dir.display()))?;
    Ok(serde_json::from_str(&text)?)
}

fn result(v: &Value, key: &str, dir: &Path) -> Result<f64> {
    v["results"][key]
        .as_f64()
        .with_context(|| format!("{}: results.{key} missing", dir.display()))
}

/// `pressure_profiles.csv` as (t, z) → p, keyed on rounded values.
fn profiles(dir: &Path) -> Result<BTreeMap<(i64, i64), f64>> {
    let mut rdr = csv::Reader::from_path(dir.join("pressure_profiles.csv"))
        .with_context(|| format!("no pressure_profiles.csv in {}", dir.display()))?;
    let mut out = BTreeMap::new();
    for rec in rdr.records() {
        let rec = rec?;
        let t: f64 = rec[0].parse()?;
        let z: f64 = rec[1].parse()?;
        let p: f64 = rec[2].parse()?;
        out.insert(((t * 1e9).round() as i64, (z * 1e9).round() as i64), p);
    }
    Ok(out)
}

/// RMS over the common (t, z) points of two profile sets, and the number of points.
fn profile_rms(a: &BTreeMap<(i64, i64), f64>, b: &BTreeMap<(i64, i64), f64>) -> (f64, usize) {
    let mut sum = 0.0;
    let mut n = 0;
    for (k, pa) in a {
        if let Some(pb) = b.get(k) {
            sum += (pa - pb).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        (f64::INFINITY, 0)
    } else {
        ((sum / n as f64).sqrt(), n)
    }
}

/// Compare run `other` with the reference run `native` of the same column case.
/// `label` names the combination; `p0` is the surcharge for consolidation (None: seepage).
pub fn compare_column_runs(
    native: &Path,
    other: &Path,
    label: &str,
    p0: Option<f64>,
) -> Result<Report> {
    let sa = summary(native)?;
    let sb = summary(other)?;
    let mut r = Report::new(format!("{label} vs native/native"));
    let acceptance = ReferenceValues::load(if p0.is_some() {
        CONSOLIDATION_CASE
    } else {
        SEEPAGE_CASE
    })?;
    let combination = acceptance.criterion("cross_combination")?;
    let compare = |r: &mut Report, key: &str, unit: &str| -> Result<()> {
        r.push(combination.check(
            key,
            result(&sa, key, native)?,
            result(&sb, key, other)?,
            unit,
        ));
        Ok(())
    };
    let scale = match p0 {
        None => {
            compare(&mut r, "surface_displacement_m", "m")?;
            compare(&mut r, "bottom_excess_pressure_pa", "Pa")?;
            result(&sa, "bottom_excess_pressure_pa", native)?.abs()
        }
        Some(p0) => {
            compare(&mut r, "final_settlement_m", "m")?;
            p0.abs()
        }
    };
    let (rms, n) = profile_rms(&profiles(native)?, &profiles(other)?);
    r.push(acceptance.criterion("cross_profile_rms")?.check(
        format!("pressure profiles RMS / pressure scale ({n} points)"),
        0.0,
        rms / scale,
        "-",
    ));
    let qa = sa["results"]["quick_condition"].as_bool().unwrap_or(false);
    let qb = sb["results"]["quick_condition"].as_bool().unwrap_or(true);
    r.push(Check::absolute(
        "quick condition agrees (1 = differs)",
        0.0,
        f64::from(u8::from(qa != qb)),
        0.0,
        "-",
    ));
    Ok(r)
}
