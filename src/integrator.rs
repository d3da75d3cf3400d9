//! Integrator (being written).
