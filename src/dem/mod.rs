//! Native discrete element method.
//!
//! * [`setup`]: the resolved scene shared with the YADE backend.

pub mod setup;
