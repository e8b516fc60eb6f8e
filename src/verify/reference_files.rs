//! The reference data of a case, read from its folder `reference/<case>/` (found by
//! [`crate::reference::case_dir`], the one place that knows where `reference/` is). Each
//! number lives once, in one of two files, one format per kind of data; each case's
//! `README.md` documents its columns and keys and names their source:
//!
//! * `reference.csv`: the tables of the source (one row per table row, a header row naming
//!   the columns). A value keeps its printed digits ([`Row::printed`]); an empty field is "no
//!   value". A `tolerance` column, where present, is the acceptance criterion of the row,
//!   explained by its `note` column; a `typo` column names the columns of the row whose
//!   printed value is a typo of the source (`;`-separated).
//! * `reference.toml`: keyed data. `[acceptance.<check>]` is the acceptance criterion of a
//!   check whose reference is computed by a law (`kind` = `relative`, `absolute` or
//!   `at_least`, `tolerance`, and a `note` saying why); `[values.<name>]` a printed scalar of
//!   the source (`value`, printed `decimals`, `unit`, `source`); `[[derived]]` a value the
//!   specification computes from the case parameters, with its `inputs`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Deserialize;

use super::report::{Check, Tolerance};

/// `reference/<case>/reference.csv`.
#[derive(Debug, Clone)]
pub struct ReferenceTable {
    path: PathBuf,
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// One row of a [`ReferenceTable`].
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    table: &'a ReferenceTable,
    index: usize,
}

/// A number as printed: its value and its number of decimals (digits after the point, of
/// the mantissa in exponent notation, less the exponent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Printed {
    pub value: f64,
    pub decimals: i32,
}

impl Printed {
    /// Parse `text` ("0.123456" → 6 decimals, "2.0e5" → −4, "1.0000" → 4).
    pub fn parse(text: &str) -> Option<Printed> {
        let text = text.trim();
        let value: f64 = text.parse().ok()?;
        let (mantissa, exponent) = match text.find(['e', 'E']) {
            Some(i) => (&text[..i], text[i + 1..].parse::<i32>().ok()?),
            None => (text, 0),
        };
        let decimals = mantissa
            .find('.')
            .map_or(0, |p| (mantissa.len() - p - 1) as i32);
        Some(Printed {
            value,
            decimals: decimals - exponent,
        })
    }
}

impl ReferenceTable {
    /// `reference/<case>/reference.csv`.
    pub fn load(case: &str) -> Result<Self> {
        Self::read(&crate::reference::case_dir(case)?.join("reference.csv"))
    }

    /// Read the table at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let mut rdr = csv::Reader::from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let headers = rdr
            .headers()
            .with_context(|| format!("{}: no header row", path.display()))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let rows = rdr
            .records()
            .enumerate()
            .map(|(i, r)| {
                r.map(|r| r.iter().map(|f| f.trim().to_string()).collect())
                    .with_context(|| format!("{}: row {}", path.display(), i + 2))
            })
            .collect::<Result<_>>()?;
        Ok(ReferenceTable {
            path: path.to_path_buf(),
            headers,
            rows,
        })
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// All rows, in file order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        (0..self.rows.len()).map(|index| Row { table: self, index })
    }

    /// The rows whose `column` is `value`.
    pub fn rows_where<'a>(
        &'a self,
        column: &'a str,
        value: &'a str,
    ) -> impl Iterator<Item = Row<'a>> + 'a {
        self.rows()
            .filter(move |r| r.text(column).is_ok_and(|t| t == value))
    }
}

impl<'a> Row<'a> {
    fn place(&self, column: &str) -> String {
        format!(
            "{}: row {}, column `{column}`",
            self.table.path.display(),
            self.index + 2
        )
    }

