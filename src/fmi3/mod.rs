//! FMI 3.0, Co-Simulation and Model Exchange: the C types and functions of FMI 3.0 over the
//! version-neutral instance core ([`crate::instance`]).
//!
//! [`functions`], [`model_exchange`] and [`dependencies`] hold what the FMU provides, [`unsupported`] what it
//! reports as not provided; [`export_fmi3!`](crate::export_fmi3) defines all 75 `extern "C"`
//! symbols of fmi3Functions.h for one model.

pub mod dependencies;
pub mod functions;
pub mod logger;
pub mod model_exchange;
pub mod state;
pub mod types;
pub mod unsupported;

mod export;
