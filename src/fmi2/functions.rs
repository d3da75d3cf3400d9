//! The FMI 2.0 functions, generic over the model: the C arguments of FMI 2.0 over the
//! version-neutral core ([`crate::instance`]). `export_fmi2!` wraps each in an `extern "C"` symbol.

use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::catch_unwind;

use super::state;
use super::types::*;
use crate::instance::access::{self, Call};
use crate::instance::core::Core;
use crate::instance::handle::{guarded, token_matches, Handle};
use crate::instance::phase::{Api, Interface, Phase, Phases};
use crate::instance::state_calls::StateCalls;
use crate::instance::status::Status;
use crate::model::Model;
use crate::variables::VarType;

/// FMI 2.0 adds nothing to the core's instance.
type Instance<M> = Handle<M, ()>;

static API: Api = Api { prefix: "fmi2", state_name: state::name, independent_time: false };

static STATE_CALLS: StateCalls = StateCalls {
    get: "fmi2GetFMUstate",
    set: "fmi2SetFMUstate",
    free: "fmi2FreeFMUstate",
    size: "fmi2SerializedFMUstateSize",
    serialize: "fmi2SerializeFMUstate",
    deserialize: "fmi2DeSerializeFMUstate",
    argument: "FMUstate",
    allowed: state::FMU_STATE,
};

