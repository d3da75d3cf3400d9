//! The binary of LuGreBallScrew.fmu: the FMI 2.0 glue over the plant model.
#![allow(non_snake_case)]
use frictionfmu::models::LuGreBallScrew;
frictionfmu::export_fmi2!(LuGreBallScrew);
