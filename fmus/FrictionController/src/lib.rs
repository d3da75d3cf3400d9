//! The binary of FrictionController.fmu: the FMI 2.0 glue over the controller model.
#![allow(non_snake_case)]
use frictionfmu::models::FrictionController;
frictionfmu::export_fmi2!(FrictionController);