pub(super) fn call<M: Model>(c: Fmi2Component, function: &str, allowed: Phases, body: impl FnOnce(&mut Core<M>) -> Status) -> Fmi2Status {
    guarded::<M, ()>(c, function, allowed, |instance| body(&mut instance.core)).into()
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// Arguments as fmi2Instantiate: C strings or null, `functions` null or valid.
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: c_int,
    guid: Fmi2String,
    _resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let functions = &*functions;
        let name = if instance_name.is_null() {
            CString::from(c"?")
        } else {
            CStr::from_ptr(instance_name).to_owned()
        };
        let logger = super::logger::logger(functions.logger, functions.component_environment, name, logging_on != FMI2_FALSE);
        if instance_name.is_null() {
            logger.error("fmi2Instantiate: instanceName is NULL");
            return std::ptr::null_mut();
        }
        let interface = match fmu_type {
            FMI2_COSIMULATION => Interface::CoSimulation,
            FMI2_MODEL_EXCHANGE if M::INFO.model_exchange => Interface::ModelExchange,
            _ => {
                let supported = if M::INFO.model_exchange { "Model Exchange (0) and Co-Simulation (1)" } else { "Co-Simulation (1) only" };
                logger.error(&format!("fmi2Instantiate: fmuType = {fmu_type}: {} supports {supported}", M::INFO.model_identifier));
                return std::ptr::null_mut();
            }
        };
        if !token_matches::<M>(&logger, "fmi2Instantiate", "GUID", guid, M::GUID) {
            return std::ptr::null_mut();
        }
        logger.event(&format!("instantiated {} for {}", M::INFO.model_identifier, interface.name()));
        Instance::<M>::into_raw(Core::new(&API, interface, logger), ())
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` null or from `instantiate::<M>`; it must not be used afterwards.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    Instance::<M>::free_raw(c)
}

/// # Safety
/// `categories` must point to `n` C strings when n > 0.
pub unsafe fn set_debug_logging<M: Model>(c: Fmi2Component, on: Fmi2Boolean, n: usize, categories: *const Fmi2String) -> Fmi2Status {
    call::<M>(c, "fmi2SetDebugLogging", state::SET_DEBUG_LOGGING, |core| {
        crate::instance::handle::set_debug_logging(core, "fmi2SetDebugLogging", "nCategories", on != FMI2_FALSE, n, categories)
    })
}

pub fn setup_experiment<M: Model>(c: Fmi2Component, _tol_defined: Fmi2Boolean, _tol: f64, start: f64, stop_defined: Fmi2Boolean, stop: f64) -> Fmi2Status {
    call::<M>(c, "fmi2SetupExperiment", state::SETUP_EXPERIMENT, |core| {
        core.setup_experiment("fmi2SetupExperiment", start, (stop_defined != FMI2_FALSE).then_some(stop))
    })
}

pub fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    call::<M>(c, "fmi2EnterInitializationMode", state::ENTER_INITIALIZATION_MODE, |core| core.enter_initialization_mode())
}

pub fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    call::<M>(c, "fmi2ExitInitializationMode", state::EXIT_INITIALIZATION_MODE, |core| {
        let next = core.phase_after_initialization(Phase::Stepping);
        core.exit_initialization_mode("fmi2ExitInitializationMode", next)
    })
}

pub fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    call::<M>(c, "fmi2Terminate", state::TERMINATE, |core| core.terminate())
}

pub fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    call::<M>(c, "fmi2Reset", state::RESET, |core| core.reset())
}

/// A get or set of `nvr` scalars of one type.
fn values_call(function: &'static str, allowed: Phases, var_type: VarType, nvr: usize) -> Call<'static> {
    Call { function, allowed, var_type, count_name: "nvr", n_value_references: nvr, n_values: nvr }
}

/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
pub unsafe fn get_real<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut f64) -> Fmi2Status {
    let call = values_call("fmi2GetReal", state::GET, VarType::Real, nvr);
    access::get_values::<M, (), f64>(c, &call, vr, value, |x| x).into()
}

/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
pub unsafe fn get_integer<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut Fmi2Integer) -> Fmi2Status {
    let call = values_call("fmi2GetInteger", state::GET, VarType::Integer, nvr);
    access::get_values::<M, (), Fmi2Integer>(c, &call, vr, value, |x| x as Fmi2Integer).into()
}

/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
pub unsafe fn set_real<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const f64) -> Fmi2Status {
    let call = values_call("fmi2SetReal", state::SET, VarType::Real, nvr);
    access::set_values::<M, (), f64>(c, &call, vr, value, |x| x).into()
}

/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
pub unsafe fn set_integer<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const Fmi2Integer) -> Fmi2Status {
    let call = values_call("fmi2SetInteger", state::SET, VarType::Integer, nvr);
    access::set_values::<M, (), Fmi2Integer>(c, &call, vr, value, |x| x as f64).into()
}

/// Boolean and String: our models have no such variables, so any reference is invalid.
pub fn no_variables_of_type<M: Model>(c: Fmi2Component, function: &str, allowed: Phases, nvr: usize) -> Fmi2Status {
    access::no_variables_of_type::<M, ()>(c, function, allowed, nvr).into()
}

/// A function whose capability flag is false: an error with the reason.
pub fn unsupported<M: Model>(c: Fmi2Component, function: &str, allowed: Phases, why: &str) -> Fmi2Status {
    access::unsupported::<M, ()>(c, function, allowed, why).into()
}

pub fn do_step<M: Model>(c: Fmi2Component, communication_point: f64, step: f64, _no_set_prior: Fmi2Boolean) -> Fmi2Status {
    call::<M>(c, "fmi2DoStep", state::DO_STEP, |core| core.do_step("fmi2DoStep", communication_point, step))
}

/// A status getter that knows one status kind, `known`: `answer` for it, an error for a null
/// `value` or any other kind (which is not a `type_name`).
///
/// # Safety
/// `value` null or valid for one write.
unsafe fn status_of_kind<M: Model, T>(c: Fmi2Component, function: &'static str, kind: c_int, value: *mut T,
    known: c_int, type_name: &str, answer: impl FnOnce(&mut Core<M>) -> Status) -> Fmi2Status {
    call::<M>(c, function, state::GET_STATUS, |core| {
        if value.is_null() {
            return core.refuse(function, "value is NULL");
        }
        if kind != known {
            return core.refuse(function, &format!("status kind {kind} is not a {type_name}"));
        }
        answer(core)
    })
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut Fmi2Status) -> Fmi2Status {
    status_of_kind::<M, _>(c, "fmi2GetStatus", kind, value, FMI2_DO_STEP_STATUS, "fmi2Status", |core| {
        core.logger.error("fmi2GetStatus(fmi2DoStepStatus): no asynchronous step is pending (fmi2DoStep never returns fmi2Pending)");
        Status::Discard
    })
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    status_of_kind::<M, _>(c, "fmi2GetRealStatus", kind, value, FMI2_LAST_SUCCESSFUL_TIME, "Real status", |core| {
        // The instance's time is the end of the last successful doStep.
        *value = core.time();
        Status::Ok
    })
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_boolean_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
    // The slave never asks to end the simulation early.
    status_of_kind::<M, _>(c, "fmi2GetBooleanStatus", kind, value, FMI2_TERMINATED, "Boolean status", |_| {
        *value = FMI2_FALSE;
        Status::Ok
    })
}

pub fn get_integer_status<M: Model>(c: Fmi2Component, kind: c_int) -> Fmi2Status {
    unsupported::<M>(c, "fmi2GetIntegerStatus", state::GET_STATUS, &format!("status kind {kind}: there is no Integer status"))
}

pub fn get_string_status<M: Model>(c: Fmi2Component, kind: c_int) -> Fmi2Status {
    unsupported::<M>(c, "fmi2GetStringStatus", state::GET_STATUS, &format!("status kind {kind}: fmi2PendingStatus needs a pending asynchronous step, and there is none"))
}

pub fn cancel_step<M: Model>(c: Fmi2Component) -> Fmi2Status {
    call::<M>(c, "fmi2CancelStep", state::CANCEL_STEP, |core| core.refuse("fmi2CancelStep", "no asynchronous step"))
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    STATE_CALLS.get::<M, ()>(c, M::GUID, state).into()
}

/// # Safety
/// `state` null or from this FMU's fmi2GetFMUstate / fmi2DeSerializeFMUstate.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    STATE_CALLS.set::<M, ()>(c, state).into()
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    STATE_CALLS.free::<M, ()>(c, state).into()
}

/// # Safety
/// `state` as for set_fmu_state; `size` null or valid for one write.
pub unsafe fn serialized_fmu_state_size<M: Model>(c: Fmi2Component, state: Fmi2FmuState, size: *mut usize) -> Fmi2Status {
    STATE_CALLS.size::<M, ()>(c, state, size).into()
}

/// # Safety
/// `bytes` valid for `size` writes.
pub unsafe fn serialize_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState, bytes: *mut Fmi2Byte, size: usize) -> Fmi2Status {
    STATE_CALLS.serialize::<M, ()>(c, state, bytes as *mut u8, size).into()
}

/// # Safety
/// `bytes` valid for `size` reads; `state` null or valid for reading and writing one pointer.
pub unsafe fn deserialize_fmu_state<M: Model>(c: Fmi2Component, bytes: *const Fmi2Byte, size: usize, state: *mut Fmi2FmuState) -> Fmi2Status {
    STATE_CALLS.deserialize::<M, ()>(c, M::GUID, bytes as *const u8, size, state).into()
}
