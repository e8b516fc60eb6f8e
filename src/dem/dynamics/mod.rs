//! Dynamics: contact laws ([`contact_law`], one file per law) and time integration
//! ([`integrator`], leap-frog); the particle–particle kernel ([`pair_kernel`]: contact-point
//! velocity, law, torques, for one pair or four in lanes).

pub mod contact_law;
pub mod integrator;
pub mod pair_kernel;
