//! `yadefoam compare`: two run folders, quantity by quantity.
//!
//! Only completed runs are compared: each folder must hold a readable `summary.json` with
//! `"status": "completed"`; a missing or damaged summary, or a run that is still running,
//! was interrupted or failed, is an error ([`CompareError`]), never an agreement.
//!
//! Every CSV file of either folder is a quantity of its own: a file present in only one
//! folder fails. A file present in both is aligned on its first column: when that column
//! is strictly increasing in both (time, usually) the rows of A are compared with B
//! linearly interpolated at A's keys, and the two series must span the same range (their
//! first and last keys within half a sample spacing of each other), else the file fails
//! as truncated; otherwise (e.g. `t,z` profiles whose first column repeats) rows are
//! compared one by one, the first column included, and the row counts must be equal
//! (a file with no rows against one with rows fails; two files without rows compare
//! their headers only). The first columns must have the same name. Every column of
//! either header (but the key of a time-aligned file) gets a max absolute and max
//! relative difference (relative to B), or fails when it is in one file only. Numeric
//! leaves of `summary.json` `results` are compared too (but `results.lock_step`, where the
//! engines ran: no result), a leaf present in one run only failing. A quantity fails when
//! |a − b| > atol + rtol·|b| at any row (equal values, including two NaNs or the same
//! infinity, agree).
//!
//! Unreadable input is an error naming the file: a CSV that is empty, has a non-numeric
//! field, a row with the wrong number of fields, or a last row cut short (no final
//! newline: the writer flushes whole rows). Tolerances must be finite and >= 0, and each
//! `--tol FILE:COLUMN=RTOL` must name a compared quantity.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use serde_json::Value;

/// Difference of one quantity.
#[derive(Debug, Clone)]
pub struct QuantityDiff {
    /// `FILE:COLUMN`, `summary.json:results.KEY`, or `FILE` for a file-level problem.
    pub name: String,
    pub max_abs: f64,
    pub max_rel: f64,
    pub rtol: f64,
    pub atol: f64,
    /// Rows compared.
    pub rows: usize,
    pub passed: bool,
    /// Why the quantity fails regardless of its values (a file or column in one run only,
    /// a truncated series, no row in common); `None` for a comparison of values.
    pub problem: Option<String>,
}

impl QuantityDiff {
    fn problem(name: String, why: String) -> Self {
        QuantityDiff {
            name,
            max_abs: 0.0,
            max_rel: 0.0,
            rtol: 0.0,
            atol: 0.0,
            rows: 0,
            passed: false,
            problem: Some(why),
        }
    }
}

/// Errors of a comparison.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{0}: not a folder: give two run folders (each holding summary.json)")]
    NotAFolder(String),
    #[error("{0}: {1}")]
    Read(String, String),
    #[error("{path}: {reason}")]
    Summary { path: String, reason: String },
    #[error(
        "{path}: status is `{status}`: the run did not complete ({why}); compare completed runs"
    )]
    Incomplete {
        path: String,
        status: String,
        why: String,
    },
    #[error("no common quantity between {0} and {1}")]
    NothingInCommon(String, String),
    #[error("bad --tol `{0}`: expected FILE:COLUMN=RTOL, e.g. trajectory.csv:z=1e-6")]
    BadTolerance(String),
    #[error("{option} {value}: a tolerance must be finite and >= 0")]
    BadToleranceValue { option: String, value: String },
    #[error("--tol {0}: `{1}` is given twice")]
    DuplicateTolerance(String, String),
    #[error("--tol {arg}: no quantity `{key}` in the compared runs ({known})")]
    UnknownQuantity {
        arg: String,
        key: String,
        known: String,
    },
}

/// The tolerances of a comparison: a relative and an absolute one for every quantity, and
/// per-quantity relative ones (`--tol FILE:COLUMN=RTOL`).
#[derive(Debug, Clone)]
pub struct Tolerances {
    rtol: f64,
    atol: f64,
    /// Quantity name -> (rtol, the `--tol` argument as given).
    per: BTreeMap<String, (f64, String)>,
}

/// `value` if it is a usable tolerance (finite, >= 0), else an error naming `option`.
pub fn check_tolerance(option: &str, value: f64) -> Result<f64, CompareError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CompareError::BadToleranceValue {
            option: option.into(),
            value: value.to_string(),
        })
    }
}

