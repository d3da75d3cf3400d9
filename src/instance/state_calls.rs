//! The six FMU-state functions over C pointers, the same in FMI 2.0 (section 2.1.8) and
//! FMI 3.0 (section 2.2.6.4) but for their names.

use std::ffi::c_void;

use super::handle::{guarded, slice, slice_mut};
use super::phase::Phases;
use super::snapshot::{self, FmuState};
use super::status::Status;
use crate::model::Model;

/// One version's names of the functions and of the state argument, and the identity its
/// serialized states carry.
pub struct StateCalls {
    pub get: &'static str,
    pub set: &'static str,
    pub free: &'static str,
    pub size: &'static str,
    pub serialize: &'static str,
    pub deserialize: &'static str,
    /// "FMUstate" (FMI 2.0) or "FMUState" (FMI 3.0).
    pub argument: &'static str,
    pub allowed: Phases,
}

type Raw = *mut c_void;

/// Stores `snapshot` in `*slot`: a non-NULL `*slot` is an earlier state of ours to overwrite
/// (FMI 2.0 2.1.8, FMI 3.0 2.2.6.4), NULL gets a new one.
///
/// # Safety
/// `slot` valid for reading and writing one pointer.
unsafe fn store<M: Model>(slot: *mut Raw, snapshot: snapshot::Snapshot<M::State>, token: &'static str) -> Result<(), ()> {
    match FmuState::<M>::from_raw(*slot) {
        Some(existing) => {
            existing.snapshot = snapshot;
            existing.serialized = None;
        }
        None if (*slot).is_null() => *slot = FmuState::<M>::new(snapshot, token).into_raw(),
        None => return Err(()),
    }
    Ok(())
}

impl StateCalls {
    /// # Safety
    /// `state` null or valid for reading and writing one pointer.
    pub unsafe fn get<M: Model, X>(&self, instance: Raw, token: &'static str, state: *mut Raw) -> Status {
        guarded::<M, X>(instance, self.get, self.allowed, |handle| {
            if state.is_null() {
                return handle.core.refuse(self.get, &format!("{} is NULL", self.argument));
            }
            match store::<M>(state, handle.core.snapshot(), token) {
                Ok(()) => Status::Ok,
                Err(()) => handle.core.refuse(self.get, &format!("*{} is neither NULL nor a state of this FMU", self.argument)),
            }
        })
    }

    /// # Safety
    /// `state` null or from this FMU's get or deserialize.
    pub unsafe fn set<M: Model, X>(&self, instance: Raw, state: Raw) -> Status {
        guarded::<M, X>(instance, self.set, self.allowed, |handle| {
            let Some(saved) = FmuState::<M>::from_raw(state) else {
                return handle.core.refuse(self.set, &format!("{} is NULL or not a state of this FMU", self.argument));
            };
            match handle.core.restore(&saved.snapshot) {
                Ok(()) => Status::Ok,
                Err(message) => handle.core.refuse(self.set, &format!("{message}; the instance is unchanged")),
            }
        })
    }

    /// # Safety
    /// `state` null or valid for reading and writing one pointer.
    pub unsafe fn free<M: Model, X>(&self, instance: Raw, state: *mut Raw) -> Status {
        guarded::<M, X>(instance, self.free, self.allowed, |handle| {
            if state.is_null() {
                return handle.core.refuse(self.free, &format!("{} is NULL", self.argument));
            }
            if (*state).is_null() {
                return Status::Ok;
            }
            if FmuState::<M>::from_raw(*state).is_none() {
                return handle.core.refuse(self.free, &format!("*{} is not a state of this FMU", self.argument));
            }
            FmuState::<M>::free_raw(*state);
            *state = std::ptr::null_mut();
            Status::Ok
        })
    }

    /// # Safety
    /// `state` as for `set`; `size` null or valid for one write.
    pub unsafe fn size<M: Model, X>(&self, instance: Raw, state: Raw, size: *mut usize) -> Status {
        guarded::<M, X>(instance, self.size, self.allowed, |handle| {
            let Some(saved) = FmuState::<M>::from_raw(state) else {
                return handle.core.refuse(self.size, &format!("{} is NULL or not a state of this FMU", self.argument));
            };
            if size.is_null() {
                return handle.core.refuse(self.size, "size is NULL");
            }
            match saved.serialized() {
                Ok(bytes) => {
                    *size = bytes.len();
                    Status::Ok
                }
                Err(message) => handle.core.refuse(self.size, &message),
            }
        })
    }

    /// # Safety
    /// `bytes` null or valid for `size` writes.
    pub unsafe fn serialize<M: Model, X>(&self, instance: Raw, state: Raw, bytes: *mut u8, size: usize) -> Status {
        guarded::<M, X>(instance, self.serialize, self.allowed, |handle| {
            let core = &handle.core;
            let Some(saved) = FmuState::<M>::from_raw(state) else {
                return core.refuse(self.serialize, &format!("{} is NULL or not a state of this FMU", self.argument));
            };
            let serialized = match saved.serialized() {
                Ok(b) => b,
                Err(message) => return core.refuse(self.serialize, &message),
            };
            if size != serialized.len() {
                let why = format!("size = {size}, but the state takes {} bytes ({})", serialized.len(), self.size);
                return core.refuse(self.serialize, &why);
            }
            match slice_mut(core, self.serialize, "serializedState", "size", bytes, size) {
                Ok(out) => {
                    out.copy_from_slice(serialized);
                    Status::Ok
                }
                Err(status) => status,
            }
        })
    }

    /// # Safety
    /// `bytes` null or valid for `size` reads; `state` null or valid for reading and writing one pointer.
    pub unsafe fn deserialize<M: Model, X>(&self, instance: Raw, token: &'static str, bytes: *const u8, size: usize, state: *mut Raw) -> Status {
        guarded::<M, X>(instance, self.deserialize, self.allowed, |handle| {
            let core = &handle.core;
            if state.is_null() {
                return core.refuse(self.deserialize, &format!("{} is NULL", self.argument));
            }
            let input = match slice(core, self.deserialize, "serializedState", "size", bytes, size) {
                Ok(input) => input,
                Err(status) => return status,
            };
            let snapshot = match snapshot::deserialize::<M>(input, token) {
                Ok(snapshot) => snapshot,
                Err(message) => return core.refuse(self.deserialize, &format!("invalid state: {message}")),
            };
            match store::<M>(state, snapshot, token) {
                Ok(()) => Status::Ok,
                Err(()) => core.refuse(self.deserialize, &format!("*{} is neither NULL nor a state of this FMU", self.argument)),
            }
        })
    }
}
