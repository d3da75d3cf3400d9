//! The FMI 2.0 functions, generic over the model: pointer and argument checks,
//! the state machine, and `catch_unwind` so that no panic crosses the C boundary.
//! `export_fmi2!` wraps each in an `extern "C"` symbol.

use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::fmu_state::{self, FmuState};
use super::instance::Instance;
use super::logger::Logger;
use super::state::{self, State};
use super::types::*;
use crate::model::Model;
use crate::variables::VarType;

/// The instance behind a component pointer, if it is a live instance of this model.
///
/// # Safety
/// `c` must be null or a pointer returned by `instantiate::<M>` and not yet freed.
unsafe fn instance<'a, M: Model>(c: Fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    let instance = &mut *(c as *mut Instance<M>);
    (instance.magic == Instance::<M>::MAGIC).then_some(instance)
}

/// Runs `body` on the instance after the state check; a panic becomes fmi2Error
/// and puts the instance in the Error state, with a message.
fn guarded<M: Model>(
    c: Fmi2Component,
    function: &str,
    mask: u32,
    body: impl FnOnce(&mut Instance<M>) -> Fmi2Status,
) -> Fmi2Status {
    let Some(instance) = (unsafe { instance::<M>(c) }) else {
        return Fmi2Status::Error;
    };
    if let Err(status) = instance.check_state(function, mask) {
        return status;
    }
    let pointer: *mut Instance<M> = instance;
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *pointer }))) {
        Ok(status) => status,
        Err(_) => {
            let instance = unsafe { &mut *pointer };
            instance.state = State::Error;
            instance.logger.error(&format!("{function}: internal error; the instance is now in the Error state"));
            Fmi2Status::Error
        }
    }
}

/// A slice from a C array; null is accepted only for an empty array.
unsafe fn slice<'a, T>(instance: &Instance<impl Model>, function: &str, what: &str, pointer: *const T, len: usize) -> Result<&'a [T], Fmi2Status> {
    if len == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        instance.logger.error(&format!("{function}: {what} is NULL but nvr = {len}"));
        return Err(Fmi2Status::Error);
    }
    Ok(std::slice::from_raw_parts(pointer, len))
}

unsafe fn slice_mut<'a, T>(instance: &Instance<impl Model>, function: &str, what: &str, pointer: *mut T, len: usize) -> Result<&'a mut [T], Fmi2Status> {
    if len == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        instance.logger.error(&format!("{function}: {what} is NULL but nvr = {len}"));
        return Err(Fmi2Status::Error);
    }
    Ok(std::slice::from_raw_parts_mut(pointer, len))
}

/// Largest nvr we accept: more than the model's variables many times over is a caller bug.
const MAX_NVR: usize = 1 << 20;

