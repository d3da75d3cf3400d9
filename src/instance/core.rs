//! One FMU instance, whatever the FMI version: the values array, the model, the phase, the
//! time and the logger. Every operation here is safe Rust on slices and returns a neutral
//! [`Status`]; the version layers turn C arguments into slices and decide which call is legal
//! in which phase.

use super::logger::Logger;
use super::phase::{Api, Interface, Phase};
use super::references::{Access, References, Requirement};
use super::snapshot::Snapshot;
use super::status::Status;
use crate::model::{Model, StepError, Warn};
use crate::variables::{Causality, VarType, Variable};

pub struct Core<M: Model> {
    api: &'static Api,
    interface: Interface,
    pub logger: Logger,
    phase: Phase,
    /// What each value reference permits: the get/set checks in one lookup per element.
    references: References,
    /// One value per variable, indexed by value reference.
    pub(super) values: Vec<f64>,
    pub(super) model: Option<M>,
    /// Inputs, state or time changed since the outputs were last calculated.
    pub(super) outputs_stale: bool,
    start_time: f64,
    stop_time: Option<f64>,
    pub(super) time: f64,
    /// Warning topics already logged: each is logged once per instance, not once per step.
    warned: u32,
}

/// Relative tolerance on currentCommunicationPoint against the instance's time.
const TIME_TOLERANCE: f64 = 1e-9;

/// Whether `x` is finite and > 0, in one comparison: the bits of the positive finite doubles are
/// 1 ..= the bits of f64::MAX (LLVM turns `x.is_finite() && x > 0.0` into a dozen integer steps).
#[inline(always)]
fn is_positive_finite(x: f64) -> bool {
    x.to_bits().wrapping_sub(1) < f64::MAX.to_bits()
}

/// How far a time given by the master may be from `time` and still count as `time`.
#[inline(always)]
fn tolerance(time: f64) -> f64 {
    TIME_TOLERANCE * time.abs().max(1.0)
}

/// Where a value reference's value lives.
#[derive(Clone, Copy)]
enum Slot {
    Variable(&'static Variable),
    /// The independent variable of FMI 3.0 (read-only).
    Time,
}

struct StepWarnings<'a> {
    function: &'a str,
    logger: &'a Logger,
    warned: &'a mut u32,
    raised: bool,
}

impl Warn for StepWarnings<'_> {
    fn warn(&mut self, topic: u32, message: &str) {
        let bit = 1u32 << (topic % 32);
        if *self.warned & bit == 0 {
            self.logger.warning(&format!("{}: {message} (logged once)", self.function));
            *self.warned |= bit;
        }
        self.raised = true;
    }
}

fn start_values(variables: &[Variable]) -> Vec<f64> {
    variables.iter().map(|v| v.start.unwrap_or(0.0)).collect()
}

