//! The FMI 2.0 Co-Simulation state machine (FMI 2.0.4, section 4.2.4): which function may be
//! called in which state, over the core's phases. StepFailed is never entered (a failed step
//! goes to Error, see `Core::do_step`) and Event Mode does not exist in FMI 2.0.

use crate::instance::phase::{Phase, Phases};
use Phase::*;

pub const fn name(phase: Phase) -> &'static str {
    match phase {
        Instantiated => "Instantiated",
        Initialization => "InitializationMode",
        Event => "EventMode",
        Stepping => "StepComplete",
        Terminated => "Terminated",
        Error => "Error",
    }
}

pub const ANY: Phases = Phases::ANY;
pub const SET_DEBUG_LOGGING: Phases = ANY;
pub const SETUP_EXPERIMENT: Phases = Phases::of(&[Instantiated]);
pub const ENTER_INITIALIZATION_MODE: Phases = Phases::of(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: Phases = Phases::of(&[Initialization]);
pub const TERMINATE: Phases = Phases::of(&[Stepping]);
pub const RESET: Phases = ANY;
pub const GET: Phases = Phases::of(&[Initialization, Stepping, Terminated, Error]);
pub const SET: Phases = Phases::of(&[Instantiated, Initialization, Stepping]);
pub const FMU_STATE: Phases = ANY;
pub const DIRECTIONAL_DERIVATIVE: Phases = Phases::of(&[Initialization, Stepping, Terminated, Error]);
pub const SET_INPUT_DERIVATIVES: Phases = Phases::of(&[Instantiated, Initialization, Stepping]);
pub const GET_OUTPUT_DERIVATIVES: Phases = Phases::of(&[Stepping, Terminated, Error]);
pub const DO_STEP: Phases = Phases::of(&[Stepping]);
/// fmi2CancelStep is only legal while an asynchronous step is pending; we never have one.
pub const CANCEL_STEP: Phases = Phases::NONE;
pub const GET_STATUS: Phases = Phases::of(&[Stepping, Terminated]);