impl Tolerances {
    /// Check `rtol`, `atol` and parse the `FILE:COLUMN=RTOL` entries of `tols`.
    pub fn new(rtol: f64, atol: f64, tols: &[String]) -> Result<Self, CompareError> {
        let rtol = check_tolerance("--rtol", rtol)?;
        let atol = check_tolerance("--atol", atol)?;
        let mut per = BTreeMap::new();
        for t in tols {
            let bad = || CompareError::BadTolerance(t.clone());
            let (k, v) = t.rsplit_once('=').ok_or_else(bad)?;
            let (file, column) = k.split_once(':').ok_or_else(bad)?;
            if file.trim().is_empty() || column.trim().is_empty() {
                return Err(bad());
            }
            let v: f64 = v.trim().parse().map_err(|_| bad())?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(CompareError::BadToleranceValue {
                    option: "--tol".into(),
                    value: t.clone(),
                });
            }
            if per.insert(k.to_string(), (v, t.clone())).is_some() {
                return Err(CompareError::DuplicateTolerance(t.clone(), k.to_string()));
            }
        }
        Ok(Tolerances { rtol, atol, per })
    }

    /// The relative tolerance of every quantity without its own.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// The absolute tolerance.
    pub fn atol(&self) -> f64 {
        self.atol
    }

    /// The relative tolerance of quantity `name`.
    pub fn rtol_of(&self, name: &str) -> f64 {
        self.per.get(name).map_or(self.rtol, |&(v, _)| v)
    }

    /// Every `--tol` must name one of the quantities in `diffs`.
    fn check_known(&self, diffs: &[QuantityDiff]) -> Result<(), CompareError> {
        for (key, (_, arg)) in &self.per {
            if diffs.iter().any(|d| d.name == *key) {
                continue;
            }
            let file_of = |n: &str| n.split_once(':').map_or(n, |(f, _)| f).to_string();
            let (file, _) = key.split_once(':').unwrap_or((key, ""));
            let files: BTreeSet<String> = diffs.iter().map(|d| file_of(&d.name)).collect();
            let known = if files.contains(file) {
                let columns: Vec<&str> = diffs
                    .iter()
                    .filter_map(|d| d.name.split_once(':'))
                    .filter(|(f, _)| *f == file)
                    .map(|(_, c)| c)
                    .collect();
                format!("quantities of {file}: {}", list(&columns))
            } else {
                let files: Vec<&str> = files.iter().map(String::as_str).collect();
                format!("files: {}", list(&files))
            };
            return Err(CompareError::UnknownQuantity {
                arg: arg.clone(),
                key: key.clone(),
                known,
            });
        }
        Ok(())
    }
}

/// `results` without `lock_step`: how the engines waited and on which CPUs they ran
/// (`backends::placement`), which depends on the machine and the other jobs on it, never
/// on the physics, so two runs of one case on two machines, or at once on one, still agree.
fn without_placement(results: &Value) -> Value {
    let mut r = results.clone();
    if let Value::Object(m) = &mut r {
        m.remove("lock_step");
    }
    r
}

/// `a, b, c`, at most 20 names.
fn list(names: &[&str]) -> String {
    const MAX: usize = 20;
    let mut s = names
        .iter()
        .take(MAX)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > MAX {
        s += &format!(", ... ({} more)", names.len() - MAX);
    }
    s
}

/// Parse `FILE:COLUMN=RTOL` entries (each RTOL finite and >= 0).
pub fn parse_tolerances(tols: &[String]) -> Result<BTreeMap<String, f64>, CompareError> {
    let t = Tolerances::new(0.0, 0.0, tols)?;
    Ok(t.per.into_iter().map(|(k, (v, _))| (k, v)).collect())
}

