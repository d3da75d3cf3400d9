//! The binary of FrictionController.fmu (FMI 2.0 and 3.0): the glue of both versions over the controller model.
#![allow(non_snake_case)]
use frictionfmu::models::FrictionController;
frictionfmu::export_fmi2!(FrictionController);
frictionfmu::export_fmi3!(FrictionController);
