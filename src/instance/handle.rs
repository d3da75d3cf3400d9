//! The C side of an instance, shared by both FMI versions: the boxed [`Core`] behind the
//! `fmi2Component` / `fmi3Instance` pointer, the check that a pointer is a live instance of
//! this model, the state check, `catch_unwind` so that no panic crosses the C boundary, and
//! C arrays turned into slices.

use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::core::Core;
use super::phase::Phases;
use super::snapshot::fnv1a64;
use super::status::Status;
use crate::model::Model;

/// What an instance pointer points to: the core and what one FMI version adds (`X`).
pub struct Handle<M: Model, X> {
    /// Identifies a live instance of this model; cleared when freed.
    magic: u64,
    pub core: Core<M>,
    pub ext: X,
}

impl<M: Model, X> Handle<M, X> {
    /// Distinguishes instances of this model from anything else a master passes us.
    const MAGIC: u64 = fnv1a64(M::INFO.model_identifier.as_bytes());

    pub fn into_raw(core: Core<M>, ext: X) -> *mut c_void {
        Box::into_raw(Box::new(Handle { magic: Self::MAGIC, core, ext })) as *mut c_void
    }

    /// The instance behind a pointer, if it is a live instance of this model.
    ///
    /// # Safety
    /// `pointer` must be null or a pointer returned by [`Handle::into_raw`] and not yet freed.
    #[inline(always)]
    pub unsafe fn from_raw<'a>(pointer: *mut c_void) -> Option<&'a mut Self> {
        if pointer.is_null() {
            return None;
        }
        let handle = &mut *(pointer as *mut Self);
        (handle.magic == Self::MAGIC).then_some(handle)
    }

    /// fmiFreeInstance: a pointer that is not a live instance is ignored.
    ///
    /// # Safety
    /// As for [`from_raw`](Self::from_raw); the pointer is invalid afterwards.
    pub unsafe fn free_raw(pointer: *mut c_void) {
        let Some(handle) = Self::from_raw(pointer) else { return };
        handle.magic = 0;
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(pointer as *mut Self))));
    }
}

/// Runs `body` on the instance if the call is legal in its phase; a panic becomes an error
/// and puts the instance in the Error state, with a message. A pointer that is not a live
/// instance gets an error (there is no logger to tell). Always inlined, so that each exported
/// function is one frame around its body.
#[inline(always)]
pub fn guarded<M: Model, X>(
    pointer: *mut c_void,
    function: &str,
    allowed: Phases,
    body: impl FnOnce(&mut Handle<M, X>) -> Status,
) -> Status {
    let Some(handle) = (unsafe { Handle::<M, X>::from_raw(pointer) }) else {
        return Status::Error;
    };
    if !allowed.contains(handle.core.phase()) {
        return handle.core.refuse_illegal_call(function);
    }
    let raw: *mut Handle<M, X> = handle;
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *raw }))) {
        Ok(status) => status,
        Err(_) => unsafe { &mut *raw }.core.fail_internally(function),
    }
}

/// Largest number of value references we accept: more than the model's variables many times
/// over is a caller bug.
const MAX_REFERENCES: usize = 1 << 20;

/// Refuses an implausible array length before any slice is made from it.
#[inline]
pub fn check_length(core: &Core<impl Model>, function: &str, name: &str, len: usize) -> Result<(), Status> {
    if len > MAX_REFERENCES {
        return Err(refuse_length(core, function, name, len));
    }
    Ok(())
}

// The refusals below are out of line and cold, so that the checks inline into every get, set
// and step on the path a valid call takes.
#[cold]
#[inline(never)]
fn refuse_length(core: &Core<impl Model>, function: &str, name: &str, len: usize) -> Status {
    core.refuse(function, &format!("{name} = {len} is implausibly large"))
}

#[cold]
#[inline(never)]
fn refuse_null(core: &Core<impl Model>, function: &str, what: &str, len_name: &str, len: usize) -> Status {
    core.refuse(function, &format!("{what} is NULL but {len_name} = {len}"))
}

/// A slice from a C array of `len` elements (`len_name` in the C signature); NULL is accepted
/// only for an empty array.
///
/// # Safety
/// `pointer` null or valid for `len` reads.
#[inline]
pub unsafe fn slice<'a, T>(core: &Core<impl Model>, function: &str, what: &str, len_name: &str, pointer: *const T, len: usize) -> Result<&'a [T], Status> {
    if len == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(refuse_null(core, function, what, len_name, len));
    }
    Ok(std::slice::from_raw_parts(pointer, len))
}

/// # Safety
/// `pointer` null or valid for `len` writes.
#[inline]
pub unsafe fn slice_mut<'a, T>(core: &Core<impl Model>, function: &str, what: &str, len_name: &str, pointer: *mut T, len: usize) -> Result<&'a mut [T], Status> {
    if len == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(refuse_null(core, function, what, len_name, len));
    }
    Ok(std::slice::from_raw_parts_mut(pointer, len))
}

/// fmiSetDebugLogging from its C arguments: `n` category names (`count_name` in the signature).
///
/// # Safety
/// `categories` null or valid for `n` reads of C strings or nulls.
pub unsafe fn set_debug_logging(core: &mut Core<impl Model>, function: &str, count_name: &str, on: bool, n: usize, categories: *const *const c_char) -> Status {
    let pointers = match slice(core, function, "categories", count_name, categories, n) {
        Ok(p) => p,
        Err(status) => return status,
    };
    let mut names = Vec::with_capacity(n);
    for &p in pointers {
        if p.is_null() {
            return core.refuse(function, "a category name is NULL");
        }
        names.push(CStr::from_ptr(p).to_string_lossy().into_owned());
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    core.set_debug_logging(function, on, &names)
}

/// Whether `given`, the GUID (FMI 2.0) or instantiation token (FMI 3.0) an importer passed to
/// `function` under the name `argument`, is this binary's; if not, the error says that the
/// description and the binary are from different builds.
///
/// # Safety
/// `given` null or a valid C string.
pub unsafe fn token_matches<M: Model>(logger: &super::logger::Logger, function: &str, argument: &str, given: *const c_char, expected: &str) -> bool {
    let given = if given.is_null() { None } else { CStr::from_ptr(given).to_str().ok() };
    if given == Some(expected) {
        return true;
    }
    logger.error(&format!(
        "{function}: {argument} {} does not match {expected} of this binary ({}): modelDescription.xml and binary are from different builds",
        given.unwrap_or("(NULL or not UTF-8)"),
        M::INFO.model_identifier
    ));
    false
}