/// A parsed CSV: header and numeric rows, every row as long as the header.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_table(path: &Path) -> Result<Table, CompareError> {
    let err = |e: String| CompareError::Read(path.display().to_string(), e);
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(err("empty file: no header line".into()));
    }
    // The writer flushes whole rows, each ending with a newline.
    let complete = bytes.ends_with(b"\n");
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| err(e.to_string()))?
        .iter()
        .map(|s| s.trim().to_string())
        .collect();
    let records: Vec<csv::StringRecord> = rdr
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| err(e.to_string()))?;
    if records.is_empty() && !complete {
        return Err(err(
            "the header line is cut short (no final newline): the file was cut while being written"
                .into(),
        ));
    }
    let n = records.len();
    let mut rows = Vec::with_capacity(n);
    for (i, rec) in records.iter().enumerate() {
        let line = rec.position().map_or(i as u64 + 2, |p| p.line());
        let at = format!("row {} (line {line})", i + 1);
        let cut = if i + 1 == n && !complete {
            ": the file ends mid-row (no final newline), it was cut while being written"
        } else {
            ""
        };
        if rec.len() != header.len() {
            return Err(err(format!(
                "{at} has {} fields, the header {}{cut}",
                rec.len(),
                header.len()
            )));
        }
        let row = rec
            .iter()
            .zip(&header)
            .map(|(s, col)| {
                s.trim().parse::<f64>().map_err(|_| {
                    err(format!(
                        "{at}, column `{col}`: `{}` is not a number{cut}",
                        s.trim()
                    ))
                })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if !cut.is_empty() {
            return Err(err(format!("{at} is cut short{cut}")));
        }
        rows.push(row);
    }
    Ok(Table { header, rows })
}

fn linear_at(t: &[f64], y: &[f64], x: f64) -> Option<f64> {
    let n = t.len();
    if n == 0 {
        return None;
    }
    let eps = 1e-12 * t[0].abs().max(t[n - 1].abs());
    if x < t[0] - eps || x > t[n - 1] + eps {
        return None;
    }
    let i = t.partition_point(|&v| v < x);
    if i < n && (t[i] - x).abs() <= 1e-12 * x.abs().max(1e-30) {
        return Some(y[i]);
    }
    if i == 0 {
        return Some(y[0]);
    }
    if i >= n {
        return Some(y[n - 1]);
    }
    let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
    Some(y[i - 1] + w * (y[i] - y[i - 1]))
}

/// `(|a − b|, within tolerance)`; equal values (two NaNs, the same infinity) agree.
fn agree(a: f64, b: f64, atol: f64, rtol: f64) -> (f64, bool) {
    if a == b || (a.is_nan() && b.is_nan()) {
        return (0.0, true);
    }
    let d = (a - b).abs();
    (d, d <= atol + rtol * b.abs())
}

/// The larger of `m` and `d`, NaN once either is.
fn worse(m: f64, d: f64) -> f64 {
    if m.is_nan() || d.is_nan() {
        f64::NAN
    } else {
        m.max(d)
    }
}

/// Relative difference `d / |b|` (infinite for a difference to zero).
fn relative(d: f64, b: f64) -> f64 {
    if d == 0.0 {
        0.0
    } else {
        d / b.abs()
    }
}

/// Why two time-aligned series do not span the same range, if they do not: their first
/// (last) keys must agree within half the larger first (last) sample spacing.
fn range_problem(key: &str, ta: &Table, tb: &Table) -> Option<String> {
    let keys = |t: &Table| -> Vec<f64> { t.rows.iter().map(|r| r[0]).collect() };
    let (ka, kb) = (keys(ta), keys(tb));
    let (a0, a1, b0, b1) = (ka[0], ka[ka.len() - 1], kb[0], kb[kb.len() - 1]);
    let first_gap = |k: &[f64]| if k.len() > 1 { k[1] - k[0] } else { 0.0 };
    let last_gap = |k: &[f64]| {
        if k.len() > 1 {
            k[k.len() - 1] - k[k.len() - 2]
        } else {
            0.0
        }
    };
    let eps = 1e-9 * a0.abs().max(a1.abs()).max(b0.abs()).max(b1.abs());
    let start_tol = 0.5 * first_gap(&ka).max(first_gap(&kb)) + eps;
    let end_tol = 0.5 * last_gap(&ka).max(last_gap(&kb)) + eps;
    let mut why = Vec::new();
    if (a1 - b1).abs() > end_tol {
        why.push(if a1 < b1 {
            "A ends early"
        } else {
            "B ends early"
        });
    }
    if (a0 - b0).abs() > start_tol {
        why.push(if a0 > b0 {
            "A starts late"
        } else {
            "B starts late"
        });
    }
    if why.is_empty() {
        return None;
    }
    Some(format!(
        "`{key}` spans {a0}..{a1} in A but {b0}..{b1} in B, rows {} vs {}: {} (truncated?)",
        ka.len(),
        kb.len(),
        why.join(", ")
    ))
}

/// Compare the CSV `name` of both runs into `out`.
fn compare_tables(
    name: &str,
    ta: &Table,
    tb: &Table,
    tol: &Tolerances,
    out: &mut Vec<QuantityDiff>,
) {
    let (na, nb) = (ta.rows.len(), tb.rows.len());
    if ta.header[0] != tb.header[0] {
        out.push(QuantityDiff::problem(
            name.into(),
            format!(
                "first column is `{}` in A but `{}` in B",
                ta.header[0], tb.header[0]
            ),
        ));
        return;
    }
    // Time-aligned when the first column is strictly increasing in both; else row by row.
    let mono = |t: &Table| t.rows.windows(2).all(|w| w[1][0] > w[0][0]);
    let aligned = na > 0 && nb > 0 && mono(ta) && mono(tb);
    if aligned {
        if let Some(why) = range_problem(&ta.header[0], ta, tb) {
            out.push(QuantityDiff::problem(name.into(), why));
        }
    } else if na != nb {
        out.push(QuantityDiff::problem(
            name.into(),
            format!(
                "rows {na} vs {nb}: {} has fewer (truncated?)",
                if na < nb { "A" } else { "B" }
            ),
        ));
    }
    let first = usize::from(aligned);
    let (atol, tb_t) = (tol.atol(), tb.rows.iter().map(|r| r[0]).collect::<Vec<_>>());
    for (ca, col) in ta.header.iter().enumerate().skip(first) {
        let key = format!("{name}:{col}");
        let Some(cb) = tb.header.iter().position(|h| h == col) else {
            out.push(QuantityDiff::problem(key, "column only in A".into()));
            continue;
        };
        if na == 0 || nb == 0 {
            continue; // reported for the file
        }
        let rt = tol.rtol_of(&key);
        let (mut max_abs, mut max_rel, mut rows, mut passed) = (0.0f64, 0.0f64, 0usize, true);
        let tb_y: Vec<f64> = tb.rows.iter().map(|r| r[cb]).collect();
        for (k, r) in ta.rows.iter().enumerate() {
            let yb = if aligned {
                linear_at(&tb_t, &tb_y, r[0])
            } else {
                tb_y.get(k).copied()
            };
            let Some(yb) = yb else { continue };
            let (d, ok) = agree(r[ca], yb, atol, rt);
            max_abs = worse(max_abs, d);
            max_rel = worse(max_rel, relative(d, yb));
            passed &= ok;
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
            problem: (rows == 0).then(|| "no row in common".to_string()),
        });
    }
    for col in tb.header.iter().skip(first) {
        if !ta.header.contains(col) {
            out.push(QuantityDiff::problem(
                format!("{name}:{col}"),
                "column only in B".into(),
            ));
        }
    }
}

