//! Case files: schema, defaults, validation and `--set` overrides.
//!
//! Each section of the TOML file has its own module; `validate` functions return
//! [`CaseError`]s that name the key path.

pub mod error;
pub mod fluid;

pub use error::CaseError;
