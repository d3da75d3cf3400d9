//! fmiGet / fmiSet of a variable type the model has none of: the same in FMI 2.0 and FMI 3.0 but
//! for their names, C types and FMI 3.0's trailing nValues; one macro exports them for both.

/// Exports a get and a set per type, each an error for any value reference. Expanded inside
/// `export_fmi2!` / `export_fmi3!`, where `M` is the model and `state` the version's phases;
/// `after_values` names the arguments after the values array (FMI 3.0: nValues), and
/// `refuse` is the version's function that answers the call.
#[doc(hidden)]
#[macro_export]
macro_rules! export_no_variables_of_type {
    (
        instance: $instance:ty, status: $status:ty, refuse: $module:ident::$refuse:ident, after_values: $after:tt;
        $( $get:ident / $set:ident : $t:ty ),* $(,)?
    ) => { $(
        $crate::export_no_variables_of_type!(@pair $instance, $status, $module::$refuse, $after, $get, $set, $t);
    )* };
    (@pair $instance:ty, $status:ty, $module:ident::$refuse:ident, ($($after:ident),*), $get:ident, $set:ident, $t:ty) => {
        #[no_mangle]
        pub extern "C" fn $get(instance: $instance, _vr: *const u32, n_vr: usize, _values: *mut $t $(, $after: usize)*) -> $status {
            $( let _ = $after; )*
            $module::$refuse::<M>(instance, stringify!($get), state::GET, n_vr)
        }
        #[no_mangle]
        pub extern "C" fn $set(instance: $instance, _vr: *const u32, n_vr: usize, _values: *const $t $(, $after: usize)*) -> $status {
            $( let _ = $after; )*
            $module::$refuse::<M>(instance, stringify!($set), state::SET, n_vr)
        }
    };
}
