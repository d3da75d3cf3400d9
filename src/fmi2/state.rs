//! The FMI 2.0 state machines of Co-Simulation (FMI 2.0.4, section 4.2.4) and Model Exchange
//! (section 3.2.3): which function may be called in which state, over the core's phases. One
//! set of phases per function serves both, as a Co-Simulation instance never enters Event or
//! Continuous-Time Mode and a Model Exchange one never StepComplete (the ME functions also
//! refuse Co-Simulation instances). StepFailed is never entered (a failed step goes to Error,
//! see `Core::do_step`).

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
        ContinuousTime => "ContinuousTimeMode",
    }
}

pub const ANY: Phases = Phases::ANY;
pub const SET_DEBUG_LOGGING: Phases = ANY;
pub const SETUP_EXPERIMENT: Phases = Phases::of(&[Instantiated]);
pub const ENTER_INITIALIZATION_MODE: Phases = Phases::of(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: Phases = Phases::of(&[Initialization]);
pub const TERMINATE: Phases = Phases::of(&[Stepping, Event, ContinuousTime]);
pub const RESET: Phases = ANY;
pub const GET: Phases = Phases::of(&[Initialization, Stepping, Event, ContinuousTime, Terminated, Error]);
/// fmi2SetReal of inputs also in Continuous-Time Mode (section 3.2.3); the core allows
/// inputs and tunable parameters after initialisation.
pub const SET: Phases = Phases::of(&[Instantiated, Initialization, Stepping, Event, ContinuousTime]);
pub const FMU_STATE: Phases = ANY;
pub const DIRECTIONAL_DERIVATIVE: Phases = Phases::of(&[Initialization, Stepping, Event, ContinuousTime, Terminated, Error]);
pub const SET_INPUT_DERIVATIVES: Phases = Phases::of(&[Instantiated, Initialization, Stepping]);
pub const GET_OUTPUT_DERIVATIVES: Phases = Phases::of(&[Stepping, Terminated, Error]);
pub const DO_STEP: Phases = Phases::of(&[Stepping]);
/// fmi2CancelStep is only legal while an asynchronous step is pending; we never have one.
pub const CANCEL_STEP: Phases = Phases::NONE;
pub const GET_STATUS: Phases = Phases::of(&[Stepping, Terminated]);

// Model Exchange (section 3.2.3).
pub const ENTER_EVENT_MODE: Phases = Phases::of(&[Event, ContinuousTime]);
pub const NEW_DISCRETE_STATES: Phases = Phases::of(&[Event]);
pub const ENTER_CONTINUOUS_TIME_MODE: Phases = Phases::of(&[Event]);
pub const COMPLETED_INTEGRATOR_STEP: Phases = Phases::of(&[ContinuousTime]);
pub const SET_TIME: Phases = Phases::of(&[Event, ContinuousTime]);
pub const SET_CONTINUOUS_STATES: Phases = Phases::of(&[ContinuousTime]);
pub const GET_DERIVATIVES: Phases = Phases::of(&[Event, ContinuousTime, Terminated, Error]);
pub const GET_EVENT_INDICATORS: Phases = Phases::of(&[Initialization, Event, ContinuousTime, Terminated, Error]);
pub const GET_CONTINUOUS_STATES: Phases = GET_EVENT_INDICATORS;
pub const GET_NOMINALS: Phases = Phases::of(&[Instantiated, Event, ContinuousTime, Terminated, Error]);
