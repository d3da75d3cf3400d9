//! The six FMU-state functions (get, set, free, serialized size, serialize, deserialize) have
//! the same shape in FMI 2.0 and FMI 3.0 but for their names and C types: one macro exports them
//! for both, over the version's functions module, which forwards to [`super::state_calls`].

/// Exports the FMU-state functions under the version's names and C types. Expanded inside
/// `export_fmi2!` / `export_fmi3!`, where `M` is the model and `f` the version's functions.
#[doc(hidden)]
#[macro_export]
macro_rules! export_fmu_state_functions {
    (
        instance: $instance:ty, state: $state:ty, byte: $byte:ty, status: $status:ty;
        $get:ident, $set:ident, $free:ident, $size:ident, $serialize:ident, $deserialize:ident $(,)?
    ) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(instance: $instance, state: *mut $state) -> $status {
            f::get_fmu_state::<M>(instance, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(instance: $instance, state: $state) -> $status {
            f::set_fmu_state::<M>(instance, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $free(instance: $instance, state: *mut $state) -> $status {
            f::free_fmu_state::<M>(instance, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $size(instance: $instance, state: $state, size: *mut usize) -> $status {
            f::serialized_fmu_state_size::<M>(instance, state, size)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $serialize(instance: $instance, state: $state, bytes: *mut $byte, size: usize) -> $status {
            f::serialize_fmu_state::<M>(instance, state, bytes, size)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $deserialize(instance: $instance, bytes: *const $byte, size: usize, state: *mut $state) -> $status {
            f::deserialize_fmu_state::<M>(instance, bytes, size, state)
        }
    };
}
