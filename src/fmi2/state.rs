//! The FMI 2.0 Co-Simulation state machine (FMI 2.0.4, section 4.2.4): which
//! function may be called in which state.

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
}

impl State {
    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepFailed => "StepFailed",
            State::Terminated => "Terminated",
            State::Error => "Error",
        }
    }
    pub const fn is_in(self, mask: u32) -> bool {
        (self as u32) & mask != 0
    }
}

const INSTANTIATED: u32 = State::Instantiated as u32;
const INIT: u32 = State::InitializationMode as u32;
const COMPLETE: u32 = State::StepComplete as u32;
const FAILED: u32 = State::StepFailed as u32;
const TERMINATED: u32 = State::Terminated as u32;
const ERROR: u32 = State::Error as u32;

pub const ANY: u32 = INSTANTIATED | INIT | COMPLETE | FAILED | TERMINATED | ERROR;
pub const SET_DEBUG_LOGGING: u32 = ANY;
pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
pub const ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
pub const EXIT_INITIALIZATION_MODE: u32 = INIT;
pub const TERMINATE: u32 = COMPLETE | FAILED;
pub const RESET: u32 = ANY;
pub const GET: u32 = INIT | COMPLETE | FAILED | TERMINATED | ERROR;
pub const SET: u32 = INSTANTIATED | INIT | COMPLETE;
pub const FMU_STATE: u32 = ANY;
pub const DIRECTIONAL_DERIVATIVE: u32 = INIT | COMPLETE | FAILED | TERMINATED | ERROR;
pub const SET_INPUT_DERIVATIVES: u32 = INSTANTIATED | INIT | COMPLETE;
pub const GET_OUTPUT_DERIVATIVES: u32 = COMPLETE | FAILED | TERMINATED | ERROR;
pub const DO_STEP: u32 = COMPLETE;
/// fmi2CancelStep is only legal while an asynchronous step is pending; we never have one.
pub const CANCEL_STEP: u32 = 0;
pub const GET_STATUS: u32 = COMPLETE | FAILED | TERMINATED;
