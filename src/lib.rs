//! frictionfmu: a LuGre ball-screw servo and the friction-compensating controller
//! of the paper as FMI 2.0 Co-Simulation FMUs.
//!
//! Layout: plain math modules (no FMI) — [`lugre`], [`plant`], [`integrator`],
//! [`control`]; the [`Model`](model::Model) trait that each FMU implements in
//! [`models`]; and the generic FMI 2.0 glue in [`fmi2`], exported per FMU by the
//! thin cdylib crates under `fmus/`.

pub mod variables;

pub mod finite;

pub mod integrator;
pub mod lugre;
pub mod plant;
pub mod rosenbrock;
pub mod dopri5_ros4;

pub mod control;

pub mod model;
pub mod models;

pub mod instance;

pub mod fmi2;
pub mod fmi3;
