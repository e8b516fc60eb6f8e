//! Verification table: reference against computed values with a stated tolerance.
//!
//! Every verification run collects [`Check`]s into a [`Report`], prints it as an aligned table
//! (quantity, reference, computed, relative error, tolerance, unit, PASS/FAIL) and saves it as
//! JSON next to the run's outputs. A tolerance is either relative (|c − r| ≤ tol·|r|) or
//! absolute (|c − r| ≤ tol, in the quantity's unit), a lower bound (c ≥ r) or informational
//! (reported, never fails); always say why a tolerance has its value (or why there is none) in
//! the `note`.

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Tolerance of one check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "value", rename_all = "snake_case")]
pub enum Tolerance {
    /// |computed − reference| ≤ value · |reference|.
    Relative(f64),
    /// |computed − reference| ≤ value (in the check's unit).
    Absolute(f64),
    /// computed ≥ reference (a lower bound, e.g. a convergence ratio).
    AtLeast,
    /// Reported for information only (no acceptance criterion; always passes). The note says
    /// why the quantity has no tolerance.
    Info,
}

impl fmt::Display for Tolerance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tolerance::Relative(v) => write!(f, "rel {v:.1e}"),
            Tolerance::Absolute(v) => write!(f, "abs {v:.1e}"),
            Tolerance::AtLeast => write!(f, ">= ref"),
            Tolerance::Info => write!(f, "info"),
        }
    }
}

/// One compared quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is compared, e.g. "apex z (viscous 0.3)".
    pub quantity: String,
    /// Reference value.
    pub reference: f64,
    /// Computed value.
    pub computed: f64,
    /// Allowed deviation.
    pub tolerance: Tolerance,
    /// Unit of reference and computed ("-" if dimensionless).
    pub unit: String,
    /// Why the tolerance has its value / where the reference comes from.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

impl Check {
    /// A check with the given tolerance.
    pub fn new(
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        tolerance: Tolerance,
        unit: impl Into<String>,
    ) -> Self {
        Check {
            quantity: quantity.into(),
            reference,
            computed,
            tolerance,
            unit: unit.into(),
            note: String::new(),
        }
    }

    /// A check with a relative tolerance.
    pub fn relative(
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        tol: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check::new(
            quantity,
            reference,
            computed,
            Tolerance::Relative(tol),
            unit,
        )
    }

    /// An informational entry (no tolerance, never fails).
    pub fn info(
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check::new(quantity, reference, computed, Tolerance::Info, unit)
    }

    /// A check with an absolute tolerance.
    pub fn absolute(
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        tol: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check::new(
            quantity,
            reference,
            computed,
            Tolerance::Absolute(tol),
            unit,
        )
    }

    /// A check that `computed` reproduces a printed `reference` to its `decimals` decimal
    /// places: absolute tolerance half a unit of the last printed digit (plus 1e-12 of the value
    /// for floating-point rounding of the comparison itself).
    pub fn printed(
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        decimals: i32,
        unit: impl Into<String>,
    ) -> Self {
        let tol = 0.5 * 10f64.powi(-decimals) + 1e-12 * reference.abs();
        Check::absolute(quantity, reference, computed, tol, unit)
            .with_note(format!("printed to {decimals} decimals"))
    }

    /// Attach a note.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }

    /// |computed − reference|.
    pub fn abs_error(&self) -> f64 {
        (self.computed - self.reference).abs()
    }

    /// |computed − reference| / |reference| (infinite if the reference is 0 and they differ).
    pub fn rel_error(&self) -> f64 {
        let e = self.abs_error();
        if e == 0.0 {
            0.0
        } else {
            e / self.reference.abs()
        }
    }

    /// Whether the computed value lies within the tolerance (false for NaN).
    pub fn passed(&self) -> bool {
        let e = self.abs_error();
        match self.tolerance {
            Tolerance::Relative(t) => e <= t * self.reference.abs(),
            Tolerance::Absolute(t) => e <= t,
            Tolerance::AtLeast => self.computed >= self.reference,
            Tolerance::Info => true,
        }
    }
}