fn check_nvr(instance: &Instance<impl Model>, function: &str, nvr: usize) -> Result<(), Fmi2Status> {
    if nvr > MAX_NVR {
        instance.logger.error(&format!("{function}: nvr = {nvr} is implausibly large"));
        return Err(Fmi2Status::Error);
    }
    Ok(())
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
        let logger = Logger::new(functions.logger, functions.component_environment, name, logging_on != FMI2_FALSE);
        if instance_name.is_null() {
            logger.error("fmi2Instantiate: instanceName is NULL");
            return std::ptr::null_mut();
        }
        if fmu_type != FMI2_COSIMULATION {
            logger.error(&format!(
                "fmi2Instantiate: fmuType = {fmu_type}: {} supports Co-Simulation (1) only",
                M::INFO.model_identifier
            ));
            return std::ptr::null_mut();
        }
        let given = if guid.is_null() { None } else { CStr::from_ptr(guid).to_str().ok() };
        if given != Some(M::GUID) {
            logger.error(&format!(
                "fmi2Instantiate: GUID {} does not match {} of this binary ({}): modelDescription.xml and binary are from different builds",
                given.unwrap_or("(NULL or not UTF-8)"),
                M::GUID,
                M::INFO.model_identifier
            ));
            return std::ptr::null_mut();
        }
        let instance = Box::new(Instance::<M>::new(logger));
        instance.logger.event(&format!("instantiated {}", M::INFO.model_identifier));
        Box::into_raw(instance) as Fmi2Component
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` null or from `instantiate::<M>`; it must not be used afterwards.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    let Some(instance) = instance::<M>(c) else { return };
    if let Err(_status) = instance.check_state("fmi2FreeInstance", state::ANY) {
        return;
    }
    instance.magic = 0;
    let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance<M>))));
}

/// # Safety
/// `categories` must point to `n` C strings when n > 0.
pub unsafe fn set_debug_logging<M: Model>(c: Fmi2Component, on: Fmi2Boolean, n: usize, categories: *const Fmi2String) -> Fmi2Status {
    guarded::<M>(c, "fmi2SetDebugLogging", state::SET_DEBUG_LOGGING, |instance| {
        let pointers = match slice(instance, "fmi2SetDebugLogging", "categories", categories, n) {
            Ok(p) => p,
            Err(status) => return status,
        };
        let mut names = Vec::with_capacity(n);
        for &p in pointers {
            if p.is_null() {
                return instance.refuse("fmi2SetDebugLogging", "a category name is NULL");
            }
            names.push(CStr::from_ptr(p).to_string_lossy().into_owned());
        }
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        instance.set_debug_logging(on != FMI2_FALSE, &names)
    })
}

pub fn setup_experiment<M: Model>(c: Fmi2Component, _tol_defined: Fmi2Boolean, _tol: f64, start: f64, stop_defined: Fmi2Boolean, stop: f64) -> Fmi2Status {
    guarded::<M>(c, "fmi2SetupExperiment", state::SETUP_EXPERIMENT, |instance| {
        instance.setup_experiment(start, (stop_defined != FMI2_FALSE).then_some(stop))
    })
}

pub fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    guarded::<M>(c, "fmi2EnterInitializationMode", state::ENTER_INITIALIZATION_MODE, |i| i.enter_initialization_mode())
}

pub fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    guarded::<M>(c, "fmi2ExitInitializationMode", state::EXIT_INITIALIZATION_MODE, |i| i.exit_initialization_mode())
}

pub fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    guarded::<M>(c, "fmi2Terminate", state::TERMINATE, |i| i.terminate())
}

pub fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    guarded::<M>(c, "fmi2Reset", state::RESET, |i| i.reset())
}

/// Runs `body` on a scratch buffer of `n` values; small batches (the usual case) avoid the heap.
fn with_buffer(n: usize, body: impl FnOnce(&mut [f64]) -> Fmi2Status) -> Fmi2Status {
    let mut stack = [0.0f64; 32];
    if n <= stack.len() {
        body(&mut stack[..n])
    } else {
        body(&mut vec![0.0; n])
    }
}

/// Get for Real and Integer (both live in the f64 values array).
///
/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
unsafe fn get_values<M: Model, T: Copy>(
    c: Fmi2Component,
    function: &str,
    var_type: VarType,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Fmi2Status {
    guarded::<M>(c, function, state::GET, |instance| {
        if let Err(s) = check_nvr(instance, function, nvr) {
            return s;
        }
        let (vrs, out) = match (slice(instance, function, "vr", vr, nvr), slice_mut(instance, function, "value", value, nvr)) {
            (Ok(v), Ok(o)) => (v, o),
            (Err(s), _) | (_, Err(s)) => return s,
        };
        with_buffer(nvr, |buffer| {
            let status = instance.get(function, var_type, vrs, buffer);
            if status == Fmi2Status::Ok {
                for (o, &b) in out.iter_mut().zip(buffer.iter()) {
                    *o = convert(b);
                }
            }
            status
        })
    })
}

/// # Safety
/// `vr` and `value` point to `nvr` elements (or nvr = 0).
unsafe fn set_values<M: Model, T: Copy>(
    c: Fmi2Component,
    function: &str,
    var_type: VarType,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> Fmi2Status {
    guarded::<M>(c, function, state::SET, |instance| {
        if let Err(s) = check_nvr(instance, function, nvr) {
            return s;
        }
        let (vrs, input) = match (slice(instance, function, "vr", vr, nvr), slice(instance, function, "value", value, nvr)) {
            (Ok(v), Ok(i)) => (v, i),
            (Err(s), _) | (_, Err(s)) => return s,
        };
        with_buffer(nvr, |buffer| {
            for (b, &x) in buffer.iter_mut().zip(input) {
                *b = convert(x);
            }
            instance.set(function, var_type, vrs, buffer)
        })
    })
}

/// # Safety
/// See `get_values`.
pub unsafe fn get_real<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut f64) -> Fmi2Status {
    get_values::<M, f64>(c, "fmi2GetReal", VarType::Real, vr, nvr, value, |x| x)
}

/// # Safety
/// See `get_values`.
pub unsafe fn get_integer<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut Fmi2Integer) -> Fmi2Status {
    get_values::<M, Fmi2Integer>(c, "fmi2GetInteger", VarType::Integer, vr, nvr, value, |x| x as Fmi2Integer)
}

/// # Safety
/// See `set_values`.
pub unsafe fn set_real<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const f64) -> Fmi2Status {
    set_values::<M, f64>(c, "fmi2SetReal", VarType::Real, vr, nvr, value, |x| x)
}

/// # Safety
/// See `set_values`.
pub unsafe fn set_integer<M: Model>(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const Fmi2Integer) -> Fmi2Status {
    set_values::<M, Fmi2Integer>(c, "fmi2SetInteger", VarType::Integer, vr, nvr, value, |x| x as f64)
}

/// Boolean and String: our models have no such variables, so any reference is invalid.
pub fn no_variables_of_type<M: Model>(c: Fmi2Component, function: &str, mask: u32, nvr: usize) -> Fmi2Status {
    guarded::<M>(c, function, mask, |instance| {
        if nvr == 0 {
            Fmi2Status::Ok
        } else {
            instance.refuse(function, &format!("{} has no variables of this type", M::INFO.model_identifier))
        }
    })
}

pub fn get_boolean<M: Model>(c: Fmi2Component, nvr: usize) -> Fmi2Status {
    no_variables_of_type::<M>(c, "fmi2GetBoolean", state::GET, nvr)
}
pub fn get_string<M: Model>(c: Fmi2Component, nvr: usize) -> Fmi2Status {
    no_variables_of_type::<M>(c, "fmi2GetString", state::GET, nvr)
}
pub fn set_boolean<M: Model>(c: Fmi2Component, nvr: usize) -> Fmi2Status {
    no_variables_of_type::<M>(c, "fmi2SetBoolean", state::SET, nvr)
}
pub fn set_string<M: Model>(c: Fmi2Component, nvr: usize) -> Fmi2Status {
    no_variables_of_type::<M>(c, "fmi2SetString", state::SET, nvr)
}

/// A function whose capability flag is false: an error with the reason.
pub fn unsupported<M: Model>(c: Fmi2Component, function: &str, mask: u32, why: &str) -> Fmi2Status {
    guarded::<M>(c, function, mask, |instance| instance.refuse(function, &format!("not supported: {why}")))
}

pub fn do_step<M: Model>(c: Fmi2Component, communication_point: f64, step: f64, _no_set_prior: Fmi2Boolean) -> Fmi2Status {
    guarded::<M>(c, "fmi2DoStep", state::DO_STEP, |instance| instance.do_step(communication_point, step))
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut Fmi2Status) -> Fmi2Status {
    guarded::<M>(c, "fmi2GetStatus", state::GET_STATUS, |instance| {
        if value.is_null() {
            return instance.refuse("fmi2GetStatus", "value is NULL");
        }
        match kind {
            FMI2_DO_STEP_STATUS => {
                instance.logger.error("fmi2GetStatus(fmi2DoStepStatus): no asynchronous step is pending (fmi2DoStep never returns fmi2Pending)");
                Fmi2Status::Discard
            }
            _ => instance.refuse("fmi2GetStatus", &format!("status kind {kind} is not a fmi2Status"))
        }
    })
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    guarded::<M>(c, "fmi2GetRealStatus", state::GET_STATUS, |instance| {
        if value.is_null() {
            return instance.refuse("fmi2GetRealStatus", "value is NULL");
        }
        match kind {
            FMI2_LAST_SUCCESSFUL_TIME => {
                // The instance's time is the end of the last successful doStep.
                *value = instance.time();
                Fmi2Status::Ok
            }
            _ => instance.refuse("fmi2GetRealStatus", &format!("status kind {kind} is not a Real status"))
        }
    })
}

/// # Safety
/// `value` null or valid for one write.
pub unsafe fn get_boolean_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
    guarded::<M>(c, "fmi2GetBooleanStatus", state::GET_STATUS, |instance| {
        if value.is_null() {
            return instance.refuse("fmi2GetBooleanStatus", "value is NULL");
        }
        match kind {
            // The slave never asks to end the simulation early.
            FMI2_TERMINATED => {
                *value = FMI2_FALSE;
                Fmi2Status::Ok
            }
            _ => instance.refuse("fmi2GetBooleanStatus", &format!("status kind {kind} is not a Boolean status"))
        }
    })
}

pub fn get_integer_status<M: Model>(c: Fmi2Component, kind: c_int) -> Fmi2Status {
    unsupported::<M>(c, "fmi2GetIntegerStatus", state::GET_STATUS, &format!("status kind {kind}: there is no Integer status"))
}

pub fn get_string_status<M: Model>(c: Fmi2Component, kind: c_int) -> Fmi2Status {
    unsupported::<M>(c, "fmi2GetStringStatus", state::GET_STATUS, &format!("status kind {kind}: fmi2PendingStatus needs a pending asynchronous step, and there is none"))
}

pub fn cancel_step<M: Model>(c: Fmi2Component) -> Fmi2Status {
    guarded::<M>(c, "fmi2CancelStep", state::CANCEL_STEP, |i| i.refuse("fmi2CancelStep", "no asynchronous step"))
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    guarded::<M>(c, "fmi2GetFMUstate", state::FMU_STATE, |instance| {
        if state.is_null() {
            return instance.refuse("fmi2GetFMUstate", "FMUstate is NULL");
        }
        let snapshot = instance.snapshot();
        // A non-NULL *FMUstate is an earlier state of ours to overwrite (FMI 2.0, 2.1.8).
        match FmuState::<M>::from_raw(*state) {
            Some(existing) => {
                existing.snapshot = snapshot;
                existing.serialized = None;
            }
            None if (*state).is_null() => *state = FmuState::<M>::new(snapshot).into_raw(),
            None => return instance.refuse("fmi2GetFMUstate", "*FMUstate is neither NULL nor a state of this FMU"),
        }
        Fmi2Status::Ok
    })
}

/// # Safety
/// `state` null or from this FMU's fmi2GetFMUstate / fmi2DeSerializeFMUstate.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    guarded::<M>(c, "fmi2SetFMUstate", state::FMU_STATE, |instance| {
        let Some(saved) = FmuState::<M>::from_raw(state) else {
            return instance.refuse("fmi2SetFMUstate", "FMUstate is NULL or not a state of this FMU");
        };
        match instance.restore(&saved.snapshot) {
            Ok(()) => Fmi2Status::Ok,
            Err(message) => instance.refuse("fmi2SetFMUstate", &format!("{message}; the instance is unchanged")),
        }
    })
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    guarded::<M>(c, "fmi2FreeFMUstate", state::FMU_STATE, |instance| {
        if state.is_null() {
            return instance.refuse("fmi2FreeFMUstate", "FMUstate is NULL");
        }
        if (*state).is_null() {
            return Fmi2Status::Ok;
        }
        if FmuState::<M>::from_raw(*state).is_none() {
            return instance.refuse("fmi2FreeFMUstate", "*FMUstate is not a state of this FMU");
        }
        FmuState::<M>::free_raw(*state);
        *state = std::ptr::null_mut();
        Fmi2Status::Ok
    })
}

/// # Safety
/// `state` as for set_fmu_state; `size` null or valid for one write.
pub unsafe fn serialized_fmu_state_size<M: Model>(c: Fmi2Component, state: Fmi2FmuState, size: *mut usize) -> Fmi2Status {
    guarded::<M>(c, "fmi2SerializedFMUstateSize", state::FMU_STATE, |instance| {
        let Some(saved) = FmuState::<M>::from_raw(state) else {
            return instance.refuse("fmi2SerializedFMUstateSize", "FMUstate is NULL or not a state of this FMU");
        };
        if size.is_null() {
            return instance.refuse("fmi2SerializedFMUstateSize", "size is NULL");
        }
        match saved.serialized() {
            Ok(bytes) => {
                *size = bytes.len();
                Fmi2Status::Ok
            }
            Err(message) => instance.refuse("fmi2SerializedFMUstateSize", &message),
        }
    })
}

/// # Safety
/// `bytes` valid for `size` writes.
pub unsafe fn serialize_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState, bytes: *mut Fmi2Byte, size: usize) -> Fmi2Status {
    guarded::<M>(c, "fmi2SerializeFMUstate", state::FMU_STATE, |instance| {
        let Some(saved) = FmuState::<M>::from_raw(state) else {
            return instance.refuse("fmi2SerializeFMUstate", "FMUstate is NULL or not a state of this FMU");
        };
        let serialized = match saved.serialized() {
            Ok(b) => b,
            Err(message) => return instance.refuse("fmi2SerializeFMUstate", &message),
        };
        if size != serialized.len() {
            return instance.refuse(
                "fmi2SerializeFMUstate",
                &format!("size = {size}, but the state takes {} bytes (fmi2SerializedFMUstateSize)", serialized.len()),
            );
        }
        let out = match slice_mut(instance, "fmi2SerializeFMUstate", "serializedState", bytes as *mut u8, size) {
            Ok(out) => out,
            Err(status) => return status,
        };
        out.copy_from_slice(serialized);
        Fmi2Status::Ok
    })
}

/// # Safety
/// `bytes` valid for `size` reads; `state` null or valid for reading and writing one pointer.
pub unsafe fn deserialize_fmu_state<M: Model>(c: Fmi2Component, bytes: *const Fmi2Byte, size: usize, state: *mut Fmi2FmuState) -> Fmi2Status {
    guarded::<M>(c, "fmi2DeSerializeFMUstate", state::FMU_STATE, |instance| {
        if state.is_null() {
            return instance.refuse("fmi2DeSerializeFMUstate", "FMUstate is NULL");
        }
        let input = match slice(instance, "fmi2DeSerializeFMUstate", "serializedState", bytes as *const u8, size) {
            Ok(input) => input,
            Err(status) => return status,
        };
        let snapshot = match fmu_state::deserialize::<M>(input) {
            Ok(snapshot) => snapshot,
            Err(message) => return instance.refuse("fmi2DeSerializeFMUstate", &format!("invalid state: {message}")),
        };
        match FmuState::<M>::from_raw(*state) {
            Some(existing) => {
                existing.snapshot = snapshot;
                existing.serialized = None;
            }
            None if (*state).is_null() => *state = FmuState::<M>::new(snapshot).into_raw(),
            None => return instance.refuse("fmi2DeSerializeFMUstate", "*FMUstate is neither NULL nor a state of this FMU"),
        }
        Fmi2Status::Ok
    })
}
