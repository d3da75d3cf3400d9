//! The binary of InertPlant.fmu: the FMI 2.0 glue over a model that computes nothing.
#![allow(non_snake_case)]
use frictionfmu::models::inert::InertPlant;
frictionfmu::export_fmi2!(InertPlant);
