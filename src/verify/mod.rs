//! Verification: analytical references and the comparison of reference cases with them.

pub mod cases;