    /// The text of `column` (trimmed; empty for an empty field).
    pub fn text(&self, column: &str) -> Result<&'a str> {
        let c = self
            .table
            .headers
            .iter()
            .position(|h| h == column)
            .with_context(|| format!("{}: no column `{column}`", self.table.path.display()))?;
        Ok(self.table.rows[self.index]
            .get(c)
            .map(String::as_str)
            .unwrap_or(""))
    }

    /// The number in `column`, or `None` for an empty field.
    pub fn optional(&self, column: &str) -> Result<Option<f64>> {
        let t = self.text(column)?;
        if t.is_empty() {
            return Ok(None);
        }
        t.parse()
            .map(Some)
            .with_context(|| format!("{}: `{t}` is not a number", self.place(column)))
    }

    /// The number in `column`.
    pub fn number(&self, column: &str) -> Result<f64> {
        self.optional(column)?
            .with_context(|| format!("{}: empty", self.place(column)))
    }

    /// The number in `column` with its printed decimals.
    pub fn printed(&self, column: &str) -> Result<Printed> {
        let t = self.text(column)?;
        Printed::parse(t).with_context(|| format!("{}: `{t}` is not a number", self.place(column)))
    }

    /// Whether the row marks the printed value of `column` as a typo of the source (its
    /// `typo` column lists `column`).
    pub fn is_typo(&self, column: &str) -> bool {
        self.text("typo")
            .is_ok_and(|t| t.split(';').any(|c| c.trim() == column))
    }
}

/// How a [`Criterion`] compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CriterionKind {
    /// |computed − reference| ≤ tolerance · |reference|.
    Relative,
    /// |computed − reference| ≤ tolerance (in the check's unit, or of the scale the note names).
    Absolute,
    /// computed ≥ tolerance (a lower bound).
    AtLeast,
}

/// `[acceptance.<check>]`: the acceptance criterion of one check.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    pub kind: CriterionKind,
    pub tolerance: f64,
    /// Why the tolerance has its value.
    pub note: String,
}

impl Criterion {
    /// The check of `computed` against `reference` with this criterion and its note (for
    /// [`CriterionKind::AtLeast`] the bound is the tolerance and `reference` is not used).
    pub fn check(
        &self,
        quantity: impl Into<String>,
        reference: f64,
        computed: f64,
        unit: &str,
    ) -> Check {
        let (reference, tolerance) = match self.kind {
            CriterionKind::Relative => (reference, Tolerance::Relative(self.tolerance)),
            CriterionKind::Absolute => (reference, Tolerance::Absolute(self.tolerance)),
            CriterionKind::AtLeast => (self.tolerance, Tolerance::AtLeast),
        };
        Check::new(quantity, reference, computed, tolerance, unit).with_note(self.note.clone())
    }
}

/// `[values.<name>]`: a printed scalar of the source.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedValue {
    pub value: f64,
    /// Printed decimals (the value is compared to this many digits).
    #[serde(default)]
    pub decimals: Option<i32>,
    pub unit: String,
    /// Where it is printed.
    pub source: String,
}

/// `[[derived]]`: a value the specification computes from the case parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Derived {
    /// What it is (`ergun_pressure_drop`, …; documented in the case's README).
    pub quantity: String,
    /// The inputs that differ from the case parameters (porosity, velocity, …).
    #[serde(default)]
    pub inputs: BTreeMap<String, f64>,
    pub value: f64,
    /// Printed decimals.
    pub decimals: i32,
    pub unit: String,
    /// Where it is printed, or why it is what it is.
    #[serde(default)]
    pub note: String,
}

impl Derived {
    /// Input `name`.
    pub fn input(&self, name: &str) -> Result<f64> {
        self.inputs
            .get(name)
            .copied()
            .with_context(|| format!("derived `{}` has no input `{name}`", self.quantity))
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValuesFile {
    #[serde(default)]
    acceptance: BTreeMap<String, Criterion>,
    #[serde(default)]
    values: BTreeMap<String, PrintedValue>,
    #[serde(default)]
    derived: Vec<Derived>,
}

/// `reference/<case>/reference.toml`.
#[derive(Debug, Clone)]
pub struct ReferenceValues {
    path: PathBuf,
    acceptance: BTreeMap<String, Criterion>,
    values: BTreeMap<String, PrintedValue>,
    derived: Vec<Derived>,
}

impl ReferenceValues {
    /// `reference/<case>/reference.toml`.
    pub fn load(case: &str) -> Result<Self> {
        Self::read(&crate::reference::case_dir(case)?.join("reference.toml"))
    }

    /// Read the file at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let f: ValuesFile =
            toml::from_str(&text).with_context(|| format!("{}: invalid", path.display()))?;
        Ok(ReferenceValues {
            path: path.to_path_buf(),
            acceptance: f.acceptance,
            values: f.values,
            derived: f.derived,
        })
    }

    /// `[acceptance.<key>]`.
    pub fn criterion(&self, key: &str) -> Result<&Criterion> {
        self.acceptance
            .get(key)
            .with_context(|| format!("{}: no [acceptance.{key}]", self.path.display()))
    }

    /// `[values.<key>]`.
    pub fn value(&self, key: &str) -> Result<&PrintedValue> {
        self.values
            .get(key)
            .with_context(|| format!("{}: no [values.{key}]", self.path.display()))
    }

    /// The `[[derived]]` entries of `quantity`, in file order.
    pub fn derived<'a>(&'a self, quantity: &'a str) -> impl Iterator<Item = &'a Derived> + 'a {
        self.derived.iter().filter(move |d| d.quantity == quantity)
    }

