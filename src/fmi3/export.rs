//! The exported symbols of one FMU binary for FMI 3.0: every function of fmi3Functions.h.

/// fmi3 functions that only report what is not provided (helper of [`export_fmi3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_not_provided {
    ($( $name:ident ( $($arg:ident : $t:ty),* ) => $why:expr ;)*) => { $(
        #[no_mangle]
        pub extern "C" fn $name(instance: Fmi3Instance, $($arg: $t),*) -> Fmi3Status {
            $( let _ = $arg; )*
            u::not_provided::<M>(instance, stringify!($name), $why)
        }
    )* };
}

/// Defines the 75 functions of FMI 3.0 for `$model`: Co-Simulation, and with `ModelExchange`
/// Model Exchange too (the model implements [`ContinuousModel`](crate::model::ContinuousModel)
/// and its `INFO.model_exchange` is true); the others report that they are not provided.
/// Use once, in the FMU's cdylib crate: `frictionfmu::export_fmi3!(MyModel);` or
/// `frictionfmu::export_fmi3!(MyModel, ModelExchange);`
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::export_fmi3!(@functions $model, {
            #[no_mangle]
            pub extern "C" fn fmi3InstantiateModelExchange(_name: Fmi3String, _token: Fmi3String, _resources: Fmi3String, _visible: bool,
                _logging_on: bool, environment: Fmi3InstanceEnvironment, log_message: Fmi3LogMessageCallback) -> Fmi3Instance {
                u::instantiate::<M>("fmi3InstantiateModelExchange", environment, log_message)
            }
            $crate::fmi3_not_provided! {
                fmi3GetDirectionalDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize,
                    seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => u::DIRECTIONAL;
                fmi3EnterContinuousTimeMode() => u::MODEL_EXCHANGE;
                fmi3CompletedIntegratorStep(no_set_prior: bool, enter_event_mode: *mut bool, terminate: *mut bool) => u::MODEL_EXCHANGE;
                fmi3SetTime(time: f64) => u::MODEL_EXCHANGE;
                fmi3SetContinuousStates(states: *const f64, n: usize) => u::MODEL_EXCHANGE;
                fmi3GetContinuousStateDerivatives(derivatives: *mut f64, n: usize) => u::MODEL_EXCHANGE;
                fmi3GetEventIndicators(indicators: *mut f64, n: usize) => u::MODEL_EXCHANGE;
                fmi3GetContinuousStates(states: *mut f64, n: usize) => u::MODEL_EXCHANGE;
                fmi3GetNominalsOfContinuousStates(nominals: *mut f64, n: usize) => u::MODEL_EXCHANGE;
                fmi3GetNumberOfEventIndicators(n: *mut usize) => u::MODEL_EXCHANGE;
                fmi3GetNumberOfContinuousStates(n: *mut usize) => u::MODEL_EXCHANGE;
            }
        });
    };
    ($model:ty, ModelExchange) => {
        $crate::export_fmi3!(@functions $model, {
            const _: () = assert!(<M as $crate::model::Model>::INFO.model_exchange, "the description must declare Model Exchange");
            use $crate::fmi3::model_exchange as me;
            use $crate::instance::model_exchange::{DirectionalArrays, StateVector};
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: Fmi3String, token: Fmi3String, _resources: Fmi3String, _visible: bool,
                logging_on: bool, environment: Fmi3InstanceEnvironment, log_message: Fmi3LogMessageCallback) -> Fmi3Instance {
                f::instantiate_model_exchange::<M>(f::Instantiation {
                    instance_name: name,
                    instantiation_token: token,
                    logging_on,
                    event_mode_used: true,
                    n_required_intermediate_variables: 0,
                    instance_environment: environment,
                    log_message,
                })
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(instance: Fmi3Instance, unknowns: *const u32, n_unknowns: usize,
                knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) -> Fmi3Status {
                me::get_directional_derivative::<M>(instance, DirectionalArrays { unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity })
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(instance: Fmi3Instance, _no_set_prior: bool, enter_event_mode: *mut bool,
                terminate: *mut bool) -> Fmi3Status {
                me::completed_integrator_step::<M>(instance, enter_event_mode, terminate)
            }
            $crate::export_continuous_state_functions! {
                instance: Fmi3Instance, status: Fmi3Status;
                fmi3EnterContinuousTimeMode, fmi3SetTime, fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives,
                fmi3GetEventIndicators, fmi3GetContinuousStates, fmi3GetNominalsOfContinuousStates,
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
                me::get_number_of_event_indicators::<M>(instance, n)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
                me::get_number_of_continuous_states::<M>(instance, n)
            }
        });
    };
    (@functions $model:ty, { $($extra:item)* }) => {
        mod fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use std::ffi::c_char;
            use $crate::fmi3::dependencies as d;
            use $crate::fmi3::functions as f;
            use $crate::fmi3::state;
            use $crate::fmi3::types::*;
            use $crate::fmi3::unsupported as u;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char { f::get_version() }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(instance: Fmi3Instance, on: bool, n: usize, categories: *const Fmi3String) -> Fmi3Status {
                f::set_debug_logging::<M>(instance, on, n, categories)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: Fmi3String, token: Fmi3String, _resources: Fmi3String, _visible: bool,
                logging_on: bool, event_mode_used: bool, _early_return_allowed: bool, _required: *const u32, n_required: usize,
                environment: Fmi3InstanceEnvironment, log_message: Fmi3LogMessageCallback,
                _intermediate_update: Fmi3IntermediateUpdateCallback) -> Fmi3Instance {
                f::instantiate_co_simulation::<M>(f::Instantiation {
                    instance_name: name,
                    instantiation_token: token,
                    logging_on,
                    event_mode_used,
                    n_required_intermediate_variables: n_required,
                    instance_environment: environment,
                    log_message,
                })
            }
            #[no_mangle]
            pub extern "C" fn fmi3InstantiateScheduledExecution(_name: Fmi3String, _token: Fmi3String, _resources: Fmi3String, _visible: bool,
                _logging_on: bool, environment: Fmi3InstanceEnvironment, log_message: Fmi3LogMessageCallback,
                _clock_update: Fmi3ClockUpdateCallback, _lock: Fmi3LockPreemptionCallback, _unlock: Fmi3LockPreemptionCallback) -> Fmi3Instance {
                u::instantiate::<M>("fmi3InstantiateScheduledExecution", environment, log_message)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: Fmi3Instance) { f::free_instance::<M>(instance) }
            #[no_mangle]
            pub extern "C" fn fmi3EnterInitializationMode(instance: Fmi3Instance, _tolerance_defined: bool, _tolerance: f64,
                start: f64, stop_defined: bool, stop: f64) -> Fmi3Status {
                f::enter_initialization_mode::<M>(instance, start, stop_defined, stop)
            }
            #[no_mangle]
            pub extern "C" fn fmi3ExitInitializationMode(instance: Fmi3Instance) -> Fmi3Status { f::exit_initialization_mode::<M>(instance) }
            #[no_mangle]
            pub extern "C" fn fmi3EnterEventMode(instance: Fmi3Instance) -> Fmi3Status { f::enter_event_mode::<M>(instance) }
            #[no_mangle]
            pub extern "C" fn fmi3Terminate(instance: Fmi3Instance) -> Fmi3Status { f::terminate::<M>(instance) }
            #[no_mangle]
            pub extern "C" fn fmi3Reset(instance: Fmi3Instance) -> Fmi3Status { f::reset::<M>(instance) }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *mut f64, n_values: usize) -> Fmi3Status {
                f::get_float64::<M>(instance, vr, n_vr, values, n_values)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *mut i32, n_values: usize) -> Fmi3Status {
                f::get_int32::<M>(instance, vr, n_vr, values, n_values)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *const f64, n_values: usize) -> Fmi3Status {
                f::set_float64::<M>(instance, vr, n_vr, values, n_values)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(instance: Fmi3Instance, vr: *const u32, n_vr: usize, values: *const i32, n_values: usize) -> Fmi3Status {
                f::set_int32::<M>(instance, vr, n_vr, values, n_values)
            }
            $crate::export_no_variables_of_type! {
                instance: Fmi3Instance, status: Fmi3Status, refuse: u::no_variables, after_values: (_n_values);
                fmi3GetFloat32 / fmi3SetFloat32: f32,
                fmi3GetInt8 / fmi3SetInt8: i8,
                fmi3GetUInt8 / fmi3SetUInt8: u8,
                fmi3GetInt16 / fmi3SetInt16: i16,
                fmi3GetUInt16 / fmi3SetUInt16: u16,
                fmi3GetUInt32 / fmi3SetUInt32: u32,
                fmi3GetInt64 / fmi3SetInt64: i64,
                fmi3GetUInt64 / fmi3SetUInt64: u64,
                fmi3GetBoolean / fmi3SetBoolean: bool,
                fmi3GetString / fmi3SetString: Fmi3String,
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetBinary(instance: Fmi3Instance, _vr: *const u32, n_vr: usize, _sizes: *mut usize,
                _values: *mut *const u8, _n_values: usize) -> Fmi3Status {
                u::no_variables::<M>(instance, "fmi3GetBinary", state::GET, n_vr)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetBinary(instance: Fmi3Instance, _vr: *const u32, n_vr: usize, _sizes: *const usize,
                _values: *const *const u8, _n_values: usize) -> Fmi3Status {
                u::no_variables::<M>(instance, "fmi3SetBinary", state::SET, n_vr)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(instance: Fmi3Instance, vr: u32, n: *mut usize) -> Fmi3Status {
                d::get_number_of_variable_dependencies::<M>(instance, vr, n)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(instance: Fmi3Instance, dependent: u32, dependent_elements: *mut usize,
                independents: *mut u32, independent_elements: *mut usize, kinds: *mut i32, n: usize) -> Fmi3Status {
                let out = d::DependencyArrays {
                    element_indices_of_dependent: dependent_elements,
                    independents,
                    element_indices_of_independents: independent_elements,
                    dependency_kinds: kinds,
                };
                d::get_variable_dependencies::<M>(instance, dependent, out, n)
            }
            $crate::export_fmu_state_functions! {
                instance: Fmi3Instance, state: Fmi3FmuState, byte: Fmi3Byte, status: Fmi3Status;
                fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState,
                fmi3SerializedFMUStateSize, fmi3SerializeFMUState, fmi3DeserializeFMUState,
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(instance: Fmi3Instance, need_update: *mut bool, terminate: *mut bool,
                nominals_changed: *mut bool, values_changed: *mut bool, next_defined: *mut bool, next_time: *mut f64) -> Fmi3Status {
                f::update_discrete_states::<M>(instance, f::DiscreteStateFlags {
                    discrete_states_need_update: need_update,
                    terminate_simulation: terminate,
                    nominals_changed,
                    values_changed,
                    next_event_time_defined: next_defined,
                    next_event_time: next_time,
                })
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterStepMode(instance: Fmi3Instance) -> Fmi3Status { f::enter_step_mode::<M>(instance) }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(instance: Fmi3Instance, t: f64, h: f64, _no_set_prior: bool, event_handling_needed: *mut bool,
                terminate_simulation: *mut bool, early_return: *mut bool, last_successful_time: *mut f64) -> Fmi3Status {
                f::do_step::<M>(instance, t, h, f::StepOutcome { event_handling_needed, terminate_simulation, early_return, last_successful_time })
            }
            $crate::fmi3_not_provided! {
                fmi3GetClock(vr: *const u32, n_vr: usize, values: *mut bool) => u::CLOCKS;
                fmi3SetClock(vr: *const u32, n_vr: usize, values: *const bool) => u::CLOCKS;
                fmi3GetIntervalDecimal(vr: *const u32, n_vr: usize, intervals: *mut f64, qualifiers: *mut i32) => u::CLOCKS;
                fmi3GetIntervalFraction(vr: *const u32, n_vr: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut i32) => u::CLOCKS;
                fmi3GetShiftDecimal(vr: *const u32, n_vr: usize, shifts: *mut f64) => u::CLOCKS;
                fmi3GetShiftFraction(vr: *const u32, n_vr: usize, counters: *mut u64, resolutions: *mut u64) => u::CLOCKS;
                fmi3SetIntervalDecimal(vr: *const u32, n_vr: usize, intervals: *const f64) => u::CLOCKS;
                fmi3SetIntervalFraction(vr: *const u32, n_vr: usize, counters: *const u64, resolutions: *const u64) => u::CLOCKS;
                fmi3SetShiftDecimal(vr: *const u32, n_vr: usize, shifts: *const f64) => u::CLOCKS;
                fmi3SetShiftFraction(vr: *const u32, n_vr: usize, counters: *const u64, resolutions: *const u64) => u::CLOCKS;
                fmi3GetAdjointDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize,
                    seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => u::ADJOINT;
                fmi3EnterConfigurationMode() => u::STRUCTURAL_PARAMETERS;
                fmi3ExitConfigurationMode() => u::STRUCTURAL_PARAMETERS;
                fmi3EvaluateDiscreteStates() => u::EVALUATE_DISCRETE_STATES;
                fmi3GetOutputDerivatives(vr: *const u32, n_vr: usize, orders: *const i32, values: *mut f64, n_values: usize) => u::OUTPUT_DERIVATIVES;
                fmi3ActivateModelPartition(clock: u32, activation_time: f64) => u::SCHEDULED_EXECUTION;
            }
            $($extra)*
        }
    };
}
