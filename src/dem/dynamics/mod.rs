//! Dynamics: contact laws ([`contact_law`], one file per law) and time integration
//! ([`integrator`], leap-frog).

pub mod contact_law;
pub mod integrator;
