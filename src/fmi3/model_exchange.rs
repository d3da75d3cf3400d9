//! The FMI 3.0 Model Exchange functions (section 3.2) over the shared Model Exchange glue
//! ([`crate::instance::model_exchange`]); `export_fmi3!(Model, ModelExchange)` exports them.
//! fmi3EnterEventMode, fmi3UpdateDiscreteStates and the instantiation are in [`super::functions`],
//! shared with Co-Simulation.

use super::functions::Options;
use super::state;
use super::types::*;
use crate::instance::model_exchange::{self as me, Call, DirectionalArrays, StateVector};
use crate::instance::phase::{Phase, Phases};
use crate::model::ContinuousModel;

const fn me_call(function: &'static str, allowed: Phases) -> Call<'static> {
    Call { function, allowed, count_name: "nContinuousStates" }
}

pub fn enter_continuous_time_mode<M: ContinuousModel>(instance: Fmi3Instance) -> Fmi3Status {
    me::switch_mode::<M, Options>(instance, &me_call("fmi3EnterContinuousTimeMode", state::ENTER_CONTINUOUS_TIME_MODE), Phase::ContinuousTime).into()
}

/// # Safety
/// The pointers null or valid for one write.
pub unsafe fn completed_integrator_step<M: ContinuousModel>(instance: Fmi3Instance, enter_event_mode: *mut bool, terminate: *mut bool) -> Fmi3Status {
    let call = me_call("fmi3CompletedIntegratorStep", state::COMPLETED_INTEGRATOR_STEP);
    me::completed_integrator_step::<M, Options, bool>(instance, &call, [enter_event_mode, terminate], false).into()
}

pub fn set_time<M: ContinuousModel>(instance: Fmi3Instance, time: f64) -> Fmi3Status {
    me::set_time::<M, Options>(instance, &me_call("fmi3SetTime", state::SET_TIME), time).into()
}

/// # Safety
/// `x` null or valid for `n` reads.
pub unsafe fn set_continuous_states<M: ContinuousModel>(instance: Fmi3Instance, x: *const f64, n: usize) -> Fmi3Status {
    me::set_continuous_states::<M, Options>(instance, &me_call("fmi3SetContinuousStates", state::SET_CONTINUOUS_STATES), x, n).into()
}

/// # Safety
/// `out` null or valid for `n` writes.
pub unsafe fn get_state_vector<M: ContinuousModel>(instance: Fmi3Instance, function: &'static str, which: StateVector, out: *mut f64, n: usize) -> Fmi3Status {
    me::get_state_vector::<M, Options>(instance, &me_call(function, state::EVALUATE), which, out, n).into()
}

pub fn get_event_indicators<M: ContinuousModel>(instance: Fmi3Instance, n: usize) -> Fmi3Status {
    let call = Call { function: "fmi3GetEventIndicators", allowed: state::EVALUATE, count_name: "nEventIndicators" };
    me::get_event_indicators::<M, Options>(instance, &call, n).into()
}

/// # Safety
/// `n` null or valid for one write.
pub unsafe fn get_number_of_continuous_states<M: ContinuousModel>(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
    let call = Call { function: "fmi3GetNumberOfContinuousStates", allowed: state::ANY, count_name: "nContinuousStates" };
    me::get_count::<M, Options>(instance, &call, n, M::N_STATES).into()
}

/// # Safety
/// `n` null or valid for one write.
pub unsafe fn get_number_of_event_indicators<M: ContinuousModel>(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
    let call = Call { function: "fmi3GetNumberOfEventIndicators", allowed: state::ANY, count_name: "nEventIndicators" };
    me::get_count::<M, Options>(instance, &call, n, 0).into()
}

/// Section 2.2.11: unknowns among the state derivatives and outputs, knowns among the states
/// and inputs; nSeed = nKnowns and nSensitivity = nUnknowns (all variables are scalars).
///
/// # Safety
/// The arrays null or valid for their lengths.
pub unsafe fn get_directional_derivative<M: ContinuousModel>(instance: Fmi3Instance, arrays: DirectionalArrays) -> Fmi3Status {
    let call = me_call("fmi3GetDirectionalDerivative", state::DIRECTIONAL_DERIVATIVE);
    me::directional_derivative::<M, Options>(instance, &call, ["unknowns", "knowns", "seed", "sensitivity"], arrays).into()
}
