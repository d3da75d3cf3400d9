//! FMI 2.0 Co-Simulation: the C types and functions of FMI 2.0 over the version-neutral
//! instance core ([`crate::instance`]).
//!
//! [`functions`] holds the generic implementations; [`export_fmi2!`](crate::export_fmi2)
//! defines the 34 `extern "C"` symbols of one FMU's binary over a model type.

pub mod functions;
pub mod model_exchange;
pub mod logger;
pub mod state;
pub mod types;

mod export;
