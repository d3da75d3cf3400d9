//! fmiGet / fmiSet over C arrays, for every variable type both versions serve from the f64
//! values array (Real/Float64 and Integer/Int32).

use std::ffi::c_void;

use super::core::Core;
use super::handle::{check_length, guarded, slice, slice_mut, Handle};
use super::phase::Phases;
use super::status::Status;
use crate::model::Model;
use crate::variables::VarType;

/// One get or set call: its name, its legal phases and the C arrays' shape.
pub struct Call<'a> {
    pub function: &'a str,
    pub allowed: Phases,
    pub var_type: VarType,
    /// Name of the value-reference count in the C signature ("nvr", "nValueReferences").
    pub count_name: &'a str,
    pub n_value_references: usize,
    /// Length of the values array: FMI 3.0 passes it (nValues), FMI 2.0 has nvr only. All our
    /// variables are scalars, so it must equal the number of value references (FMI 3.0, 2.2.6.2).
    pub n_values: usize,
}

impl Call<'_> {
    /// The value references, once the lengths are checked (slices are made only from checked lengths).
    ///
    /// # Safety
    /// `vr` null or valid for `n_value_references` reads.
    #[inline(always)]
    unsafe fn references<'a, M: Model>(&self, handle: &Handle<M, impl Sized>, vr: *const u32) -> Result<&'a [u32], Status> {
        self.check(handle)?;
        slice(&handle.core, self.function, "valueReferences", self.count_name, vr, self.n_value_references)
    }

    #[inline(always)]
    fn check<M: Model>(&self, handle: &Handle<M, impl Sized>) -> Result<(), Status> {
        let core = &handle.core;
        check_length(core, self.function, self.count_name, self.n_value_references)?;
        if self.n_values != self.n_value_references {
            return Err(refuse_n_values(core, self.function, self.count_name, self.n_values, self.n_value_references));
        }
        Ok(())
    }
}

// Takes the call's fields, not the call: a reference would make the caller build it in memory.
#[cold]
#[inline(never)]
fn refuse_n_values<M: Model>(core: &Core<M>, function: &str, count_name: &str, n_values: usize, n_value_references: usize) -> Status {
    core.refuse(function, &format!(
        "nValues = {n_values} but {count_name} = {n_value_references}: every variable of {} is a scalar",
        M::INFO.model_identifier
    ))
}

/// Whether the C array of `vrs.len()` elements at `values` shares memory with `vrs`.
#[inline(always)]
fn overlaps<T>(vrs: &[u32], values: *const T) -> bool {
    let references = vrs.as_ptr_range();
    let start = values as usize;
    let end = start.wrapping_add(vrs.len() * std::mem::size_of::<T>());
    start < references.end as usize && (references.start as usize) < end
}

/// `body` on the instance and the value references of `call`, once the call may run and the
/// lengths are checked.
///
/// # Safety
/// `vr` null or valid for `call.n_value_references` reads.
#[inline(always)]
unsafe fn with_references<M: Model, X>(
    instance: *mut c_void,
    call: &Call,
    vr: *const u32,
    body: impl FnOnce(&mut Handle<M, X>, &[u32]) -> Status,
) -> Status {
    guarded::<M, X>(instance, call.function, call.allowed, |handle| match call.references(handle, vr) {
        Ok(vrs) => body(handle, vrs),
        Err(status) => status,
    })
}

/// # Safety
/// `vr` and `value` null or valid for the lengths in `call`.
#[inline(always)]
pub unsafe fn get_values<M: Model, X, T: Copy>(
    instance: *mut c_void,
    call: &Call,
    vr: *const u32,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Status {
    with_references::<M, X>(instance, call, vr, |handle, vrs| {
        // The values are written straight into the caller's array, while the references are
        // still being read: one array passed as both is read out first, as before.
        if overlaps(vrs, value) {
            return get_over_references(&mut handle.core, call.function, call.count_name, call.var_type, (vrs.as_ptr(), vrs.len()), value, convert);
        }
        let core = &mut handle.core;
        let out = match slice_mut(core, call.function, "values", call.count_name, value, vrs.len()) {
            Ok(out) => out,
            Err(status) => return status,
        };
        core.get(call.function, call.var_type, vrs, out, convert)
    })
}

/// fmiGet into a C array that overlaps the references (rare: out of line): they are copied out
/// first, as the values written would overwrite them. Takes the call's fields, not the call: a
/// reference would make the caller build the call in memory on every get.
///
/// The references come as a pointer and a length, as no reference to them may live on while
/// `value` is written.
///
/// # Safety
/// `references` valid for reads; `value` null or valid for as many writes.
#[cold]
#[inline(never)]
unsafe fn get_over_references<M: Model, T>(
    core: &mut Core<M>,
    function: &str,
    count_name: &str,
    var_type: VarType,
    references: (*const u32, usize),
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Status {
    let vrs = std::slice::from_raw_parts(references.0, references.1).to_vec();
    let out = match slice_mut(core, function, "values", count_name, value, vrs.len()) {
        Ok(out) => out,
        Err(status) => return status,
    };
    core.get(function, var_type, &vrs, out, convert)
}

/// # Safety
/// `vr` and `value` null or valid for the lengths in `call`.
#[inline(always)]
pub unsafe fn set_values<M: Model, X, T: Copy>(
    instance: *mut c_void,
    call: &Call,
    vr: *const u32,
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> Status {
    with_references::<M, X>(instance, call, vr, |handle, vrs| {
        let core = &mut handle.core;
        let input = match slice(core, call.function, "values", call.count_name, value, vrs.len()) {
            Ok(input) => input,
            Err(status) => return status,
        };
        core.set(call.function, call.var_type, vrs, input, convert)
    })
}

/// A type of which the model has no variables: any value reference is invalid.
pub fn no_variables_of_type<M: Model, X>(instance: *mut c_void, function: &str, allowed: Phases, n_value_references: usize) -> Status {
    guarded::<M, X>(instance, function, allowed, |handle| {
        if n_value_references == 0 {
            Status::Ok
        } else {
            handle.core.refuse(function, &format!("{} has no variables of this type", M::INFO.model_identifier))
        }
    })
}

/// A function the FMU does not provide (its capability flag is false, or it belongs to an
/// interface type or feature the FMU does not declare): an error with the reason.
pub fn unsupported<M: Model, X>(instance: *mut c_void, function: &str, allowed: Phases, why: &str) -> Status {
    guarded::<M, X>(instance, function, allowed, |handle| handle.core.refuse(function, &format!("not supported: {why}")))
}
