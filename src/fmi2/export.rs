//! The exported symbols of one FMU binary.

/// Defines the 25 common and 9 Co-Simulation functions of FMI 2.0 for `$model`, and with
/// `ModelExchange` the 10 Model Exchange functions too (the model implements
/// [`ContinuousModel`](crate::model::ContinuousModel) and its `INFO.model_exchange` is true).
/// Use once, in the FMU's cdylib crate: `frictionfmu::export_fmi2!(MyModel);` or
/// `frictionfmu::export_fmi2!(MyModel, ModelExchange);`
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::export_fmi2!(@functions $model, {
            #[no_mangle]
            pub extern "C" fn fmi2GetDirectionalDerivative(c: Fmi2Component, _unknown: *const u32, _n_unknown: usize,
                _known: *const u32, _n_known: usize, _dv_known: *const f64, _dv_unknown: *mut f64) -> Fmi2Status {
                f::unsupported::<M>(c, "fmi2GetDirectionalDerivative", state::DIRECTIONAL_DERIVATIVE, "providesDirectionalDerivative = false")
            }
        });
    };
    ($model:ty, ModelExchange) => {
        $crate::export_fmi2!(@functions $model, {
            const _: () = assert!(<M as $crate::model::Model>::INFO.model_exchange, "the description must declare Model Exchange");
            use $crate::fmi2::model_exchange as me;
            use $crate::instance::model_exchange::StateVector;
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: Fmi2Component, unknown: *const u32, n_unknown: usize,
                known: *const u32, n_known: usize, dv_known: *const f64, dv_unknown: *mut f64) -> Fmi2Status {
                me::get_directional_derivative::<M>(c, unknown, n_unknown, known, n_known, dv_known, dv_unknown)
            }
            #[no_mangle]
            pub extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2Status { me::enter_event_mode::<M>(c) }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(c: Fmi2Component, info: *mut Fmi2EventInfo) -> Fmi2Status {
                me::new_discrete_states::<M>(c, info)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: Fmi2Component, no_set_prior: Fmi2Boolean,
                enter_event_mode: *mut Fmi2Boolean, terminate: *mut Fmi2Boolean) -> Fmi2Status {
                me::completed_integrator_step::<M>(c, no_set_prior, enter_event_mode, terminate)
            }
            $crate::export_continuous_state_functions! {
                instance: Fmi2Component, status: Fmi2Status;
                fmi2EnterContinuousTimeMode, fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives,
                fmi2GetEventIndicators, fmi2GetContinuousStates, fmi2GetNominalsOfContinuousStates,
            }
        });
    };
    (@functions $model:ty, { $($extra:item)* }) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::ffi::{c_char, c_int};
            use $crate::fmi2::functions as f;
            use $crate::fmi2::state;
            use $crate::fmi2::types::*;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char { f::get_types_platform() }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char { f::get_version() }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: Fmi2Component, on: Fmi2Boolean, n: usize, categories: *const Fmi2String) -> Fmi2Status {
                f::set_debug_logging::<M>(c, on, n, categories)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(name: Fmi2String, kind: c_int, guid: Fmi2String, resources: Fmi2String,
                functions: *const Fmi2CallbackFunctions, visible: Fmi2Boolean, logging_on: Fmi2Boolean) -> Fmi2Component {
                f::instantiate::<M>(name, kind, guid, resources, functions, visible, logging_on)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) { f::free_instance::<M>(c) }
            #[no_mangle]
            pub extern "C" fn fmi2SetupExperiment(c: Fmi2Component, tol_defined: Fmi2Boolean, tol: f64, start: f64, stop_defined: Fmi2Boolean, stop: f64) -> Fmi2Status {
                f::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
            }
            #[no_mangle]
            pub extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status { f::enter_initialization_mode::<M>(c) }
            #[no_mangle]
            pub extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status { f::exit_initialization_mode::<M>(c) }
            #[no_mangle]
            pub extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status { f::terminate::<M>(c) }
            #[no_mangle]
            pub extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status { f::reset::<M>(c) }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut f64) -> Fmi2Status {
                f::get_real::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(c: Fmi2Component, vr: *const u32, nvr: usize, value: *mut Fmi2Integer) -> Fmi2Status {
                f::get_integer::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const f64) -> Fmi2Status {
                f::set_real::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(c: Fmi2Component, vr: *const u32, nvr: usize, value: *const Fmi2Integer) -> Fmi2Status {
                f::set_integer::<M>(c, vr, nvr, value)
            }
            $crate::export_no_variables_of_type! {
                instance: Fmi2Component, status: Fmi2Status, refuse: f::no_variables_of_type, after_values: ();
                fmi2GetBoolean / fmi2SetBoolean: Fmi2Boolean,
                fmi2GetString / fmi2SetString: Fmi2String,
            }
            $crate::export_fmu_state_functions! {
                instance: Fmi2Component, state: Fmi2FmuState, byte: Fmi2Byte, status: Fmi2Status;
                fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
                fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate,
            }
            $($extra)*
            #[no_mangle]
            pub extern "C" fn fmi2SetRealInputDerivatives(c: Fmi2Component, _vr: *const u32, _nvr: usize, _order: *const Fmi2Integer, _value: *const f64) -> Fmi2Status {
                f::unsupported::<M>(c, "fmi2SetRealInputDerivatives", state::SET_INPUT_DERIVATIVES, "canInterpolateInputs = false")
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetRealOutputDerivatives(c: Fmi2Component, _vr: *const u32, _nvr: usize, _order: *const Fmi2Integer, _value: *mut f64) -> Fmi2Status {
                f::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", state::GET_OUTPUT_DERIVATIVES, "maxOutputDerivativeOrder = 0")
            }
            #[no_mangle]
            pub extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f64, no_set_prior: Fmi2Boolean) -> Fmi2Status {
                f::do_step::<M>(c, t, h, no_set_prior)
            }
            #[no_mangle]
            pub extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status { f::cancel_step::<M>(c) }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: Fmi2Component, kind: c_int, value: *mut Fmi2Status) -> Fmi2Status {
                f::get_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: Fmi2Component, kind: c_int, value: *mut f64) -> Fmi2Status {
                f::get_real_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetIntegerStatus(c: Fmi2Component, kind: c_int, _value: *mut Fmi2Integer) -> Fmi2Status {
                f::get_integer_status::<M>(c, kind)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Fmi2Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
                f::get_boolean_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetStringStatus(c: Fmi2Component, kind: c_int, _value: *mut Fmi2String) -> Fmi2Status {
                f::get_string_status::<M>(c, kind)
            }
        }
    };
}
