//! Errors raised while reading and validating a case file.
//!
//! Every error names the key path (`dem.time.dt`, `particles[3].radius`) and, once the
//! loader attaches it, the file. Validation code builds them with [`CaseError::invalid`]
//! or [`CaseError::out_of_range`]; it never panics on user input.

use std::fmt;
use std::path::PathBuf;

/// One problem found in a case file (or in a `--set` override).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    /// The case file, when known.
    pub file: Option<PathBuf>,
    /// Dotted key path of the offending value, e.g. `fluid.viscosity`.
    pub key: String,
    /// What is wrong and what would be allowed.
    pub message: String,
}

impl CaseError {
    /// A value at `key` is not acceptable; `message` says why and what is allowed.
    pub fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        CaseError {
            file: None,
            key: key.into(),
            message: message.into(),
        }
    }

    /// A number at `key` lies outside `range` (a human-readable range such as "> 0" or "[0, 1)").
    pub fn out_of_range(key: impl Into<String>, value: f64, range: &str) -> Self {
        CaseError::invalid(
            key,
            format!("value {value} is out of range; allowed: {range}"),
        )
    }

    /// Attach the file the error came from.
    pub fn in_file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(file) => write!(
                f,
                "{}: key `{}`: {}",
                file.display(),
                self.key,
                self.message
            ),
            None => write!(f, "key `{}`: {}", self.key, self.message),
        }
    }
}

impl std::error::Error for CaseError {}

/// Helpers used by `validate` functions of every case section.
pub mod check {
    use super::CaseError;

    /// `value` must be finite and > 0.
    pub fn positive(key: &str, value: f64) -> Result<(), CaseError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(CaseError::out_of_range(key, value, "> 0 (finite)"))
        }
    }

    /// `value` must be finite and >= 0.
    pub fn non_negative(key: &str, value: f64) -> Result<(), CaseError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(CaseError::out_of_range(key, value, ">= 0 (finite)"))
        }
    }

    /// `value` must be finite.
    pub fn finite(key: &str, value: f64) -> Result<(), CaseError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(CaseError::out_of_range(key, value, "a finite number"))
        }
    }

    /// `lo <= value <= hi`.
    pub fn within(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), CaseError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(CaseError::out_of_range(
                key,
                value,
                &format!("[{lo}, {hi}]"),
            ))
        }
    }
}
