//! fmiGet / fmiSet over C arrays, for every variable type both versions serve from the f64
//! values array (Real/Float64 and Integer/Int32).

use std::ffi::c_void;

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
    #[inline]
    unsafe fn references<'a, M: Model>(&self, handle: &Handle<M, impl Sized>, vr: *const u32) -> Result<&'a [u32], Status> {
        self.check(handle)?;
        slice(&handle.core, self.function, "valueReferences", self.count_name, vr, self.n_value_references)
    }

    #[inline]
    fn check<M: Model>(&self, handle: &Handle<M, impl Sized>) -> Result<(), Status> {
        let core = &handle.core;
        check_length(core, self.function, self.count_name, self.n_value_references)?;
        if self.n_values != self.n_value_references {
            return Err(self.refuse_n_values(core));
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn refuse_n_values<M: Model>(&self, core: &super::core::Core<M>) -> Status {
        core.refuse(self.function, &format!(
            "nValues = {} but {} = {}: every variable of {} is a scalar",
            self.n_values, self.count_name, self.n_value_references, M::INFO.model_identifier
        ))
    }
}

/// Runs `body` on a scratch buffer of `n` values; small batches (the usual case) avoid the heap.
fn with_buffer(n: usize, body: impl FnOnce(&mut [f64]) -> Status) -> Status {
    let mut stack = [0.0f64; 32];
    if n <= stack.len() {
        body(&mut stack[..n])
    } else {
        body(&mut vec![0.0; n])
    }
}

/// # Safety
/// `vr` and `value` null or valid for the lengths in `call`.
pub unsafe fn get_values<M: Model, X, T: Copy>(
    instance: *mut c_void,
    call: &Call,
    vr: *const u32,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Status {
    guarded::<M, X>(instance, call.function, call.allowed, |handle| {
        let vrs = match call.references(handle, vr) {
            Ok(vrs) => vrs,
            Err(status) => return status,
        };
        let core = &mut handle.core;
        let n = vrs.len();
        let out = match slice_mut(core, call.function, "values", call.count_name, value, n) {
            Ok(out) => out,
            Err(status) => return status,
        };
        with_buffer(n, |buffer| {
            let status = core.get(call.function, call.var_type, vrs, buffer);
            if status == Status::Ok {
                for (o, &b) in out.iter_mut().zip(buffer.iter()) {
                    *o = convert(b);
                }
            }
            status
        })
    })
}

/// # Safety
/// `vr` and `value` null or valid for the lengths in `call`.
pub unsafe fn set_values<M: Model, X, T: Copy>(
    instance: *mut c_void,
    call: &Call,
    vr: *const u32,
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> Status {
    guarded::<M, X>(instance, call.function, call.allowed, |handle| {
        let vrs = match call.references(handle, vr) {
            Ok(vrs) => vrs,
            Err(status) => return status,
        };
        let core = &mut handle.core;
        let n = vrs.len();
        let input = match slice(core, call.function, "values", call.count_name, value, n) {
            Ok(input) => input,
            Err(status) => return status,
        };
        with_buffer(n, |buffer| {
            for (b, &x) in buffer.iter_mut().zip(input) {
                *b = convert(x);
            }
            core.set(call.function, call.var_type, vrs, buffer)
        })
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
