//! The instance core, the same for FMI 2.0 and FMI 3.0: values and their get/set rules,
//! time checks, the phase an instance is in, the FMU state and its serialized form, logging
//! and the C-pointer checks. [`crate::fmi2`] and [`crate::fmi3`] are thin layers over it that
//! declare their C types, name the states, say which call is legal in which phase and map
//! [`Status`](status::Status) to their status type.

pub mod access;
pub mod core;
pub mod export_model_exchange;
pub mod export_no_variables;
pub mod export_state;
pub mod handle;
pub mod logger;
pub mod model_exchange;
pub mod phase;
pub mod references;
pub mod snapshot;
pub mod state_calls;
pub mod status;
