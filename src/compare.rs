//! `yadefoam compare`: two run folders, quantity by quantity.
//!
//! Every CSV file present in both folders is aligned on its first column (time, or any
//! monotone key such as `t,z` pairs compared row by row when the first column repeats),
//! and every common column gets a max absolute and max relative difference. Numeric
//! leaves of `summary.json` `results` are compared too. A quantity fails when
//! |a − b| > atol + rtol·|b| at any row.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

/// Difference of one quantity.
#[derive(Debug, Clone)]
pub struct QuantityDiff {
    pub name: String,
    pub max_abs: f64,
    pub max_rel: f64,
    pub rtol: f64,
    pub atol: f64,
    pub rows: usize,
    pub passed: bool,
}

/// Errors of a comparison.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{0}: {1}")]
    Read(String, String),
    #[error("no common quantity between {0} and {1}")]
    NothingInCommon(String, String),
    #[error("bad --tol `{0}`: expected FILE:COLUMN=RTOL, e.g. trajectory.csv:z=1e-6")]
    BadTolerance(String),
}

/// A parsed CSV: header and numeric rows.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_table(path: &Path) -> Result<Table, CompareError> {
    let err = |e: String| CompareError::Read(path.display().to_string(), e);
    let mut rdr = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| err(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| err(e.to_string()))?;
        let row: Result<Vec<f64>, _> = rec.iter().map(|s| s.trim().parse::<f64>()).collect();
        rows.push(row.map_err(|_| err(format!("row {} is not numeric", i + 2)))?);
    }
    Ok(Table { header, rows })
}

/// Parse `FILE:COLUMN=RTOL` entries.
pub fn parse_tolerances(tols: &[String]) -> Result<BTreeMap<String, f64>, CompareError> {
    let mut map = BTreeMap::new();
    for t in tols {
        let (k, v) = t
            .split_once('=')
            .ok_or_else(|| CompareError::BadTolerance(t.clone()))?;
        let v: f64 = v
            .parse()
            .map_err(|_| CompareError::BadTolerance(t.clone()))?;
        if !k.contains(':') || !(v >= 0.0) {
            return Err(CompareError::BadTolerance(t.clone()));
        }
        map.insert(k.to_string(), v);
    }
    Ok(map)
}

fn linear_at(t: &[f64], y: &[f64], x: f64) -> Option<f64> {
    if t.is_empty()
        || x < t[0] - 1e-12 * t[0].abs().max(1e-300)
        || x > t[t.len() - 1] * (1.0 + 1e-12) + 1e-300
    {
        return None;
    }
    let i = t.partition_point(|&v| v < x);
    if i < t.len() && (t[i] - x).abs() <= 1e-12 * x.abs().max(1e-30) {
        return Some(y[i]);
    }
    if i == 0 {
        return Some(y[0]);
    }
    if i >= t.len() {
        return Some(y[t.len() - 1]);
    }
    let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
    Some(y[i - 1] + w * (y[i] - y[i - 1]))
}

/// Compare two run folders.
pub fn compare_runs(
    a: &Path,
    b: &Path,
    rtol: f64,
    atol: f64,
    tols: &BTreeMap<String, f64>,
) -> Result<Vec<QuantityDiff>, CompareError> {
    let mut out = Vec::new();
    let list = |d: &Path| -> Result<Vec<String>, CompareError> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .map_err(|e| CompareError::Read(d.display().to_string(), e.to_string()))?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".csv"))
            .collect();
        v.sort();
        Ok(v)
    };
    let fa = list(a)?;
    let fb = list(b)?;
    for name in fa.iter().filter(|n| fb.contains(n)) {
        let ta = read_table(&a.join(name))?;
        let tb = read_table(&b.join(name))?;
        if ta.header.is_empty() || ta.rows.is_empty() || tb.rows.is_empty() {
            continue;
        }
        // Time-aligned when the first column is strictly increasing in both; else row by row.
        let mono = |t: &Table| t.rows.windows(2).all(|w| w[1][0] > w[0][0]);
        let aligned = mono(&ta) && mono(&tb);
        for (ca, col) in ta.header.iter().enumerate().skip(1) {
            let Some(cb) = tb.header.iter().position(|h| h == col) else {
                continue;
            };
            let key = format!("{name}:{col}");
            let rt = tols.get(&key).copied().unwrap_or(rtol);
            let (mut max_abs, mut max_rel, mut rows, mut passed) = (0.0f64, 0.0f64, 0usize, true);
            let tb_t: Vec<f64> = tb.rows.iter().map(|r| r[0]).collect();
            let tb_y: Vec<f64> = tb.rows.iter().map(|r| r[cb]).collect();
            for (k, r) in ta.rows.iter().enumerate() {
                let yb = if aligned {
                    linear_at(&tb_t, &tb_y, r[0])
                } else {
                    tb.rows.get(k).map(|rb| rb[cb])
                };
                let Some(yb) = yb else { continue };
                let d = (r[ca] - yb).abs();
                max_abs = max_abs.max(d);
                if yb != 0.0 {
                    max_rel = max_rel.max(d / yb.abs());
                }
                if !(d <= atol + rt * yb.abs()) {
                    passed = false;
                }
                rows += 1;
            }
            out.push(QuantityDiff {
                name: key,
                max_abs,
                max_rel,
                rtol: rt,
                atol,
                rows,
                passed: passed && rows > 0,
            });
        }
    }
    // summary.json results.
    let read_json = |d: &Path| -> Option<Value> {
        let text = std::fs::read_to_string(d.join("summary.json")).ok()?;
        serde_json::from_str::<Value>(&text)
            .ok()
            .map(|v| v["results"].clone())
    };
    if let (Some(ra), Some(rb)) = (read_json(a), read_json(b)) {
        let mut la = BTreeMap::new();
        let mut lb = BTreeMap::new();
        leaves("results", &ra, &mut la);
        leaves("results", &rb, &mut lb);
        for (k, va) in &la {
            if let Some(vb) = lb.get(k) {
                let key = format!("summary.json:{k}");
                let rt = tols.get(&key).copied().unwrap_or(rtol);
                let d = (va - vb).abs();
                out.push(QuantityDiff {
                    name: key,
                    max_abs: d,
                    max_rel: if *vb != 0.0 { d / vb.abs() } else { 0.0 },
                    rtol: rt,
                    atol,
                    rows: 1,
                    passed: d <= atol + rt * vb.abs(),
                });
            }
        }
    }
    if out.is_empty() {
        return Err(CompareError::NothingInCommon(
            a.display().to_string(),
            b.display().to_string(),
        ));
    }
    Ok(out)
}

fn leaves(prefix: &str, v: &Value, out: &mut BTreeMap<String, f64>) {
    match v {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.insert(prefix.to_string(), x);
            }
        }
        Value::Bool(b) => {
            out.insert(prefix.to_string(), f64::from(u8::from(*b)));
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(&format!("{prefix}[{i}]"), x, out);
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                leaves(&format!("{prefix}.{k}"), x, out);
            }
        }
        _ => {}
    }
}
