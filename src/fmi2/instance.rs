//! One FMU instance: the values array, the model, the FMI 2.0 state and the
//! logger. Every operation here is safe Rust on slices; `functions.rs` turns
//! the C arguments into slices.

use super::fmu_state::{fnv1a64, Snapshot};
use super::logger::Logger;
use super::state::State;
use super::types::Fmi2Status;
use crate::model::{Model, Warn};
use crate::variables::{Causality, VarType, Variable};

pub struct Instance<M: Model> {
    /// Identifies a live instance of this model; cleared when freed.
    pub(super) magic: u64,
    pub logger: Logger,
    pub(super) state: State,
    /// One value per variable, indexed by value reference.
    values: Vec<f64>,
    model: Option<M>,
    /// Inputs changed or time advanced since the outputs were last calculated.
    outputs_stale: bool,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    /// Warning topics already logged: each is logged once per instance, not once per step.
    warned: u32,
}

/// Relative tolerance on currentCommunicationPoint against the instance's time.
const TIME_TOLERANCE: f64 = 1e-9;

struct StepWarnings<'a> {
    logger: &'a Logger,
    warned: &'a mut u32,
    raised: bool,
}

impl Warn for StepWarnings<'_> {
    fn warn(&mut self, topic: u32, message: &str) {
        let bit = 1u32 << (topic % 32);
        if *self.warned & bit == 0 {
            self.logger.warning(&format!("fmi2DoStep: {message} (logged once)"));
            *self.warned |= bit;
        }
        self.raised = true;
    }
}

fn start_values(variables: &[Variable]) -> Vec<f64> {
    variables.iter().map(|v| v.start.unwrap_or(0.0)).collect()
}

impl<M: Model> Instance<M> {
    /// Distinguishes instances of this model from anything else a master passes us.
    pub(super) const MAGIC: u64 = fnv1a64(M::INFO.model_identifier.as_bytes());