    /// The one `[[derived]]` entry of `quantity`.
    pub fn derived_one(&self, quantity: &str) -> Result<&Derived> {
        let mut it = self.derived.iter().filter(|d| d.quantity == quantity);
        match (it.next(), it.next()) {
            (Some(d), None) => Ok(d),
            _ => anyhow::bail!(
                "{}: expected exactly one [[derived]] with quantity = \"{quantity}\"",
                self.path.display()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_digits() {
        let p = |t: &str| Printed::parse(t).unwrap();
        assert_eq!(
            p("0.123456"),
            Printed {
                value: 0.123456,
                decimals: 6
            }
        );
        assert_eq!(p("1.0000").decimals, 4);
        assert_eq!(p("12.0").decimals, 1);
        assert_eq!(p("850").decimals, 0);
        assert_eq!(p("2.0e5").decimals, -4);
        assert_eq!(p("5.05e-7").decimals, 9);
        assert_eq!(p("-4.2021").value, -4.2021);
        assert!(Printed::parse("").is_none() && Printed::parse("x").is_none());
    }

    #[test]
    fn tables_and_values_name_the_file_and_the_place() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("reference.csv");
        std::fs::write(&csv, "a,b,typo\n1.50,,b\nx,2,\n").unwrap();
        let t = ReferenceTable::read(&csv).unwrap();
        let rows: Vec<Row> = t.rows().collect();
        assert_eq!(rows[0].printed("a").unwrap().decimals, 2);
        assert_eq!(rows[0].optional("b").unwrap(), None);
        assert!(rows[0].is_typo("b") && !rows[1].is_typo("b"));
        let e = rows[1].number("a").unwrap_err().to_string();
        assert!(e.contains("reference.csv: row 3, column `a`"), "{e}");
        assert!(rows[0]
            .number("c")
            .unwrap_err()
            .to_string()
            .contains("no column `c`"));
        assert_eq!(t.rows_where("b", "2").count(), 1);
        let toml_path = dir.path().join("reference.toml");
        std::fs::write(
            &toml_path,
            r#"
[acceptance.x]
kind = "relative"
tolerance = 0.01
note = "why"
[values.v]
value = 101.50
decimals = 2
unit = "rad/s"
source = "SPEC"
[[derived]]
quantity = "q"
inputs = { n = 0.5 }
value = 1.0
decimals = 1
unit = "-"
"#,
        )
        .unwrap();
        let v = ReferenceValues::read(&toml_path).unwrap();
        let c = v.criterion("x").unwrap().check("q", 100.0, 100.5, "Pa");
        assert!(c.passed() && c.note == "why");
        assert!(!v
            .criterion("x")
            .unwrap()
            .check("q", 100.0, 102.0, "Pa")
            .passed());
        assert_eq!(v.value("v").unwrap().decimals, Some(2));
        assert_eq!(v.derived_one("q").unwrap().input("n").unwrap(), 0.5);
        assert!(v
            .criterion("y")
            .unwrap_err()
            .to_string()
            .contains("[acceptance.y]"));
        std::fs::write(
            &toml_path,
            "[acceptance.x]\nkind = \"relative\"\ntolerance = 1\n",
        )
        .unwrap();
        assert!(
            ReferenceValues::read(&toml_path).is_err(),
            "a criterion needs its note"
        );
    }
}
