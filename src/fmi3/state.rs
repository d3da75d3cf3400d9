//! The FMI 3.0 Co-Simulation state machine (sections 2.3 and 4.2.1): which function may be
//! called in which state, over the core's phases. The FMU has no structural parameters, clocks
//! or intermediate updates, so Configuration, Reconfiguration, Clock Activation and
//! Intermediate Update Mode are never entered.

use crate::instance::phase::{Phase, Phases};
use Phase::*;

pub const fn name(phase: Phase) -> &'static str {
    match phase {
        Instantiated => "Instantiated",
        Initialization => "InitializationMode",
        Event => "EventMode",
        Stepping => "StepMode",
        Terminated => "Terminated",
        Error => "Error",
    }
}

pub const ANY: Phases = Phases::ANY;
pub const ENTER_INITIALIZATION_MODE: Phases = Phases::of(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: Phases = Phases::of(&[Initialization]);
/// Only with eventModeUsed = true (checked by the function).
pub const ENTER_EVENT_MODE: Phases = Phases::of(&[Stepping]);
pub const ENTER_STEP_MODE: Phases = Phases::of(&[Event]);
pub const UPDATE_DISCRETE_STATES: Phases = Phases::of(&[Event]);
pub const TERMINATE: Phases = Phases::of(&[Event, Stepping]);
/// Get returns start values in Instantiated and stays available for diagnostics after an error.
pub const GET: Phases = Phases::of(&[Instantiated, Initialization, Event, Stepping, Terminated, Error]);
pub const SET: Phases = Phases::of(&[Instantiated, Initialization, Event, Stepping]);
pub const DO_STEP: Phases = Phases::of(&[Stepping]);