    pub fn new(logger: Logger) -> Self {
        Instance {
            magic: Self::MAGIC,
            logger,
            state: State::Instantiated,
            values: start_values(M::INFO.variables),
            model: None,
            outputs_stale: true,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            warned: 0,
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    fn error(&self, message: &str) -> Fmi2Status {
        self.logger.error(message);
        Fmi2Status::Error
    }

    /// Refuses a call not allowed in the current state; the state is left as it is.
    pub fn check_state(&self, function: &str, mask: u32) -> Result<(), Fmi2Status> {
        if self.state.is_in(mask) {
            Ok(())
        } else {
            Err(self.error(&format!("{function}: illegal call sequence: not allowed in state {}", self.state.name())))
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Fmi2Status {
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Fmi2Status::Ok,
            Err(message) => self.error(&format!("fmi2SetDebugLogging: {message}")),
        }
    }

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Fmi2Status {
        if !start_time.is_finite() {
            return self.error(&format!("fmi2SetupExperiment: startTime = {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return self.error(&format!("fmi2SetupExperiment: stopTime = {stop} must be finite and >= startTime = {start_time}"));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        Fmi2Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Fmi2Status {
        self.state = State::InitializationMode;
        self.logger.event("entered initialization mode");
        Fmi2Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Fmi2Status {
        match M::new(&self.values, self.start_time) {
            Ok(model) => {
                self.model = Some(model);
                self.outputs_stale = true;
                self.time = self.start_time;
                self.state = State::StepComplete;
                self.logger.event(&format!("initialized at t = {}", self.time));
                Fmi2Status::Ok
            }
            Err(message) => self.error(&format!(
                "fmi2ExitInitializationMode: {message}; the instance stays in initialization mode: set a valid value and call fmi2ExitInitializationMode again"
            )),
        }
    }

    pub fn terminate(&mut self) -> Fmi2Status {
        self.state = State::Terminated;
        self.logger.event(&format!("terminated at t = {}", self.time));
        Fmi2Status::Ok
    }

    /// Back to the state right after fmi2Instantiate (logging settings kept).
    pub fn reset(&mut self) -> Fmi2Status {
        self.values = start_values(M::INFO.variables);
        self.model = None;
        self.outputs_stale = true;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.warned = 0;
        self.state = State::Instantiated;
        self.logger.event("reset");
        Fmi2Status::Ok
    }

    /// The variable behind a value reference, if it exists and has the type the call is for.
    fn lookup(&self, function: &str, vr: u32, var_type: VarType) -> Result<&'static Variable, Fmi2Status> {
        let variables = M::INFO.variables;
        match variables.get(vr as usize) {
            Some(v) if v.var_type == var_type => Ok(v),
            Some(v) => Err(self.error(&format!(
                "{function}: value reference {vr} is {} of type {:?}, not {:?}",
                v.name, v.var_type, var_type
            ))),
            None => Err(self.error(&format!(
                "{function}: value reference {vr} does not exist (valid: 0..{})",
                variables.len() - 1
            ))),
        }
    }

    /// Brings outputs up to date with the inputs and state.
    fn refresh_outputs(&mut self, function: &str) -> Result<(), Fmi2Status> {
        if !self.outputs_stale {
            return Ok(());
        }
        let calculated = match &mut self.model {
            Some(model) => model.calculate_outputs(&mut self.values),
            // Initialization mode: outputs follow from the parameters set so far.
            None => M::new(&self.values, self.start_time)
                .map_err(|message| format!("outputs cannot be calculated yet: {message}"))
                .and_then(|mut model| model.calculate_outputs(&mut self.values)),
        };
        match calculated {
            Ok(()) => {
                self.outputs_stale = false;
                Ok(())
            }
            Err(message) => Err(self.error(&format!("{function}: {message}"))),
        }
    }

    /// Reads values of one type; writes `out` only when every reference is valid.
    pub fn get(&mut self, function: &str, var_type: VarType, vrs: &[u32], out: &mut [f64]) -> Fmi2Status {
        for &vr in vrs {
            if let Err(status) = self.lookup(function, vr, var_type) {
                return status;
            }
        }
        if vrs.iter().any(|&vr| M::INFO.variables[vr as usize].causality == Causality::Output) {
            if let Err(status) = self.refresh_outputs(function) {
                return status;
            }
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = self.values[vr as usize];
        }
        Fmi2Status::Ok
    }

    /// Writes values of one type, all or nothing: nothing is stored if any element is refused.
    pub fn set(&mut self, function: &str, var_type: VarType, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        let initialized = matches!(self.state, State::StepComplete);
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = match self.lookup(function, vr, var_type) {
                Ok(v) => v,
                Err(status) => return status,
            };
            let allowed = if initialized { v.settable_after_init() } else { v.settable_before_init() };
            if !allowed {
                let why = match v.causality {
                    Causality::Output => "it is an output".to_string(),
                    _ => format!("it is a fixed parameter and the instance is in state {}", self.state.name()),
                };
                return self.error(&format!("{function}: cannot set {} (value reference {vr}): {why}", v.name));
            }
            if !value.is_finite() {
                return self.error(&format!("{function}: {} = {value} is not finite; value not changed", v.name));
            }
        }
        let tunes = initialized && vrs.iter().any(|&vr| M::INFO.variables[vr as usize].causality == Causality::Parameter);
        // Only a tuning (rare) keeps the old values, to put them back if the model refuses.
        let previous = tunes.then(|| self.values.clone());
        for (&vr, &value) in vrs.iter().zip(values) {
            self.values[vr as usize] = value;
        }
        if let (Some(previous), Some(model)) = (previous, self.model.as_mut()) {
            if let Err(message) = model.retune(&self.values) {
                self.values = previous;
                return self.error(&format!("{function}: {message}; the old values are kept"));
            }
        }
        if !vrs.is_empty() {
            self.outputs_stale = true;
        }
        Fmi2Status::Ok
    }

    pub fn do_step(&mut self, communication_point: f64, step: f64) -> Fmi2Status {
        if !(step.is_finite() && step > 0.0) {
            return self.error(&format!("fmi2DoStep: communicationStepSize = {step} must be finite and > 0"));
        }
        let tolerance = TIME_TOLERANCE * self.time.abs().max(1.0);
        if !communication_point.is_finite() || (communication_point - self.time).abs() > tolerance {
            return self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint = {communication_point} does not match the instance's time {}",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            let end = communication_point + step;
            if end > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.error(&format!("fmi2DoStep: the step ends at t = {end}, after stopTime = {stop}"));
            }
        }
        let Some(model) = self.model.as_mut() else {
            return self.error("fmi2DoStep: no model (internal error)");
        };
        let mut warnings = StepWarnings { logger: &self.logger, warned: &mut self.warned, raised: false };
        // Take the master's time as the step's start, so the instance's time is
        // always currentCommunicationPoint + h and never drifts from the master's.
        match model.do_step(&self.values, communication_point, step, &mut warnings) {
            Ok(()) => {
                let raised = warnings.raised;
                self.time = communication_point + step;
                self.outputs_stale = true;
                if raised { Fmi2Status::Warning } else { Fmi2Status::Ok }
            }
            Err(e) if e.refused => {
                self.error(&format!("fmi2DoStep: {}; nothing changed, the instance is still at t = {}", e.message, self.time))
            }
            Err(e) => {
                self.state = State::Error;
                self.error(&format!(
                    "fmi2DoStep: {}; the instance is now in the Error state (call fmi2Reset or fmi2FreeInstance)",
                    e.message
                ))
            }
        }
    }

    /// Everything that determines the future, for fmi2GetFMUstate.
    pub fn snapshot(&self) -> Snapshot<M::State> {
        Snapshot {
            fmi_state: self.state,
            values: self.values.clone(),
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            warned: self.warned,
            model: self.model.as_ref().map(M::save_state),
        }
    }

    /// fmi2SetFMUstate: all or nothing; on error the instance is unchanged.
    pub fn restore(&mut self, snapshot: &Snapshot<M::State>) -> Result<(), String> {
        let variables = M::INFO.variables;
        if snapshot.values.len() != variables.len() {
            return Err(format!("the state has {} values, the model {}", snapshot.values.len(), variables.len()));
        }
        for (v, x) in variables.iter().zip(&snapshot.values) {
            let not_integer = v.var_type == VarType::Integer && (x.fract() != 0.0 || !(i32::MIN as f64..=i32::MAX as f64).contains(x));
            if !x.is_finite() || not_integer {
                return Err(format!("the state's value of {} = {x} is not a valid {:?}", v.name, v.var_type));
            }
        }
        if !(snapshot.start_time.is_finite() && snapshot.time.is_finite()) {
            return Err("the state's time is not finite".into());
        }
        let initialized = !matches!(snapshot.fmi_state, State::Instantiated | State::InitializationMode);
        let model = match (&snapshot.model, initialized) {
            (Some(saved), true) => {
                let mut model = M::new(&snapshot.values, snapshot.start_time)?;
                model.restore_state(saved)?;
                Some(model)
            }
            (None, false) => None,
            _ => return Err(format!("the state in {} does not fit its model data", snapshot.fmi_state.name())),
        };
        self.state = snapshot.fmi_state;
        self.values.clone_from(&snapshot.values);
        self.start_time = snapshot.start_time;
        self.stop_time = snapshot.stop_time;
        self.time = snapshot.time;
        self.warned = snapshot.warned;
        self.model = model;
        self.outputs_stale = true;
        Ok(())
    }

    /// Refuses a call: logs `function: why` and returns fmi2Error; nothing changes.
    pub fn refuse(&self, function: &str, why: &str) -> Fmi2Status {
        self.error(&format!("{function}: {why}"))
    }
}
