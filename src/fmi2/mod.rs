//! FMI 2.0, Co-Simulation and Model Exchange: the C types and functions of FMI 2.0 over the
//! version-neutral instance core ([`crate::instance`]).
//!
//! [`functions`] holds the generic implementations, [`model_exchange`] the Model Exchange ones;
//! [`export_fmi2!`](crate::export_fmi2) defines the 34 `extern "C"` symbols of one FMU's binary
//! over a model type, 44 for a model that declares Model Exchange.

pub mod functions;
pub mod model_exchange;
pub mod logger;
pub mod state;
pub mod types;

mod export;