/// A titled list of checks.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Title of the table.
    pub title: String,
    /// The checks, in insertion order.
    pub checks: Vec<Check>,
}

/// Report serialisation or file error.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// JSON encoding failed.
    #[error("JSON encoding: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing the file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

impl Report {
    /// An empty report.
    pub fn new(title: impl Into<String>) -> Self {
        Report {
            title: title.into(),
            checks: Vec::new(),
        }
    }

    /// Append a check.
    pub fn push(&mut self, check: Check) -> &mut Self {
        self.checks.push(check);
        self
    }

    /// Whether every check passed.
    pub fn all_passed(&self) -> bool {
        self.checks.iter().all(Check::passed)
    }

    /// The failed checks.
    pub fn failures(&self) -> Vec<&Check> {
        self.checks.iter().filter(|c| !c.passed()).collect()
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> Result<String, ReportError> {
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// Write the pretty JSON to `path`.
    pub fn write_json(&self, path: &Path) -> Result<(), ReportError> {
        std::fs::write(path, self.to_json()?).map_err(|source| ReportError::Io {
            path: path.display().to_string(),
            source,
        })
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let qw = self
            .checks
            .iter()
            .map(|c| c.quantity.chars().count())
            .chain(std::iter::once("quantity".len()))
            .max()
            .unwrap_or(8);
        let uw = self
            .checks
            .iter()
            .map(|c| c.unit.chars().count())
            .chain(std::iter::once("unit".len()))
            .max()
            .unwrap_or(4);
        writeln!(f, "{}", self.title)?;
        let header = format!(
            "{:<qw$}  {:>14}  {:>14}  {:>10}  {:>11}  {:<uw$}  {}",
            "quantity", "reference", "computed", "rel. error", "tolerance", "unit", "result"
        );
        writeln!(f, "{header}")?;
        writeln!(f, "{}", "-".repeat(header.chars().count()))?;
        for c in &self.checks {
            writeln!(
                f,
                "{:<qw$}  {:>14.7e}  {:>14.7e}  {:>10.2e}  {:>11}  {:<uw$}  {}",
                c.quantity,
                c.reference,
                c.computed,
                c.rel_error(),
                c.tolerance.to_string(),
                c.unit,
                match (c.tolerance, c.passed()) {
                    (Tolerance::Info, _) => "info",
                    (_, true) => "PASS",
                    (_, false) => "FAIL",
                }
            )?;
        }
        let failed = self.failures().len();
        write!(
            f,
            "{} checks, {} passed, {} failed",
            self.checks.len(),
            self.checks.len() - failed,
            failed
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_fail_and_json_roundtrip() {
        let mut r = Report::new("demo");
        r.push(Check::relative("a", 1.0, 1.0 + 1e-7, 1e-6, "m"));
        r.push(Check::absolute("b", 0.0, 0.2, 0.1, "Pa"));
        r.push(Check::printed("c", 0.42835, 0.428354, 5, "s"));
        r.push(Check::relative("nan", 1.0, f64::NAN, 1.0, "-"));
        r.push(Check::info("i", 1.0, 5.0, "-"));
        assert!(r.checks[4].passed());
        assert!(r.to_string().contains("info"));
        r.checks.pop();
        assert!(r.checks[0].passed());
        assert!(!r.checks[1].passed());
        assert!(r.checks[2].passed());
        assert!(!r.checks[3].passed());
        assert_eq!(r.failures().len(), 2);
        let table = r.to_string();
        assert!(table.contains("FAIL") && table.contains("PASS"));
        assert!(table.ends_with("4 checks, 2 passed, 2 failed"));
        let json = Report {
            checks: r.checks[..3].to_vec(),
            ..r.clone()
        }
        .to_json()
        .unwrap();
        let back: Report = serde_json::from_str(&json).unwrap();
        assert_eq!(back.checks.len(), 3);
        assert_eq!(back.checks[1].tolerance, Tolerance::Absolute(0.1));
    }
}
