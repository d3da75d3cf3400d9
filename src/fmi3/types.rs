//! The C types of the FMI 3.0 API (fmi3PlatformTypes.h, fmi3FunctionTypes.h), declared once.

use std::ffi::{c_char, c_void};

use crate::instance::status::Status;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3InstanceEnvironment = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
pub type Fmi3Float64 = f64;
pub type Fmi3Int32 = i32;
/// C `bool`.
pub type Fmi3Boolean = bool;
pub type Fmi3String = *const c_char;
pub type Fmi3Byte = u8;

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fmi3Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

impl From<Status> for Fmi3Status {
    fn from(status: Status) -> Self {
        match status {
            Status::Ok => Fmi3Status::Ok,
            Status::Warning => Fmi3Status::Warning,
            Status::Discard => Fmi3Status::Discard,
            Status::Error => Fmi3Status::Error,
        }
    }
}

/// fmi3DependencyKind: every dependency of ours is `fmi3Dependent` (the default of
/// dependenciesKind, section 2.4.8).
pub const FMI3_DEPENDENT: i32 = 5;

/// The non-variadic logger of FMI 3.0.
pub type Fmi3LogMessageFunction = unsafe extern "C" fn(Fmi3InstanceEnvironment, Fmi3Status, Fmi3String, Fmi3String);
pub type Fmi3LogMessageCallback = Option<Fmi3LogMessageFunction>;

/// Never called: providesIntermediateUpdate = false.
pub type Fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(Fmi3InstanceEnvironment, f64, bool, bool, bool, bool, *mut bool, *mut f64),
>;
/// Scheduled Execution callbacks: never called (the FMU is Co-Simulation only).
pub type Fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(Fmi3InstanceEnvironment)>;
pub type Fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