/// The `results` of the `summary.json` of run folder `dir`, which must be a completed run.
fn read_summary(dir: &Path) -> Result<Value, CompareError> {
    let path = dir.join("summary.json");
    let fail = |reason: String| CompareError::Summary {
        path: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        fail(if e.kind() == std::io::ErrorKind::NotFound {
            "missing: not a run folder, or the run never started".into()
        } else {
            format!("cannot be read: {e}")
        })
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        fail(format!(
            "not valid JSON ({e}): the file is damaged or was cut short"
        ))
    })?;
    let Some(status) = v.get("status").and_then(Value::as_str) else {
        return Err(fail(
            "no `status` string: not the summary.json of a yadefoam run".into(),
        ));
    };
    if status != "completed" {
        let why = match (status, v.get("error").and_then(Value::as_str)) {
            ("failed", Some(e)) => format!("it failed: {e}"),
            ("failed", None) => "it failed".into(),
            _ => "interrupted or still running".into(),
        };
        return Err(CompareError::Incomplete {
            path: path.display().to_string(),
            status: status.into(),
            why,
        });
    }
    Ok(v.get("results").cloned().unwrap_or(Value::Null))
}

/// The CSV files of `dir`, sorted.
fn list_csv(dir: &Path) -> Result<BTreeSet<String>, CompareError> {
    Ok(std::fs::read_dir(dir)
        .map_err(|e| CompareError::Read(dir.display().to_string(), e.to_string()))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv"))
        .collect())
}

