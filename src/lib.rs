//! frictionfmu: a LuGre ball-screw servo and the friction-compensating controller
//! of the paper as FMI 2.0 and FMI 3.0 FMUs (Co-Simulation; the plant also Model Exchange).
//!
//! Layout: plain math modules (no FMI) — the [`plant`] (LuGre friction, the ball-screw shaft,
//! the paper's cases), the integrators in [`integrate`], the controller in [`control`]; the
//! variable declaration ([`variables`], which also binds the typed [`parameters`]) and the [`Model`](model::Model) trait that each FMU
//! implements in [`models`]; the version-neutral FMU [`instance`] under the thin FMI 2.0
//! ([`fmi2`]) and FMI 3.0 ([`fmi3`]) glue, exported per FMU by the cdylib crates under `fmus/`.

pub mod variables;
pub mod parameters;

pub mod finite;

pub mod integrate;
pub mod plant;

pub mod control;

pub mod model;
pub mod models;

pub mod instance;

pub mod fmi2;
pub mod fmi3;
