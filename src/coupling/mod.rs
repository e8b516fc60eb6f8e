//! Fluid–particle coupling.
