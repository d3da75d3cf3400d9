//! FMI 2.0 Co-Simulation glue, written once for every model.
//!
//! [`functions`] holds the generic implementations; [`export_fmi2!`](crate::export_fmi2)
//! defines the 34 `extern "C"` symbols of one FMU's binary over a model type.

pub mod fmu_state;
pub mod functions;
pub mod instance;
pub mod logger;
pub mod state;
pub mod types;

mod export;
