//! FMU state: snapshots of an instance (fmi2GetFMUstate / fmi3GetFMUState and their Set
//! counterparts) and their serialized form, the same for both FMI versions. The serialized form
//! is versioned and self-checking:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `b"FRFMUST\0"` |
//! | 4 | format version, little endian (this build writes and reads [`FORMAT_VERSION`]) |
//! | 2 + n | model identifier (length, UTF-8) |
//! | 2 + n | GUID (FMI 2.0) or instantiationToken (FMI 3.0) of the description (length, UTF-8) |
//! | 8 | body length |
//! | body | the [`Snapshot`], serde + postcard |
//! | 8 | FNV-1a 64 checksum of everything before it |

use serde::{Deserialize, Serialize};

use super::phase::Phase;
use crate::model::Model;

const MAGIC: &[u8; 8] = b"FRFMUST\0";
/// 3: the version-neutral phase (with FMI 3.0 Event Mode) replaces the FMI 2.0 state.
pub const FORMAT_VERSION: u32 = 3;

/// Everything that determines an instance's future.
#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<S> {
    pub phase: Phase,
    pub values: Vec<f64>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub time: f64,
    /// Warning topics already logged (bit set).
    pub warned: u32,
    pub model: Option<S>,
}

/// What an `fmi2FMUstate` / `fmi3FMUState` points to.
pub struct FmuState<M: Model> {
    magic: u64,
    /// The description's identity written into the serialized form and required when reading it.
    token: &'static str,
    pub snapshot: Snapshot<M::State>,
    /// The serialized form, made by fmiSerializedFMUStateSize and reused by fmiSerializeFMUState.
    pub serialized: Option<Vec<u8>>,
}

impl<M: Model> FmuState<M> {
    const MAGIC: u64 = fnv1a64(M::INFO.model_identifier.as_bytes()) ^ 0x5354_4154_4553_5441;

    pub fn new(snapshot: Snapshot<M::State>, token: &'static str) -> Self {
        FmuState { magic: Self::MAGIC, token, snapshot, serialized: None }
    }

    /// The state behind a pointer, if it is a live FMU state of this model.
    ///
    /// # Safety
    /// `pointer` must be null or a pointer made by [`FmuState::into_raw`] and not yet freed.
    pub unsafe fn from_raw<'a>(pointer: *mut std::ffi::c_void) -> Option<&'a mut Self> {
        if pointer.is_null() {
            return None;
        }
        let state = &mut *(pointer as *mut Self);
        (state.magic == Self::MAGIC).then_some(state)
    }

    pub fn into_raw(self) -> *mut std::ffi::c_void {
        Box::into_raw(Box::new(self)) as *mut std::ffi::c_void
    }

    /// # Safety
    /// As for [`from_raw`](Self::from_raw); the pointer is invalid afterwards.
    pub unsafe fn free_raw(pointer: *mut std::ffi::c_void) {
        if let Some(state) = Self::from_raw(pointer) {
            state.magic = 0;
            drop(Box::from_raw(pointer as *mut Self));
        }
    }

    pub fn serialized(&mut self) -> Result<&[u8], String> {
        if self.serialized.is_none() {
            self.serialized = Some(serialize(M::INFO.model_identifier, self.token, &self.snapshot)?);
        }
        Ok(self.serialized.as_deref().unwrap_or_default())
    }
}

pub const fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < bytes.len() {
        hash = (hash ^ bytes[i] as u64).wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    hash
}

fn push_text(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(&(text.len() as u16).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
}

fn serialize<S: Serialize>(model_identifier: &str, token: &str, snapshot: &Snapshot<S>) -> Result<Vec<u8>, String> {
    let body = postcard::to_allocvec(snapshot).map_err(|e| format!("cannot encode the state: {e}"))?;
    let mut out = Vec::with_capacity(body.len() + 128);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    push_text(&mut out, model_identifier);
    push_text(&mut out, token);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    let checksum = fnv1a64(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    Ok(out)
}

/// Reads bytes from the front of a slice, with the field's name in the error.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&end| end <= self.bytes.len());
        match end {
            Some(end) => {
                let slice = &self.bytes[self.at..end];
                self.at = end;
                Ok(slice)
            }
            None => Err(format!("truncated: {} bytes end inside the {what}", self.bytes.len())),
        }
    }
    fn text(&mut self, what: &str) -> Result<&'a str, String> {
        let len = u16::from_le_bytes(self.take(2, what)?.try_into().unwrap_or_default()) as usize;
        std::str::from_utf8(self.take(len, what)?).map_err(|_| format!("the {what} is not UTF-8"))
    }
}

/// Parses and checks a serialized state; every failure says what is wrong with the bytes.
/// `token`: the GUID or instantiationToken the state must have been made with.
pub fn deserialize<M: Model>(bytes: &[u8], token: &str) -> Result<Snapshot<M::State>, String> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(8, "magic number")? != MAGIC {
        return Err("not a serialized FMU state of this project (bad magic number)".into());
    }
    let version = u32::from_le_bytes(r.take(4, "format version")?.try_into().unwrap_or_default());
    if version != FORMAT_VERSION {
        return Err(format!("format version {version}; this FMU reads version {FORMAT_VERSION} only"));
    }
    let identifier = r.text("model identifier")?;
    if identifier != M::INFO.model_identifier {
        return Err(format!("the state belongs to {identifier}, not {}", M::INFO.model_identifier));
    }
    let guid = r.text("GUID")?;
    if guid != token {
        return Err(format!("the state was made by a build with GUID {guid}, not {token}"));
    }
    let body_len = u64::from_le_bytes(r.take(8, "body length")?.try_into().unwrap_or_default());
    let body = r.take(usize::try_from(body_len).unwrap_or(usize::MAX), "body")?;
    let checked = r.at;
    let checksum = u64::from_le_bytes(r.take(8, "checksum")?.try_into().unwrap_or_default());
    if r.at != bytes.len() {
        return Err(format!("{} bytes given, the state ends after {}", bytes.len(), r.at));
    }
    if checksum != fnv1a64(&bytes[..checked]) {
        return Err("checksum mismatch: the bytes were altered".into());
    }
    match postcard::take_from_bytes(body) {
        Ok((snapshot, [])) => Ok(snapshot),
        Ok((_, rest)) => Err(format!("the state body has {} bytes left over", rest.len())),
        Err(e) => Err(format!("cannot decode the state body: {e}")),
    }
}