/// Compare two run folders, A = `a` and B = `b` (the names [`QuantityDiff::problem`]
/// uses). Errors when either is not a completed run, a file cannot be read, nothing is
/// in common, or a per-quantity tolerance names no compared quantity.
pub fn compare_runs(
    a: &Path,
    b: &Path,
    tol: &Tolerances,
) -> Result<Vec<QuantityDiff>, CompareError> {
    for d in [a, b] {
        if !d.is_dir() {
            return Err(CompareError::NotAFolder(d.display().to_string()));
        }
    }
    let ra = read_summary(a)?;
    let rb = read_summary(b)?;
    let mut out = Vec::new();
    let (fa, fb) = (list_csv(a)?, list_csv(b)?);
    for name in fa.union(&fb) {
        match (fa.contains(name), fb.contains(name)) {
            (true, true) => {
                let ta = read_table(&a.join(name))?;
                let tb = read_table(&b.join(name))?;
                compare_tables(name, &ta, &tb, tol, &mut out);
            }
            (true, false) => out.push(QuantityDiff::problem(
                name.clone(),
                "file only in A (missing in B)".into(),
            )),
            _ => out.push(QuantityDiff::problem(
                name.clone(),
                "file only in B (missing in A)".into(),
            )),
        }
    }
    // summary.json results.
    let mut la = BTreeMap::new();
    let mut lb = BTreeMap::new();
    leaves("results", &without_placement(&ra), &mut la);
    leaves("results", &without_placement(&rb), &mut lb);
    let keys: BTreeSet<&String> = la.keys().chain(lb.keys()).collect();
    for k in keys {
        let key = format!("summary.json:{k}");
        match (la.get(k), lb.get(k)) {
            (Some(va), Some(vb)) => {
                let rt = tol.rtol_of(&key);
                let (d, passed) = agree(*va, *vb, tol.atol(), rt);
                out.push(QuantityDiff {
                    name: key,
                    max_abs: d,
                    max_rel: relative(d, *vb),
                    rtol: rt,
                    atol: tol.atol(),
                    rows: 1,
                    passed,
                    problem: None,
                });
            }
            (Some(_), None) => out.push(QuantityDiff::problem(
                key,
                "only in A's results (missing or not a number in B)".into(),
            )),
            _ => out.push(QuantityDiff::problem(
                key,
                "only in B's results (missing or not a number in A)".into(),
            )),
        }
    }
    if out.is_empty() {
        return Err(CompareError::NothingInCommon(
            a.display().to_string(),
            b.display().to_string(),
        ));
    }
    tol.check_known(&out)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn table(path: &Path, text: &str) -> Result<Table, CompareError> {
        std::fs::write(path, text).unwrap();
        read_table(path)
    }

    fn tab(header: &str, rows: &[&[f64]]) -> Table {
        Table {
            header: header.split(',').map(String::from).collect(),
            rows: rows.iter().map(|r| r.to_vec()).collect(),
        }
    }

    #[test]
    fn compare_tolerances_must_be_finite_and_non_negative() {
        for (r, a) in [(f64::NAN, 0.0), (-1.0, 0.0), (f64::INFINITY, 0.0)] {
            let e = Tolerances::new(r, a, &[]).unwrap_err().to_string();
            assert!(
                e.starts_with("--rtol ") && e.contains("finite and >= 0"),
                "{e}"
            );
        }
        for a in [f64::NAN, -1e-9] {
            let e = Tolerances::new(1e-6, a, &[]).unwrap_err().to_string();
            assert!(
                e.starts_with("--atol ") && e.contains("finite and >= 0"),
                "{e}"
            );
        }
        for t in ["a.csv:x=nan", "a.csv:x=-1", "a.csv:x=inf"] {
            let e = Tolerances::new(1e-6, 0.0, &[t.into()])
                .unwrap_err()
                .to_string();
            assert_eq!(e, format!("--tol {t}: a tolerance must be finite and >= 0"));
        }
        for t in ["a.csv:x", "x=1", ":x=1", "a.csv:=1", "a.csv:x=abc"] {
            let e = Tolerances::new(1e-6, 0.0, &[t.into()]).unwrap_err();
            assert!(matches!(e, CompareError::BadTolerance(_)), "{t}: {e}");
        }
        let e = Tolerances::new(1e-6, 0.0, &["a.csv:x=1".into(), "a.csv:x=2".into()]);
        assert!(matches!(e, Err(CompareError::DuplicateTolerance(..))));
        let t = Tolerances::new(1e-6, 0.0, &["a.csv:x=1e-3".into()]).unwrap();
        assert_eq!(t.rtol_of("a.csv:x"), 1e-3);
        assert_eq!(t.rtol_of("a.csv:y"), 1e-6);
        assert_eq!(
            parse_tolerances(&["a.csv:x=0".into()]).unwrap()["a.csv:x"],
            0.0
        );
    }

    #[test]
    fn compare_unknown_tolerance_lists_what_exists() {
        let diffs = vec![
            QuantityDiff::problem("a.csv:x".into(), String::new()),
            QuantityDiff::problem("b.csv:y".into(), String::new()),
        ];
        let t = Tolerances::new(1e-6, 0.0, &["nofile.csv:x=1".into()]).unwrap();
        assert_eq!(
            t.check_known(&diffs).unwrap_err().to_string(),
            "--tol nofile.csv:x=1: no quantity `nofile.csv:x` in the compared runs \
             (files: a.csv, b.csv)"
        );
        let t = Tolerances::new(1e-6, 0.0, &["a.csv:z=1".into()]).unwrap();
        assert!(t
            .check_known(&diffs)
            .unwrap_err()
            .to_string()
            .ends_with("(quantities of a.csv: x)"));
        let t = Tolerances::new(1e-6, 0.0, &["b.csv:y=1".into()]).unwrap();
        t.check_known(&diffs).unwrap();
    }

    #[test]
    fn compare_read_table_reports_damaged_rows() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("s.csv");
        let t = table(&p, "t,x\n0e0,1e0\n1e0,2e0\n").unwrap();
        assert_eq!(t.header, ["t", "x"]);
        assert_eq!(t.rows, vec![vec![0.0, 1.0], vec![1.0, 2.0]]);
        let e = |text: &str| table(&p, text).err().unwrap().to_string();
        let cut = e("t,x\n0e0,1e0\n1e0,2e");
        assert!(
            cut.contains("s.csv") && cut.contains("row 2 (line 3)") && cut.contains("mid-row"),
            "{cut}"
        );
        let cut = e("t,x\n0e0,1e0\n1e0");
        assert!(
            cut.contains("row 2 (line 3) has 1 fields, the header 2"),
            "{cut}"
        );
        let cut = e("t,x\n0e0,1e0\n1e0,2.5");
        assert!(cut.contains("row 2 (line 3) is cut short"), "{cut}");
        let bad = e("t,x\n0e0,abc\n");
        assert!(
            bad.contains("row 1 (line 2), column `x`: `abc` is not a number"),
            "{bad}"
        );
        assert!(e("").contains("empty file"));
        assert!(e("t,x").contains("header line is cut short"));
    }

    #[test]
    fn compare_time_ranges_must_match() {
        let a = tab("t,x", &[&[0.0, 1.0], &[0.5, 1.0], &[1.0, 1.0]]);
        let b = tab("t,x", &[&[0.0, 1.0], &[0.5, 1.0]]);
        let why = range_problem("t", &b, &a).unwrap();
        assert!(
            why.contains("A ends early") && why.contains("rows 2 vs 3"),
            "{why}"
        );
        assert!(range_problem("t", &a, &b).unwrap().contains("B ends early"));
        assert!(range_problem("t", &a, &a).is_none());
        // Another sampling of the same range agrees.
        let c = tab(
            "t,x",
            &[&[0.0, 1.0], &[0.25, 1.0], &[0.75, 1.0], &[1.0, 1.0]],
        );
        assert!(range_problem("t", &a, &c).is_none());
        let late = tab("t,x", &[&[0.5, 1.0], &[1.0, 1.0]]);
        assert!(range_problem("t", &late, &a)
            .unwrap()
            .contains("A starts late"));
    }

    #[test]
    fn compare_values_agree_when_equal_or_within_tolerance() {
        assert_eq!(agree(1.0, 1.0, 0.0, 0.0), (0.0, true));
        assert!(agree(f64::NAN, f64::NAN, 0.0, 0.0).1);
        assert!(agree(f64::INFINITY, f64::INFINITY, 0.0, 0.0).1);
        assert!(!agree(f64::NAN, 1.0, 1.0, 1.0).1);
        assert!(agree(1.0 + 1e-9, 1.0, 0.0, 1e-6).1);
        assert!(!agree(1.1, 1.0, 0.0, 1e-6).1);
        assert!(worse(0.0, f64::NAN).is_nan());
        assert_eq!(relative(1.0, 0.0), f64::INFINITY);
        assert_eq!(linear_at(&[0.0, 1.0], &[0.0, 2.0], 0.25), Some(0.5));
        assert_eq!(linear_at(&[0.0, 1.0], &[0.0, 2.0], 1.5), None);
        assert_eq!(linear_at(&[-2.0, -1.0], &[0.0, 2.0], -1.0), Some(2.0));
    }
}
