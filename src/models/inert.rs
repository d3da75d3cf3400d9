//! Models with the plant's and the controller's variables that compute nothing.
//! Over the same glue, they measure what a master's own calls cost (benchmarks only).

use crate::model::{Model, StepError, Warn};
use crate::variables::ModelInfo;

macro_rules! inert_model {
    ($name:ident, $info:path, $id:literal) => {
        pub struct $name;

        impl Model for $name {
            type State = ();
            const INFO: ModelInfo = $info;
            crate::generated_description!($id);

            fn new(_values: &[f64], _start_time: f64) -> Result<Self, String> {
                Ok($name)
            }
            fn calculate_outputs(&mut self, _values: &mut [f64]) -> Result<(), String> {
                Ok(())
            }
            fn do_step(&mut self, _values: &[f64], _time: f64, _step: f64, _warn: &mut dyn Warn) -> Result<(), StepError> {
                Ok(())
            }
            fn retune(&mut self, _values: &[f64]) -> Result<(), String> {
                Ok(())
            }
            fn save_state(&self) {}
            fn restore_state(&mut self, _state: &()) -> Result<(), String> {
                Ok(())
            }
        }
    };
}

inert_model!(InertPlant, super::lugre_ball_screw::INERT_INFO, "InertPlant");
inert_model!(InertController, super::friction_controller::INERT_INFO, "InertController");
