//! The binary of LuGreBallScrew.fmu (FMI 2.0 and 3.0): the glue of both versions over the plant model.
#![allow(non_snake_case)]
use frictionfmu::models::LuGreBallScrew;
frictionfmu::export_fmi2!(LuGreBallScrew, ModelExchange);
frictionfmu::export_fmi3!(LuGreBallScrew, ModelExchange);