impl<M: Model> Core<M> {
    pub fn new(api: &'static Api, interface: Interface, logger: Logger) -> Self {
        Core {
            api,
            interface,
            logger,
            phase: Phase::Instantiated,
            references: References::new(M::INFO.variables, api.independent_time),
            values: start_values(M::INFO.variables),
            model: None,
            outputs_stale: true,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            warned: 0,
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The phase after fmiExitInitializationMode: Event Mode for Model Exchange (FMI 2.0 3.2.3,
    /// FMI 3.0 3.2.1), otherwise `co_simulation` (Step Mode, or FMI 3.0 Event Mode).
    pub fn phase_after_initialization(&self, co_simulation: Phase) -> Phase {
        match self.interface {
            Interface::ModelExchange => Phase::Event,
            Interface::CoSimulation => co_simulation,
        }
    }

    /// The value reference of the independent variable, when this version declares one.
    pub fn time_value_reference(&self) -> Option<u32> {
        self.api.independent_time.then_some(M::INFO.variables.len() as u32)
    }

    /// `{prefix}{name}`: a function of this version, for messages that point to another call.
    fn function(&self, name: &str) -> String {
        format!("{}{name}", self.api.prefix)
    }

    fn error(&self, message: &str) -> Status {
        self.logger.error(message);
        Status::Error
    }

    /// Refuses a call: logs `function: why` and returns an error; nothing changes.
    #[cold]
    #[inline(never)]
    pub fn refuse(&self, function: &str, why: &str) -> Status {
        self.error(&format!("{function}: {why}"))
    }

    /// Refuses a call: logs `function: why` and returns an error; nothing changes.
    #[cold]
    #[inline(never)]
    fn refuse_with(&self, function: &str, why: String) -> Status {
        self.refuse(function, &why)
    }

    /// Refuses a call that the state machine does not allow now; the phase is left as it is.
    #[cold]
    #[inline(never)]
    pub fn refuse_illegal_call(&self, function: &str) -> Status {
        self.refuse(function, &format!("illegal call sequence: not allowed in state {}", (self.api.state_name)(self.phase)))
    }

    /// A panic inside a call: the instance cannot be trusted any more.
    #[cold]
    #[inline(never)]
    pub fn fail_internally(&mut self, function: &str) -> Status {
        self.phase = Phase::Error;
        self.error(&format!("{function}: internal error; the instance is now in the Error state"))
    }

    pub fn set_debug_logging(&mut self, function: &str, on: bool, categories: &[&str]) -> Status {
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(message) => self.refuse(function, &message),
        }
    }

    /// Start and stop time of the experiment (fmi2SetupExperiment; part of
    /// fmi3EnterInitializationMode).
    pub fn setup_experiment(&mut self, function: &str, start_time: f64, stop_time: Option<f64>) -> Status {
        if !start_time.is_finite() {
            return self.refuse(function, &format!("startTime = {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return self.refuse(function, &format!("stopTime = {stop} must be finite and >= startTime = {start_time}"));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.phase = Phase::Initialization;
        self.logger.event("entered initialization mode");
        Status::Ok
    }

    /// Builds the model; `next` is the phase after initialisation (Stepping, or FMI 3.0 Event).
    pub fn exit_initialization_mode(&mut self, function: &str, next: Phase) -> Status {
        match M::new(&self.values, self.start_time) {
            Ok(model) => {
                self.model = Some(model);
                self.outputs_stale = true;
                self.time = self.start_time;
                self.phase = next;
                self.logger.event(&format!("initialized at t = {}", self.time));
                Status::Ok
            }
            Err(message) => self.refuse(function, &format!(
                "{message}; the instance stays in initialization mode: set a valid value and call {function} again"
            )),
        }
    }

    /// Between Event Mode and Step Mode (FMI 3.0) or Continuous-Time Mode (Model Exchange):
    /// nothing to compute (the models have no events).
    pub fn switch_mode(&mut self, phase: Phase) -> Status {
        debug_assert!(phase.initialized() && self.interface.has(phase));
        self.phase = phase;
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        self.phase = Phase::Terminated;
        self.logger.event(&format!("terminated at t = {}", self.time));
        Status::Ok
    }

    /// Back to the state right after instantiation (logging settings kept).
    pub fn reset(&mut self) -> Status {
        self.values = start_values(M::INFO.variables);
        self.model = None;
        self.outputs_stale = true;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.warned = 0;
        self.phase = Phase::Instantiated;
        self.logger.event("reset");
        Status::Ok
    }

    /// The slot behind a value reference, if it exists and has the type the call is for (what
    /// [`Access`] folds into a byte; this form tells the refusals why a reference does not fit).
    fn lookup(&self, function: &str, vr: u32, var_type: VarType) -> Result<Slot, Status> {
        match M::INFO.variables.get(vr as usize) {
            Some(v) if v.var_type == var_type => Ok(Slot::Variable(v)),
            _ if self.time_value_reference() == Some(vr) && var_type == VarType::Real => Ok(Slot::Time),
            _ => Err(self.refuse_reference(function, vr, var_type)),
        }
    }

    /// Why [`lookup`](Self::lookup) refused `vr` (out of line: not on the path of a valid call).
    #[cold]
    #[inline(never)]
    fn refuse_reference(&self, function: &str, vr: u32, var_type: VarType) -> Status {
        let variables = M::INFO.variables;
        if self.time_value_reference() == Some(vr) {
            return self.refuse(function, &format!("value reference {vr} is time of type Real, not {var_type:?}"));
        }
        match variables.get(vr as usize) {
            Some(v) => self.refuse(function, &format!(
                "value reference {vr} is {} of type {:?}, not {:?}",
                v.name, v.var_type, var_type
            )),
            None => self.refuse(function, &format!(
                "value reference {vr} does not exist (valid: 0..{})",
                variables.len() - 1 + self.api.independent_time as usize
            )),
        }
    }

    /// Runs `body` on the model and the values; before initialisation ends, on a model built from
    /// the values set so far (what is calculated then follows from them). An error of `body` or of
    /// the building is logged as the refusal of `function`.
    pub(super) fn with_model<R>(&mut self, function: &str, what: &str, body: impl FnOnce(&mut M, &mut [f64]) -> Result<R, String>) -> Result<R, Status> {
        let result = match &mut self.model {
            Some(model) => body(model, &mut self.values),
            None => M::new(&self.values, self.start_time)
                .map_err(|message| format!("{what} cannot be calculated yet: {message}"))
                .and_then(|mut model| body(&mut model, &mut self.values)),
        };
        result.map_err(|message| self.refuse(function, &message))
    }

    /// Brings outputs (and the calculated locals) up to date with the inputs and state.
    #[inline(always)]
    fn refresh_outputs(&mut self, function: &str) -> Result<(), Status> {
        if !self.outputs_stale {
            return Ok(());
        }
        let calculated = match &mut self.model {
            Some(model) => model.calculate_outputs(&mut self.values),
            None => return self.refresh_outputs_unbuilt(function),
        };
        match calculated {
            Ok(()) => {
                self.outputs_stale = false;
                Ok(())
            }
            Err(message) => Err(self.refuse_with(function, message)),
        }
    }

    /// [`refresh_outputs`](Self::refresh_outputs) before initialisation ends (rare: out of line).
    #[cold]
    #[inline(never)]
    fn refresh_outputs_unbuilt(&mut self, function: &str) -> Result<(), Status> {
        self.with_model(function, "outputs", |model, values| model.calculate_outputs(values))?;
        self.outputs_stale = false;
        Ok(())
    }

    /// Reads values of one type into `out`, each through `convert`; writes `out` only when every
    /// reference is valid and every value finite. Always inlined: it is each fmiGet's body, on
    /// the path of every step of a co-simulation master.
    #[inline(always)]
    pub fn get<T>(&mut self, function: &str, var_type: VarType, vrs: &[u32], out: &mut [T], convert: impl Fn(f64) -> T) -> Status {
        let required = Requirement::read(var_type);
        let mut touched = Access::EMPTY;
        for &vr in vrs {
            let access = self.references.get(vr);
            if !access.allows(required) {
                return self.refuse_reference(function, vr, var_type);
            }
            touched = touched | access;
        }
        if touched.is_calculated() {
            if let Err(status) = self.refresh_outputs(function) {
                return status;
            }
        }
        // Locals, so that the loops below keep them in registers while writing `out`.
        let (values, time) = (&self.values[..], self.time);
        // Time (the reference after the values) is not checked, as before.
        let not_finite = |vr: &&u32| values.get(**vr as usize).is_some_and(|x| !x.is_finite());
        if let Some(&vr) = vrs.iter().find(not_finite) {
            return self.refuse_not_finite(function, vr);
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = convert(values.get(vr as usize).copied().unwrap_or(time));
        }
        Status::Ok
    }

    #[cold]
    #[inline(never)]
    fn refuse_not_finite(&self, function: &str, vr: u32) -> Status {
        let (name, x) = (M::INFO.variables[vr as usize].name, self.values[vr as usize]);
        self.refuse(function, &format!("{name} = {x} is not finite at the current inputs and state"))
    }

    /// Writes values of one type, each through `convert`, all or nothing: nothing is stored if
    /// any element is refused. Always inlined: it is each fmiSet's body (see [`get`](Self::get)).
    /// The loop here only recognises the usual batch, accepted values that tune no parameter;
    /// any other goes the general way.
    #[inline(always)]
    pub fn set<T: Copy>(&mut self, function: &str, var_type: VarType, vrs: &[u32], input: &[T], convert: impl Fn(T) -> f64) -> Status {
        let required = Requirement::write_untuned(var_type, self.phase.initialized());
        let usual = vrs.iter().zip(input).all(|(&vr, &x)| self.references.get(vr).allows(required) && convert(x).is_finite());
        if !usual {
            return self.set_generally(function, var_type, vrs, input, convert);
        }
        // A local slice, so that the loop does not reload the vector after each store.
        let values = &mut self.values[..];
        for (&vr, &x) in vrs.iter().zip(input) {
            values[vr as usize] = convert(x);
        }
        if !vrs.is_empty() {
            self.outputs_stale = true;
        }
        Status::Ok
    }

    /// [`set`](Self::set) of a batch that is refused or tunes a parameter (rare: out of line).
    #[inline(never)]
    fn set_generally<T: Copy>(&mut self, function: &str, var_type: VarType, vrs: &[u32], input: &[T], convert: impl Fn(T) -> f64) -> Status {
        let initialized = self.phase.initialized();
        // A parameter set after initialisation is a tuning, which the model may refuse.
        let mut tunes = false;
        for (&vr, &x) in vrs.iter().zip(input) {
            let value = convert(x);
            let v = match self.settable(function, var_type, vr, value) {
                Ok(v) => v,
                Err(status) => return status,
            };
            tunes |= initialized && v.causality == Causality::Parameter;
        }
        // Only a tuning keeps the old values, to put them back if the model refuses.
        let previous = tunes.then(|| self.values.clone());
        for (&vr, &x) in vrs.iter().zip(input) {
            self.values[vr as usize] = convert(x);
        }
        if let (Some(previous), Some(model)) = (previous, self.model.as_mut()) {
            if let Err(message) = model.retune(&self.values) {
                self.values = previous;
                return self.refuse(function, &format!("{message}; the old values are kept"));
            }
        }
        if !vrs.is_empty() {
            self.outputs_stale = true;
        }
        Status::Ok
    }

    /// The variable behind `vr` if `value` may be stored there now, or the refusal saying why not.
    fn settable(&self, function: &str, var_type: VarType, vr: u32, value: f64) -> Result<&'static Variable, Status> {
        let v = match self.lookup(function, vr, var_type) {
            Ok(Slot::Variable(v)) => v,
            Ok(Slot::Time) => {
                return Err(self.refuse(function, &format!("cannot set time (value reference {vr}): it is the independent variable, advanced by {}", self.function("DoStep"))))
            }
            Err(status) => return Err(status),
        };
        let allowed = if self.phase.initialized() { v.settable_after_init() } else { v.settable_before_init() };
        if !allowed {
            let why = match v.causality {
                Causality::Output => "it is an output".to_string(),
                Causality::Local => "it is a calculated local".to_string(),
                _ => format!("it is a fixed parameter and the instance is in state {}", (self.api.state_name)(self.phase)),
            };
            return Err(self.refuse(function, &format!("cannot set {} (value reference {vr}): {why}", v.name)));
        }
        if !value.is_finite() {
            return Err(self.refuse(function, &format!("{} = {value} is not finite; value not changed", v.name)));
        }
        Ok(v)
    }

    /// Advances the model by `step` from `communication_point`, which must be the instance's time.
    /// Always inlined: it is each fmiDoStep's body (see [`get`](Self::get)).
    #[inline(always)]
    pub fn do_step(&mut self, function: &str, communication_point: f64, step: f64) -> Status {
        if !is_positive_finite(step) {
            return self.refuse_step_size(function, step);
        }
        if !communication_point.is_finite() || (communication_point - self.time).abs() > tolerance(self.time) {
            return self.refuse_communication_point(function, communication_point);
        }
        if let Some(stop) = self.stop_time {
            let end = communication_point + step;
            if end > stop + tolerance(stop) {
                return self.refuse_after_stop(function, end, stop);
            }
        }
        let Some(model) = self.model.as_mut() else {
            return self.refuse(function, "no model (internal error)");
        };
        let mut warnings = StepWarnings { function, logger: &self.logger, warned: &mut self.warned, raised: false };
        // Take the master's time as the step's start, so the instance's time is
        // always currentCommunicationPoint + h and never drifts from the master's.
        match model.do_step(&self.values, communication_point, step, &mut warnings) {
            Ok(()) => {
                let raised = warnings.raised;
                self.time = communication_point + step;
                self.outputs_stale = true;
                if raised { Status::Warning } else { Status::Ok }
            }
            Err(e) => self.step_failed(function, e),
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse_step_size(&self, function: &str, step: f64) -> Status {
        self.refuse(function, &format!("communicationStepSize = {step} must be finite and > 0"))
    }

    #[cold]
    #[inline(never)]
    fn refuse_communication_point(&self, function: &str, communication_point: f64) -> Status {
        self.refuse(function, &format!(
            "currentCommunicationPoint = {communication_point} does not match the instance's time {}",
            self.time
        ))
    }

    #[cold]
    #[inline(never)]
    fn refuse_after_stop(&self, function: &str, end: f64, stop: f64) -> Status {
        self.refuse(function, &format!("the step ends at t = {end}, after stopTime = {stop}"))
    }

    /// The model did not step: refused (nothing changed) or failed (the instance is in Error).
    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, function: &str, e: StepError) -> Status {
        if e.refused {
            return self.refuse(function, &format!("{}; nothing changed, the instance is still at t = {}", e.message, self.time));
        }
        self.phase = Phase::Error;
        let (reset, free) = (self.function("Reset"), self.function("FreeInstance"));
        self.refuse(function, &format!(
            "{}; the instance is now in the Error state (call {reset} or {free})",
            e.message
        ))
    }

    /// Everything that determines the future, for fmiGetFMUState.
    pub fn snapshot(&self) -> Snapshot<M::State> {
        Snapshot {
            phase: self.phase,
            values: self.values.clone(),
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            warned: self.warned,
            model: self.model.as_ref().map(M::save_state),
        }
    }

    /// fmiSetFMUState: all or nothing; on error the instance is unchanged.
    pub fn restore(&mut self, snapshot: &Snapshot<M::State>) -> Result<(), String> {
        let variables = M::INFO.variables;
        if snapshot.values.len() != variables.len() {
            return Err(format!("the state has {} values, the model {}", snapshot.values.len(), variables.len()));
        }
        // Calculated locals are recalculated after the restore, whatever the state holds.
        for (v, x) in variables.iter().zip(&snapshot.values).filter(|(v, _)| v.causality != Causality::Local) {
            let not_integer = v.var_type == VarType::Integer && (x.fract() != 0.0 || !(i32::MIN as f64..=i32::MAX as f64).contains(x));
            if !x.is_finite() || not_integer {
                return Err(format!("the state's value of {} = {x} is not a valid {:?}", v.name, v.var_type));
            }
        }
        if !(snapshot.start_time.is_finite() && snapshot.time.is_finite()) {
            return Err("the state's time is not finite".into());
        }
        if !self.interface.has(snapshot.phase) {
            return Err(format!(
                "the state is in {}, which a {} instance never enters",
                (self.api.state_name)(snapshot.phase),
                self.interface.name()
            ));
        }
        let built = !matches!(snapshot.phase, Phase::Instantiated | Phase::Initialization);
        let model = match (&snapshot.model, built) {
            (Some(saved), true) => {
                let mut model = M::new(&snapshot.values, snapshot.start_time)?;
                model.restore_state(saved)?;
                Some(model)
            }
            (None, false) => None,
            _ => return Err(format!("the state in {} does not fit its model data", (self.api.state_name)(snapshot.phase))),
        };
        self.phase = snapshot.phase;
        self.values.clone_from(&snapshot.values);
        self.start_time = snapshot.start_time;
        self.stop_time = snapshot.stop_time;
        self.time = snapshot.time;
        self.warned = snapshot.warned;
        self.model = model;
        self.outputs_stale = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::is_positive_finite;

    #[test]
    fn positive_finite_is_finite_and_above_zero() {
        let cases = [0.0, -0.0, f64::MIN_POSITIVE, 5e-324, 1e-3, 1.0, f64::MAX, f64::INFINITY, -f64::INFINITY, f64::NAN, -f64::NAN, -1.0, -5e-324, f64::MIN];
        for x in cases {
            assert_eq!(is_positive_finite(x), x.is_finite() && x > 0.0, "{x:e}");
        }
    }
}
