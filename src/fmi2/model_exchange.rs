//! The FMI 2.0 Model Exchange functions (section 3.2) over the shared Model Exchange glue
//! ([`crate::instance::model_exchange`]); `export_fmi2!(Model, ModelExchange)` exports them.

use super::state;
use super::types::*;
use crate::instance::model_exchange::{self as me, Call, DirectionalArrays, StateVector};
use crate::instance::phase::{Phase, Phases};
use crate::instance::status::Status;
use crate::model::ContinuousModel;

const fn me_call(function: &'static str, allowed: Phases) -> Call<'static> {
    Call { function, allowed, count_name: "nx" }
}

pub fn enter_event_mode<M: ContinuousModel>(c: Fmi2Component) -> Fmi2Status {
    me::switch_mode::<M, ()>(c, &me_call("fmi2EnterEventMode", state::ENTER_EVENT_MODE), Phase::Event).into()
}

pub fn enter_continuous_time_mode<M: ContinuousModel>(c: Fmi2Component) -> Fmi2Status {
    me::switch_mode::<M, ()>(c, &me_call("fmi2EnterContinuousTimeMode", state::ENTER_CONTINUOUS_TIME_MODE), Phase::ContinuousTime).into()
}

/// Section 3.2.2: the models have no discrete states or events, so the event iteration ends at
/// once and no time event is announced.
///
/// # Safety
/// `info` null or valid for one write.
pub unsafe fn new_discrete_states<M: ContinuousModel>(c: Fmi2Component, info: *mut Fmi2EventInfo) -> Fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    me::model_exchange_call::<M, ()>(c, &me_call(F, state::NEW_DISCRETE_STATES), |core| {
        if info.is_null() {
            return core.refuse(F, "fmi2EventInfo is NULL");
        }
        *info = Fmi2EventInfo {
            new_discrete_states_needed: FMI2_FALSE,
            terminate_simulation: FMI2_FALSE,
            nominals_of_continuous_states_changed: FMI2_FALSE,
            values_of_continuous_states_changed: FMI2_FALSE,
            next_event_time_defined: FMI2_FALSE,
            next_event_time: 0.0,
        };
        Status::Ok
    })
    .into()
}

/// # Safety
/// The pointers null or valid for one write.
pub unsafe fn completed_integrator_step<M: ContinuousModel>(c: Fmi2Component, _no_set_prior: Fmi2Boolean, enter_event_mode: *mut Fmi2Boolean, terminate: *mut Fmi2Boolean) -> Fmi2Status {
    let call = me_call("fmi2CompletedIntegratorStep", state::COMPLETED_INTEGRATOR_STEP);
    me::completed_integrator_step::<M, (), Fmi2Boolean>(c, &call, [enter_event_mode, terminate], FMI2_FALSE).into()
}

pub fn set_time<M: ContinuousModel>(c: Fmi2Component, time: f64) -> Fmi2Status {
    me::set_time::<M, ()>(c, &me_call("fmi2SetTime", state::SET_TIME), time).into()
}

/// # Safety
/// `x` null or valid for `nx` reads.
pub unsafe fn set_continuous_states<M: ContinuousModel>(c: Fmi2Component, x: *const f64, nx: usize) -> Fmi2Status {
    me::set_continuous_states::<M, ()>(c, &me_call("fmi2SetContinuousStates", state::SET_CONTINUOUS_STATES), x, nx).into()
}

/// # Safety
/// `out` null or valid for `nx` writes.
pub unsafe fn get_state_vector<M: ContinuousModel>(c: Fmi2Component, function: &'static str, which: StateVector, out: *mut f64, nx: usize) -> Fmi2Status {
    let allowed = match which {
        StateVector::States => state::GET_CONTINUOUS_STATES,
        StateVector::Derivatives => state::GET_DERIVATIVES,
        StateVector::Nominals => state::GET_NOMINALS,
    };
    me::get_state_vector::<M, ()>(c, &me_call(function, allowed), which, out, nx).into()
}

pub fn get_event_indicators<M: ContinuousModel>(c: Fmi2Component, ni: usize) -> Fmi2Status {
    let call = Call { function: "fmi2GetEventIndicators", allowed: state::GET_EVENT_INDICATORS, count_name: "ni" };
    me::get_event_indicators::<M, ()>(c, &call, ni).into()
}

/// Section 2.1.9: unknowns among the state derivatives and outputs, knowns among the states
/// and inputs.
///
/// # Safety
/// The arrays null or valid for `n_unknown` / `n_known` elements.
pub unsafe fn get_directional_derivative<M: ContinuousModel>(c: Fmi2Component, unknowns: *const u32, n_unknown: usize,
    knowns: *const u32, n_known: usize, seed: *const f64, sensitivity: *mut f64) -> Fmi2Status {
    let call = me_call("fmi2GetDirectionalDerivative", state::DIRECTIONAL_DERIVATIVE);
    let arrays = DirectionalArrays { unknowns, n_unknowns: n_unknown, knowns, n_knowns: n_known, seed, n_seed: n_known, sensitivity, n_sensitivity: n_unknown };
    me::directional_derivative::<M, ()>(c, &call, ["vUnknown_ref", "vKnown_ref", "dvKnown", "dvUnknown"], arrays).into()
}
