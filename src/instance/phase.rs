//! Where an instance is in its life, in terms common to FMI 2.0 and 3.0. Each version layer
//! names these phases after its own state machine and decides, per function, in which phases
//! a call is legal (FMI 2.0.4 section 4.2.4, FMI 3.0 sections 2.3 and 4.2).

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// FMI 3.0 Event Mode (only with eventModeUsed); FMI 2.0 never enters it.
    Event,
    /// Initialized and able to step: FMI 2.0 StepComplete, FMI 3.0 Step Mode.
    Stepping,
    Terminated,
    Error,
    /// Model Exchange Continuous-Time Mode (FMI 2.0 3.2.3, FMI 3.0 3.2.1); last, so that the
    /// encoding of the other phases in serialized FMU states is unchanged.
    ContinuousTime,
}

/// The interface type an instance was created for (fmi2Instantiate's fmuType, or which
/// fmi3Instantiate* was called).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    /// Whether an instance of this interface type can be in `phase`: Step Mode is Co-Simulation's,
    /// Continuous-Time Mode Model Exchange's.
    pub const fn has(self, phase: Phase) -> bool {
        !matches!((self, phase), (Interface::CoSimulation, Phase::ContinuousTime) | (Interface::ModelExchange, Phase::Stepping))
    }

    pub const fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

impl Phase {
    /// After fmiExitInitializationMode and before fmiTerminate: tunable parameters and inputs
    /// only may be set.
    pub const fn initialized(self) -> bool {
        matches!(self, Phase::Event | Phase::Stepping | Phase::ContinuousTime)
    }
    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// A set of phases: where one function may be called.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phases(u8);

impl Phases {
    pub const NONE: Phases = Phases(0);
    pub const ANY: Phases = Phases(0x7f);

    pub const fn of(phases: &[Phase]) -> Phases {
        let mut bits = 0;
        let mut i = 0;
        while i < phases.len() {
            bits |= phases[i].bit();
            i += 1;
        }
        Phases(bits)
    }
    pub const fn contains(self, phase: Phase) -> bool {
        self.0 & phase.bit() != 0
    }
}

/// How a version layer names things in messages.
pub struct Api {
    /// "fmi2" or "fmi3": the prefix of the function names the core refers to in its messages.
    pub prefix: &'static str,
    /// The name of a phase in this version's state machine.
    pub state_name: fn(Phase) -> &'static str,
    /// FMI 3.0 requires an independent variable (section 2.4.7.4): the FMU's time, served read-only
    /// at the value reference after the model's variables. FMI 2.0 declares none.
    pub independent_time: bool,
}
