//! Dynamics: contact laws and time integration.

pub mod contact_law;
pub mod integrator;
