//! The Model Exchange functions over the continuous states (set the time and the states, get the
//! states, derivatives, nominals and event indicators, enter Continuous-Time Mode) have the same
//! shape in FMI 2.0 and FMI 3.0 but for their names and C types: one macro exports them for
//! both, over the version's model_exchange module, which forwards to [`super::model_exchange`].

/// Exports those functions under the version's names and C types. Expanded inside
/// `export_fmi2!` / `export_fmi3!` with `ModelExchange`, where `M` is the model, `me` the
/// version's model_exchange module and `StateVector` in scope.
#[doc(hidden)]
#[macro_export]
macro_rules! export_continuous_state_functions {
    (
        instance: $instance:ty, status: $status:ty;
        $enter_continuous_time_mode:ident, $set_time:ident, $set_states:ident, $get_derivatives:ident,
        $get_event_indicators:ident, $get_states:ident, $get_nominals:ident $(,)?
    ) => {
        #[no_mangle]
        pub extern "C" fn $enter_continuous_time_mode(instance: $instance) -> $status { me::enter_continuous_time_mode::<M>(instance) }
        #[no_mangle]
        pub extern "C" fn $set_time(instance: $instance, time: f64) -> $status { me::set_time::<M>(instance, time) }
        #[no_mangle]
        pub unsafe extern "C" fn $set_states(instance: $instance, x: *const f64, n: usize) -> $status {
            me::set_continuous_states::<M>(instance, x, n)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $get_derivatives(instance: $instance, dx: *mut f64, n: usize) -> $status {
            me::get_state_vector::<M>(instance, stringify!($get_derivatives), StateVector::Derivatives, dx, n)
        }
        #[no_mangle]
        pub extern "C" fn $get_event_indicators(instance: $instance, _indicators: *mut f64, n: usize) -> $status {
            me::get_event_indicators::<M>(instance, n)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $get_states(instance: $instance, x: *mut f64, n: usize) -> $status {
            me::get_state_vector::<M>(instance, stringify!($get_states), StateVector::States, x, n)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $get_nominals(instance: $instance, nominals: *mut f64, n: usize) -> $status {
            me::get_state_vector::<M>(instance, stringify!($get_nominals), StateVector::Nominals, nominals, n)
        }
    };
}
