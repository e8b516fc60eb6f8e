//! Statistics of run ensembles (a leaf: no other module of the crate is used here).
//!
//! * [`logistic`]: maximum-likelihood logistic regression of 0/1 outcomes on one variable,
//!   with standard errors, the likelihood-ratio test and inverse prediction (the d_50 and
//!   d_95 of the sinkhole ensembles, SPEC §4.6).

pub mod logistic;
