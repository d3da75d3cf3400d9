//! The FMI 3.0 Co-Simulation functions, generic over the model: the C arguments of FMI 3.0
//! over the version-neutral core ([`crate::instance`]). `export_fmi3!` wraps each in an
//! `extern "C"` symbol; [`super::unsupported`] holds the ones this FMU does not provide.

use std::ffi::c_char;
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

/// What FMI 3.0 adds to the core's instance: the importer's choice at instantiation.
pub struct Options {
    /// eventModeUsed of fmi3InstantiateCoSimulation: Event Mode after initialisation and
    /// fmi3EnterEventMode allowed.
    pub event_mode_used: bool,
}

pub type Instance<M> = Handle<M, Options>;

static API: Api = Api { prefix: "fmi3", state_name: state::name, independent_time: true };

static STATE_CALLS: StateCalls = StateCalls {
    get: "fmi3GetFMUState",
    set: "fmi3SetFMUState",
    free: "fmi3FreeFMUState",
    size: "fmi3SerializedFMUStateSize",
    serialize: "fmi3SerializeFMUState",
    deserialize: "fmi3DeserializeFMUState",
    argument: "FMUState",
    allowed: state::ANY,
};

pub fn call<M: Model>(instance: Fmi3Instance, function: &str, allowed: Phases, body: impl FnOnce(&mut Instance<M>) -> Status) -> Fmi3Status {
    guarded::<M, Options>(instance, function, allowed, body).into()
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The arguments of fmi3InstantiateCoSimulation / fmi3InstantiateModelExchange that the FMU uses.
pub struct Instantiation {
    pub instance_name: Fmi3String,
    pub instantiation_token: Fmi3String,
    pub logging_on: bool,
    /// Co-Simulation only (Model Exchange always has Event Mode).
    pub event_mode_used: bool,
    /// earlyReturnAllowed is accepted and has no effect: fmi3DoStep never returns early.
    pub n_required_intermediate_variables: usize,
    pub instance_environment: Fmi3InstanceEnvironment,
    pub log_message: Fmi3LogMessageCallback,
}

/// # Safety
/// The strings null or valid C strings.
pub unsafe fn instantiate_co_simulation<M: Model>(args: Instantiation) -> Fmi3Instance {
    instantiate::<M>("fmi3InstantiateCoSimulation", Interface::CoSimulation, args)
}

/// Section 3.2.1; only for a model whose description declares Model Exchange (the export macro
/// checks).
///
/// # Safety
/// The strings null or valid C strings.
pub unsafe fn instantiate_model_exchange<M: Model>(args: Instantiation) -> Fmi3Instance {
    instantiate::<M>("fmi3InstantiateModelExchange", Interface::ModelExchange, Instantiation { event_mode_used: true, ..args })
}

/// # Safety
/// The strings null or valid C strings.
unsafe fn instantiate<M: Model>(function: &str, interface: Interface, args: Instantiation) -> Fmi3Instance {
    let result = catch_unwind(|| {
        let logger = super::logger::logger(args.log_message, args.instance_environment, args.logging_on);
        if args.instance_name.is_null() {
            logger.error(&format!("{function}: instanceName is NULL"));
            return std::ptr::null_mut();
        }
        if !token_matches::<M>(&logger, function, "instantiationToken", args.instantiation_token, M::INSTANTIATION_TOKEN) {
            return std::ptr::null_mut();
        }
        // Section 2.3.1: only variables with intermediateUpdate = "true" may be required; there are none.
        if args.n_required_intermediate_variables > 0 {
            logger.error(&format!(
                "{function}: nRequiredIntermediateVariables = {}, but no variable of {} has intermediateUpdate = \"true\"",
                args.n_required_intermediate_variables,
                M::INFO.model_identifier
            ));
            return std::ptr::null_mut();
        }
        logger.event(&format!("instantiated {} for {} (eventModeUsed = {})", M::INFO.model_identifier, interface.name(), args.event_mode_used));
        Instance::<M>::into_raw(Core::new(&API, interface, logger), Options { event_mode_used: args.event_mode_used })
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `instance` null or from `instantiate_co_simulation::<M>`; it must not be used afterwards.
pub unsafe fn free_instance<M: Model>(instance: Fmi3Instance) {
    Instance::<M>::free_raw(instance)
}

/// # Safety
/// `categories` must point to `n` C strings when n > 0.
pub unsafe fn set_debug_logging<M: Model>(instance: Fmi3Instance, on: bool, n: usize, categories: *const Fmi3String) -> Fmi3Status {
    call::<M>(instance, "fmi3SetDebugLogging", state::ANY, |i| {
        crate::instance::handle::set_debug_logging(&mut i.core, "fmi3SetDebugLogging", "nCategories", on, n, categories)
    })
}

/// fmi3EnterInitializationMode takes the experiment's times that FMI 2.0 passed to
/// fmi2SetupExperiment (section 2.3.2); the tolerance is not used (see `integrator_tolerance`).
pub fn enter_initialization_mode<M: Model>(instance: Fmi3Instance, start: f64, stop_defined: bool, stop: f64) -> Fmi3Status {
    const F: &str = "fmi3EnterInitializationMode";
    call::<M>(instance, F, state::ENTER_INITIALIZATION_MODE, |i| match i.core.setup_experiment(F, start, stop_defined.then_some(stop)) {
        Status::Ok => i.core.enter_initialization_mode(),
        refused => refused,
    })
}

/// Section 2.3.3: to Event Mode if the importer uses it, otherwise to Step Mode.
pub fn exit_initialization_mode<M: Model>(instance: Fmi3Instance) -> Fmi3Status {
    const F: &str = "fmi3ExitInitializationMode";
    call::<M>(instance, F, state::EXIT_INITIALIZATION_MODE, |i| {
        let next = i.core.phase_after_initialization(if i.ext.event_mode_used { Phase::Event } else { Phase::Stepping });
        i.core.exit_initialization_mode(F, next)
    })
}

/// Section 4.2.1: from Step Mode, only if eventModeUsed was true at instantiation; section 3.2.1:
/// from Continuous-Time Mode.
pub fn enter_event_mode<M: Model>(instance: Fmi3Instance) -> Fmi3Status {
    const F: &str = "fmi3EnterEventMode";
    call::<M>(instance, F, state::ENTER_EVENT_MODE, |i| {
        if i.ext.event_mode_used {
            i.core.switch_mode(Phase::Event)
        } else {
            i.core.refuse(F, "the instance was created with eventModeUsed = false, so Event Mode must not be entered (section 4.2.1)")
        }
    })
}

pub fn enter_step_mode<M: Model>(instance: Fmi3Instance) -> Fmi3Status {
    call::<M>(instance, "fmi3EnterStepMode", state::ENTER_STEP_MODE, |i| i.core.switch_mode(Phase::Stepping))
}

/// The outputs of fmi3UpdateDiscreteStates.
pub struct DiscreteStateFlags {
    pub discrete_states_need_update: *mut bool,
    pub terminate_simulation: *mut bool,
    pub nominals_changed: *mut bool,
    pub values_changed: *mut bool,
    pub next_event_time_defined: *mut bool,
    pub next_event_time: *mut f64,
}

/// Ends the super-dense instant: the models have no discrete states beyond their sampling,
/// which fmi3DoStep handles, so nothing changes and no further event is announced.
///
/// # Safety
/// The pointers in `flags` null or valid for one write.
pub unsafe fn update_discrete_states<M: Model>(instance: Fmi3Instance, flags: DiscreteStateFlags) -> Fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    call::<M>(instance, F, state::UPDATE_DISCRETE_STATES, |i| {
        let booleans = [flags.discrete_states_need_update, flags.terminate_simulation, flags.nominals_changed, flags.values_changed, flags.next_event_time_defined];
        if booleans.iter().any(|p| p.is_null()) || flags.next_event_time.is_null() {
            return i.core.refuse(F, "an output argument is NULL");
        }
        for p in booleans {
            *p = false;
        }
        *flags.next_event_time = 0.0;
        Status::Ok
    })
}

pub fn terminate<M: Model>(instance: Fmi3Instance) -> Fmi3Status {
    call::<M>(instance, "fmi3Terminate", state::TERMINATE, |i| i.core.terminate())
}

pub fn reset<M: Model>(instance: Fmi3Instance) -> Fmi3Status {
    call::<M>(instance, "fmi3Reset", state::ANY, |i| i.core.reset())
}

fn values_call(function: &'static str, allowed: Phases, var_type: VarType, n_value_references: usize, n_values: usize) -> Call<'static> {
    Call { function, allowed, var_type, count_name: "nValueReferences", n_value_references, n_values }
}

/// # Safety
/// `vr` and `values` null or valid for `n_vr` / `n_values` elements.
pub unsafe fn get_float64<M: Model>(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *mut f64, n_values: usize) -> Fmi3Status {
    let call = values_call("fmi3GetFloat64", state::GET, VarType::Real, n_vr, n_values);
    access::get_values::<M, Options, f64>(instance, &call, vr, values, |x| x).into()
}

/// # Safety
/// As for `get_float64`.
pub unsafe fn get_int32<M: Model>(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *mut i32, n_values: usize) -> Fmi3Status {
    let call = values_call("fmi3GetInt32", state::GET, VarType::Integer, n_vr, n_values);
    access::get_values::<M, Options, i32>(instance, &call, vr, values, |x| x as i32).into()
}

/// # Safety
/// As for `get_float64`.
pub unsafe fn set_float64<M: Model>(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *const f64, n_values: usize) -> Fmi3Status {
    let call = values_call("fmi3SetFloat64", state::SET, VarType::Real, n_vr, n_values);
    access::set_values::<M, Options, f64>(instance, &call, vr, values, |x| x).into()
}

/// # Safety
/// As for `get_float64`.
pub unsafe fn set_int32<M: Model>(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *const i32, n_values: usize) -> Fmi3Status {
    let call = values_call("fmi3SetInt32", state::SET, VarType::Integer, n_vr, n_values);
    access::set_values::<M, Options, i32>(instance, &call, vr, values, |x| x as f64).into()
}

/// The outputs of fmi3DoStep.
pub struct StepOutcome {
    pub event_handling_needed: *mut bool,
    pub terminate_simulation: *mut bool,
    pub early_return: *mut bool,
    pub last_successful_time: *mut f64,
}

impl StepOutcome {
    /// Some pointer is null, that is the lowest address is 0: three minimums, which LLVM keeps
    /// scalar (four null tests it packs into vector steps that cost more than they save).
    #[inline(always)]
    fn any_null(&self) -> bool {
        let lowest = (self.event_handling_needed as usize)
            .min(self.terminate_simulation as usize)
            .min(self.early_return as usize)
            .min(self.last_successful_time as usize);
        lowest == 0
    }
}

/// Section 4.2.1: the models have no events and never return early, so the flags are false
/// and lastSuccessfulTime is the time reached (unchanged when the step is refused).
/// noSetFMUStatePriorToCurrentPoint is accepted: states are kept by the importer's handles only.
///
/// # Safety
/// The pointers in `outcome` null or valid for one write.
pub unsafe fn do_step<M: Model>(instance: Fmi3Instance, communication_point: f64, step: f64, outcome: StepOutcome) -> Fmi3Status {
    const F: &str = "fmi3DoStep";
    call::<M>(instance, F, state::DO_STEP, |i| {
        if outcome.any_null() {
            return i.core.refuse(F, "an output argument (eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) is NULL");
        }
        let status = i.core.do_step(F, communication_point, step);
        *outcome.event_handling_needed = false;
        *outcome.terminate_simulation = false;
        *outcome.early_return = false;
        *outcome.last_successful_time = i.core.time();
        status
    })
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn get_fmu_state<M: Model>(instance: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    STATE_CALLS.get::<M, Options>(instance, M::INSTANTIATION_TOKEN, state).into()
}

/// # Safety
/// `state` null or from this FMU's fmi3GetFMUState / fmi3DeserializeFMUState.
pub unsafe fn set_fmu_state<M: Model>(instance: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    STATE_CALLS.set::<M, Options>(instance, state).into()
}

/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn free_fmu_state<M: Model>(instance: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    STATE_CALLS.free::<M, Options>(instance, state).into()
}

/// # Safety
/// `state` as for set_fmu_state; `size` null or valid for one write.
pub unsafe fn serialized_fmu_state_size<M: Model>(instance: Fmi3Instance, state: Fmi3FmuState, size: *mut usize) -> Fmi3Status {
    STATE_CALLS.size::<M, Options>(instance, state, size).into()
}

/// # Safety
/// `bytes` null or valid for `size` writes.
pub unsafe fn serialize_fmu_state<M: Model>(instance: Fmi3Instance, state: Fmi3FmuState, bytes: *mut Fmi3Byte, size: usize) -> Fmi3Status {
    STATE_CALLS.serialize::<M, Options>(instance, state, bytes, size).into()
}

/// # Safety
/// `bytes` null or valid for `size` reads; `state` null or valid for reading and writing one pointer.
pub unsafe fn deserialize_fmu_state<M: Model>(instance: Fmi3Instance, bytes: *const Fmi3Byte, size: usize, state: *mut Fmi3FmuState) -> Fmi3Status {
    STATE_CALLS.deserialize::<M, Options>(instance, M::INSTANTIATION_TOKEN, bytes, size, state).into()
}
