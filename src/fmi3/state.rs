//! The FMI 3.0 state machines of Co-Simulation (sections 2.3 and 4.2.1) and Model Exchange
//! (section 3.2): which function may be called in which state, over the core's phases. One set
//! of phases per function serves both: Step Mode is only entered by Co-Simulation instances,
//! Continuous-Time Mode only by Model Exchange ones (the ME functions also refuse Co-Simulation
//! instances). The FMU has no structural parameters, clocks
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
        ContinuousTime => "ContinuousTimeMode",
    }
}

pub const ANY: Phases = Phases::ANY;
pub const ENTER_INITIALIZATION_MODE: Phases = Phases::of(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: Phases = Phases::of(&[Initialization]);
/// From Step Mode only with eventModeUsed = true (checked by the function).
pub const ENTER_EVENT_MODE: Phases = Phases::of(&[Stepping, ContinuousTime]);
pub const ENTER_STEP_MODE: Phases = Phases::of(&[Event]);
pub const UPDATE_DISCRETE_STATES: Phases = Phases::of(&[Event]);
pub const TERMINATE: Phases = Phases::of(&[Event, Stepping, ContinuousTime]);
/// Get returns start values in Instantiated and stays available for diagnostics after an error.
pub const GET: Phases = Phases::of(&[Instantiated, Initialization, Event, Stepping, ContinuousTime, Terminated, Error]);
pub const SET: Phases = Phases::of(&[Instantiated, Initialization, Event, Stepping, ContinuousTime]);
pub const DO_STEP: Phases = Phases::of(&[Stepping]);

// Model Exchange (section 3.2).
pub const ENTER_CONTINUOUS_TIME_MODE: Phases = Phases::of(&[Event]);
pub const COMPLETED_INTEGRATOR_STEP: Phases = Phases::of(&[ContinuousTime]);
pub const SET_TIME: Phases = Phases::of(&[Event, ContinuousTime]);
pub const SET_CONTINUOUS_STATES: Phases = Phases::of(&[ContinuousTime]);
/// fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators, fmi3GetContinuousStates and
/// fmi3GetNominalsOfContinuousStates.
pub const EVALUATE: Phases = Phases::of(&[Initialization, Event, ContinuousTime, Terminated, Error]);
pub const DIRECTIONAL_DERIVATIVE: Phases = Phases::of(&[Initialization, Event, ContinuousTime, Terminated]);
