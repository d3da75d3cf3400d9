//! FrictionController: the sampled SMC / SOB / SOB+RFNR controller of section 2 as a model.
//!
//! Sampling: sample k is due at `t_k = start + k*sample_period`. At a communication point
//! that is a sample instant, the outputs are the law evaluated from the inputs set at that
//! point (direct feedthrough); between sample instants they hold the last sample's values.
//! doStep runs every sample that falls due in `[t, t + h)` once, with the inputs held as set
//! at `t`, so a communication step of sample_period/4 gives the same loop as sample_period.
//!
//! With `computation_delay = 1` ([`ComputationDelay`]) no output depends on the inputs at the
//! same instant: the sample at t_k, run by the doStep that starts at t_k, computes the command
//! for `[t_k+1, t_k+2)` from the inputs set at t_k, which is served from t_k+1 on. The first
//! command, on `[t_0, t_1)`, is the law from the inputs as they stand at the end of
//! initialisation.

mod variables;

pub use variables::{Var, INERT_INFO, INFO, START_VALUES, VARIABLES};

use crate::control::controller::{ControlOutput, ControllerParams, Evaluation, FrictionController as Controller};
use crate::control::delayed::ComputationDelay;
use crate::control::reference::ReferenceSample;
use crate::finite::all_finite;
use crate::model::{Model, StepError, Warn};

pub struct FrictionController {
    controller: Controller,
    start_time: f64,
    /// Index of the next sample to run.
    next_sample: u64,
    /// Current time: the end of the last doStep.
    time: f64,
    /// Outputs of the last sample that ran, held until the next one.
    held: Option<ControlOutput>,
    /// The law as served at a sample instant before its doStep: what the master took
    /// (computation_delay = 0).
    served: Option<Served>,
    /// The predictor and the command in force (computation_delay = 1).
    delay: Option<ComputationDelay>,
    /// Counts parameter changes after initialisation: a served evaluation of an older tuning
    /// is evaluated again when read.
    tuning: u32,
    /// `input_timing = 1`: the inputs of the current time, taken at the end of the last doStep
    /// (at the start: as they stand when u is first read, or at initialisation).
    current_inputs: Option<[f64; 5]>,
}

/// The evaluation behind the outputs served at sample `sample`, from `inputs`.
#[derive(Clone, Copy, Debug)]
struct Served {
    sample: u64,
    inputs: [f64; 5],
    tuning: u32,
    evaluation: Evaluation,
}

/// Warning topics (each logged once per instance).
const SLOW_MASTER: u32 = 0;
const CALL_ORDER: u32 = 1;

/// Most samples one doStep may run (about 3 s of work): a longer step is refused, not hung on.
const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Two instants closer than this (relative to the time) are the same instant.
const SAME_INSTANT: f64 = 1e-9;

fn same_instant(a: f64, b: f64) -> bool {
    // f64::max but for NaN, which makes the left side NaN and the answer false either way.
    let larger = |x: f64, y: f64| if x > y { x } else { y };
    (a - b).abs() <= SAME_INSTANT * larger(larger(a.abs(), b.abs()), 1.0)
}

/// Every parameter, typed: the declaration (variables.rs) binds each variable to its field.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ControllerSettings {
    /// The sampled law's parameters.
    pub law: ControllerParams,
    /// `input_timing`: false = the inputs set before doStep(t, h) are the values at t (the
    /// standard); true = they are the plant's values at t + h (a master that steps the plant
    /// first and passes its end-of-step outputs), so the doStep's samples use the inputs taken
    /// at the end of the step before, and the ones set now belong to t + h.
    pub input_timing: bool,
}

/// The typed parameters from a values array; at [`START_VALUES`] they are the FMU's defaults.
pub use variables::typed_parameters as settings;

/// The law's parameters from a values array; at [`START_VALUES`] they are
/// [`ControllerParams::default`], the FMU's defaults.
pub fn parameters(values: &[f64]) -> Result<ControllerParams, String> {
    Ok(settings(values)?.law)
}

/// The inputs q, qdot, q_ref, qdot_ref, qddot_ref.
fn inputs(values: &[f64]) -> [f64; 5] {
    let values = &values[..VARIABLES.len()]; // one bounds check for the five
    [Var::q, Var::qdot, Var::q_ref, Var::qdot_ref, Var::qddot_ref].map(|v| values[v.index()])
}

fn external_reference(x: &[f64; 5]) -> ReferenceSample {
    ReferenceSample { position: x[2], velocity: x[3], acceleration: x[4] }
}

fn evaluate(controller: &Controller, t: f64, x: &[f64; 5]) -> Evaluation {
    controller.evaluate(t, x[0], x[1], &external_reference(x))
}

impl FrictionController {
    fn sample_time(&self, k: u64) -> f64 {
        self.start_time + k as f64 * self.controller.sample_period()
    }

    /// The law at the due sample, at `t_k`, from inputs `x`, evaluated once per sample and input
    /// set.
    fn serve(&mut self, t_k: f64, x: [f64; 5]) -> &ControlOutput {
        let (k, tuning) = (self.next_sample, self.tuning);
        match &mut self.served {
            Some(s) if s.sample == k && s.tuning == tuning && same_inputs(&s.inputs, &x) => {}
            // In place: the evaluation is large, and one is served every sample.
            Some(s) => {
                (s.sample, s.inputs, s.tuning) = (k, x, tuning);
                self.controller.evaluate_into(t_k, x[0], x[1], &external_reference(&x), &mut s.evaluation);
            }
            None => self.served = Some(Served { sample: k, inputs: x, tuning, evaluation: evaluate(&self.controller, t_k, &x) }),
        }
        match &self.served {
            Some(served) => served.evaluation.output(),
            None => unreachable!("served just now"),
        }
    }

    /// Sample `k` at `t_k` without delay: the states advance with the inputs `x` now, and its
    /// output is held. If u was read at this instant (the usual case), the plant got that u: the
    /// observer is fed it and it holds until the next sample, also when the inputs changed
    /// since. That change is the Jacobi pattern (u read before the inputs of its instant were
    /// set), which is reported. On error nothing changed.
    fn undelayed_sample(&mut self, k: u64, t_k: f64, x: &[f64; 5], warn: &mut dyn Warn) -> Result<(), StepError> {
        match &self.served {
            Some(s) if s.sample == k => {
                let unchanged = same_inputs(&s.inputs, x);
                if !unchanged {
                    warn.warn(CALL_ORDER, &format!(
                        "u was read at t = {t_k} before the inputs of that instant were set (they changed between the read and doStep): either this master exchanges values Jacobi-style (u reaches the plant one communication step late: set computation_delay = 1) or it steps the plant first and sets the plant's end-of-step values before doStep (set input_timing = 1)"
                    ));
                }
                let fresh;
                let now = if unchanged && s.tuning == self.tuning {
                    &s.evaluation
                } else {
                    fresh = evaluate(&self.controller, t_k, x);
                    &fresh
                };
                let served = s.evaluation.output();
                self.controller.advance(t_k, now, served.u, now.output().u_unsaturated).map_err(StepError::from)?;
                self.held = Some(*served);
            }
            _ => {
                let now = evaluate(&self.controller, t_k, x);
                let out = now.output();
                self.controller.advance(t_k, &now, out.u, out.u_unsaturated).map_err(StepError::from)?;
                self.held = Some(*out);
            }
        }
        Ok(())
    }

    /// Whether sample time `t_k` falls before `end` (not at it): the samples of a step.
    fn before(t_k: f64, end: f64) -> bool {
        !(t_k > end || same_instant(t_k, end))
    }

    /// Every sample due in [time, end), the first at `t_k`: those after `time` see the inputs
    /// held from `time`. Advances the controller (and the delayed command), the sample number and
    /// the held output in place; on error the last sample changed nothing, the ones before it
    /// stay done.
    fn run_samples(&mut self, x: &[f64; 5], time: f64, end: f64, mut t_k: f64, warn: &mut dyn Warn) -> Result<(), StepError> {
        while Self::before(t_k, end) {
            let k = self.next_sample;
            if t_k > time && !same_instant(t_k, time) {
                warn.warn(SLOW_MASTER, &format!(
                    "sample at t = {t_k} falls inside the communication step [{time}, {end}]: it uses the inputs of t = {time} (the master samples slower than sample_period = {})",
                    self.controller.sample_period()
                ));
            }
            let t_next = self.sample_time(k + 1);
            match self.delay.as_mut() {
                Some(delay) => {
                    // The command in force on [t_k, t_k+1); the sample computes the next one.
                    let acting = *delay.command();
                    let external = external_reference(x);
                    delay.sample(&mut self.controller, t_k, t_next, x[0], x[1], &external).map_err(StepError::from)?;
                    self.held = Some(acting);
                }
                None => self.undelayed_sample(k, t_k, x, warn)?,
            }
            self.next_sample = k + 1;
            t_k = t_next;
        }
        Ok(())
    }
}

/// The outputs of a sample and their variables.
fn served_outputs(output: &ControlOutput) -> [(Var, f64); 11] {
    [
        (Var::u, output.u),
        (Var::q_d, output.q_d),
        (Var::e, output.e),
        (Var::s, output.s),
        (Var::z_hat, output.z_hat),
        (Var::T_z_hat, output.t_z_hat),
        (Var::T_d_hat, output.t_d_hat),
        (Var::U_hat, output.u_hat),
        (Var::T_dob, output.t_dob),
        (Var::T_map, output.t_map),
        (Var::qdot_hat, output.qdot_hat),
    ]
}

/// The error for an output at `time` that is not finite, naming the first.
#[cold]
fn non_finite_output(output: &ControlOutput, time: f64, values: &[f64]) -> String {
    let served = served_outputs(output);
    let (var, value) = served.iter().find(|(_, value)| !value.is_finite()).unwrap_or(&served[0]);
    format!(
        "output {} = {value:?} at t = {time:?} is not finite (inputs q = {:?}, qdot = {:?})",
        VARIABLES[var.index()].name,
        values[Var::q.index()],
        values[Var::qdot.index()]
    )
}

fn same_inputs(a: &[f64; 5], b: &[f64; 5]) -> bool {
    a.iter().zip(b).fold(0, |differ, (a, b)| differ | (a.to_bits() ^ b.to_bits())) == 0
}

/// What evolves: the controller with its estimators and RFNN, the sample phase, the held outputs.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug)]
pub struct ControllerState {
    controller: Controller,
    next_sample: u64,
    time: f64,
    held: Option<ControlOutput>,
    /// Sample index and inputs of the served outputs (their evaluation is recomputed).
    served: Option<(u64, [f64; 5])>,
    delay: Option<ComputationDelay>,
    /// The inputs of the current time (input_timing = 1).
    current_inputs: Option<[f64; 5]>,
}

impl Model for FrictionController {
    type State = ControllerState;
    const INFO: crate::variables::ModelInfo = INFO;
    crate::generated_description!("FrictionController");

    fn new(values: &[f64], start_time: f64) -> Result<Self, String> {
        let settings = settings(values)?;
        let controller = Controller::new(settings.law)?;
        let x = inputs(values);
        let current_inputs = settings.input_timing.then_some(x);
        let delay = settings
            .law
            .computation_delay
            .then(|| ComputationDelay::new(&controller, start_time, x[0], x[1], &external_reference(&x)));
        if let Some(delay) = &delay {
            if !delay.is_finite() {
                return Err(format!(
                    "with computation_delay = 1 the first command is the law at the initial inputs, and q = {:?}, qdot = {:?} give u = {:?}",
                    x[0],
                    x[1],
                    delay.command().u
                ));
            }
        }
        Ok(FrictionController {
            controller,
            start_time,
            next_sample: 0,
            time: start_time,
            held: None,
            served: None,
            delay,
            tuning: 0,
            current_inputs,
        })
    }

    fn calculate_outputs(&mut self, values: &mut [f64]) -> Result<(), String> {
        let time = self.time;
        let t_next = self.sample_time(self.next_sample);
        let output = match (&self.held, &self.delay) {
            (Some(held), _) if !same_instant(t_next, time) => held,
            // At a sample instant (or before the first sample), delayed: the command computed at
            // the previous sample, whatever the inputs now.
            (_, Some(delay)) => delay.command(),
            // Undelayed: the law from the inputs now (input_timing = 1: the inputs of this time,
            // which are those set now only before the first doStep).
            (_, None) => {
                let x = match &mut self.current_inputs {
                    Some(current) if self.next_sample == 0 => {
                        *current = inputs(values);
                        *current
                    }
                    Some(current) => *current,
                    None => inputs(values),
                };
                self.serve(t_next, x)
            }
        };
        let served = served_outputs(output);
        let values_served = served.map(|(_, value)| value);
        // Their sum is finite exactly when they all are, unless it overflowed: all_finite then
        // tells (the sum takes one add per value, all_finite two).
        if !(values_served.iter().sum::<f64>().is_finite() || all_finite(&values_served)) {
            return Err(non_finite_output(output, time, values));
        }
        // One bounds check for all the writes.
        let values = &mut values[..VARIABLES.len()];
        for (var, value) in served {
            values[var.index()] = value;
        }
        Ok(())
    }

    fn do_step(&mut self, values: &[f64], time: f64, step: f64, warn: &mut dyn Warn) -> Result<(), StepError> {
        let end = time + step;
        let t_first = self.sample_time(self.next_sample);
        let due = (end - t_first) / self.controller.sample_period();
        // As ceil(due) > the integer limit, which it is exactly when due is.
        if due > MAX_SAMPLES_PER_STEP {
            return Err(StepError::refused(format!(
                "a step of {step:?} s would run {:e} samples of sample_period = {:?} s; at most {MAX_SAMPLES_PER_STEP:e} per doStep: use shorter communication steps",
                due.ceil(),
                self.controller.sample_period()
            )));
        }
        let now = inputs(values);
        // input_timing = 1: the step's samples take the inputs of its start, and those set now
        // are the inputs of its end.
        let x = self.current_inputs.unwrap_or(now);
        // A failed sample changes nothing, but for the delayed law: its sample advances the
        // controller before the law at the predicted state is known to be finite. So that a
        // failed step leaves the instance as it was, a delayed step, or one of several samples,
        // keeps a copy of the controller and the delayed command to put back, and one of several
        // samples also of the held output.
        let several = Self::before(self.sample_time(self.next_sample + 1), end);
        let keep = several || self.delay.is_some();
        let (controller, delay) = if keep { (Some(self.controller), Some(self.delay)) } else { (None, None) };
        let (next_sample, held) = (self.next_sample, if several { Some(self.held) } else { None });
        match self.run_samples(&x, time, end, t_first, warn) {
            Ok(()) => {
                self.time = end;
                if let Some(current) = &mut self.current_inputs {
                    *current = now;
                }
                Ok(())
            }
            Err(e) => {
                if let (Some(controller), Some(delay)) = (controller, delay) {
                    (self.controller, self.delay) = (controller, delay);
                }
                self.next_sample = next_sample;
                if let Some(held) = held {
                    self.held = held;
                }
                Err(e)
            }
        }
    }

    fn retune(&mut self, values: &[f64]) -> Result<(), String> {
        self.controller.retune(parameters(values)?)?;
        self.tuning = self.tuning.wrapping_add(1);
        Ok(())
    }

    fn save_state(&self) -> ControllerState {
        ControllerState {
            controller: self.controller,
            next_sample: self.next_sample,
            time: self.time,
            held: self.held,
            served: self.served.map(|s| (s.sample, s.inputs)),
            delay: self.delay,
            current_inputs: self.current_inputs,
        }
    }

    fn restore_state(&mut self, state: &ControllerState) -> Result<(), String> {
        // The parameters come from the variable values; the saved controller must agree.
        if state.controller.params() != self.controller.params() {
            return Err("the saved controller's parameters differ from the parameter values".into());
        }
        if !state.time.is_finite() {
            return Err(format!("saved time {} is not finite", state.time));
        }
        state.controller.check_finite().map_err(|what| format!("saved {what} is not finite"))?;
        if state.delay.is_some() != self.delay.is_some() {
            return Err("the saved computation delay differs from the parameter computation_delay".into());
        }
        if !state.delay.is_none_or(|d| d.is_finite()) {
            return Err("saved predictor state is not finite".into());
        }
        if state.current_inputs.is_some() != self.current_inputs.is_some() {
            return Err("the saved input timing differs from the parameter input_timing".into());
        }
        self.controller = state.controller;
        self.next_sample = state.next_sample;
        self.time = state.time;
        self.held = state.held;
        self.delay = state.delay;
        self.current_inputs = state.current_inputs;
        self.served = state.served.map(|(sample, inputs)| Served {
            sample,
            inputs,
            tuning: self.tuning,
            evaluation: evaluate(&self.controller, self.sample_time(sample), &inputs),
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Quiet;
    impl Warn for Quiet {
        fn warn(&mut self, _: u32, _: &str) {}
    }

    const H: f64 = 0.004;

    #[test]
    fn the_declaration_binds_every_field() {
        // A field no variable writes would keep its start, and the two starts differ in every field.
        let over = |start| variables::typed_parameters_over(start, &START_VALUES).unwrap();
        assert_eq!(over(crate::parameters::zeroed()), over(crate::parameters::filled(1)));
        assert_eq!(ControllerSettings::default().law, ControllerParams::default());
    }

    #[test]
    fn the_integer_codes_are_refused_with_their_meanings() {
        let with = |var: Var, x: f64| {
            let mut values = START_VALUES;
            values[var.index()] = x;
            settings(&values).unwrap_err()
        };
        assert_eq!(with(Var::rfnn_learning_signal, 2.0), "rfnn_learning_signal = 2 must be 0 (e) or 1 (s)");
        assert_eq!(with(Var::bandwidth_cap, -1.0), "bandwidth_cap = -1 must be 0 (the gains as given) or 1 (capped by the sample period)");
        assert_eq!(with(Var::computation_delay, 2.0), "computation_delay = 2 must be 0 (none, direct feedthrough) or 1 (one sample, predicted)");
        assert_eq!(
            with(Var::input_timing, 3.0),
            "input_timing = 3 must be 0 (inputs set before doStep(t, h) are the values at t) or 1 (they are the plant's values at t + h: a master that steps the plant first)"
        );
        assert_eq!(with(Var::mode, 6.0), "mode = 6 must be 0 (SMC), 1 (SOB), 2 (SOB+RFNR), 3 (SMC+DOB), 4 (PID) or 5 (SOB+map)");
        assert_eq!(with(Var::reference, 2.0), "reference = 2 must be 0 (external inputs) or 1 (paper profile)");
        assert_eq!(with(Var::velocity_source, 3.0), "velocity_source = 3 must be 0 (qdot input), 1 (backward difference of q) or 2 (observer)");
        assert_eq!(with(Var::rfnn_seed, 0.5), "rfnn_seed = 0.5 is not an integer");
        assert_eq!(with(Var::mode, 1.5), "mode = 1.5 is not an integer");
    }

    /// The default controller (with `computation_delay` and `velocity_source`) after ten samples
    /// of a slow ramp.
    fn running(computation_delay: f64, velocity_source: f64) -> (FrictionController, Vec<f64>) {
        let mut values: Vec<f64> = VARIABLES.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        values[Var::computation_delay.index()] = computation_delay;
        values[Var::velocity_source.index()] = velocity_source;
        let mut model = FrictionController::new(&values, 0.0).unwrap();
        for k in 0..10 {
            values[Var::q.index()] = 1e-4 * k as f64;
            model.calculate_outputs(&mut values).unwrap();
            model.do_step(&values, k as f64 * H, H, &mut Quiet).unwrap();
        }
        (model, values)
    }

    fn state(model: &FrictionController) -> String {
        format!("{:?}", model.save_state())
    }

    /// Steps `model` and `twin` alike from `t` with `values`, except that `model` first takes a
    /// step with `bad` that fails; it must change nothing, so the two go on alike.
    fn fails_then_goes_on(model: &mut FrictionController, twin: &mut FrictionController, values: &[f64], bad: &[f64], t: f64, step: f64) -> String {
        let before = state(model);
        let error = model.do_step(bad, t, step, &mut Quiet).unwrap_err();
        assert_eq!(state(model), before, "{}", error.message);
        model.do_step(values, t, step, &mut Quiet).unwrap();
        twin.do_step(values, t, step, &mut Quiet).unwrap();
        assert_eq!(state(model), state(twin));
        error.message
    }

    /// A step whose sample makes a state non-finite (the RFNN memory, the observer's w) leaves
    /// the model as it was: with one sample or several, with the delay or without, with u read
    /// before (then the inputs changed, Jacobi-style) or not.
    #[test]
    fn a_failed_step_changes_nothing() {
        for computation_delay in [0.0, 1.0] {
            for samples in [1.0, 3.0] {
                for read_first in [false, true] {
                    for (q, qdot) in [(-1e306, 0.0), (1e306, 0.0), (0.0, 1e306)] {
                        let (mut model, mut values) = running(computation_delay, 0.0);
                        let (mut twin, _) = running(computation_delay, 0.0);
                        values[Var::q.index()] = 1e-3;
                        if read_first {
                            model.calculate_outputs(&mut values).unwrap();
                            twin.calculate_outputs(&mut values.clone()).unwrap();
                        }
                        let mut bad = values.clone();
                        bad[Var::q.index()] = q;
                        bad[Var::qdot.index()] = qdot;
                        let message = fails_then_goes_on(&mut model, &mut twin, &values, &bad, 10.0 * H, samples * H);
                        assert!(message.contains("became non-finite at t = 0.04 "), "{message}");
                    }
                }
            }
        }
    }

    /// The same when the sample that fails is not the step's first: a jump of q of about 1e151
    /// rad, and the observer's w overflows one sample later. Which jump does that depends on the
    /// law (the velocity observer's residual model, the delay's rules), so the first of a range
    /// of jumps that fails at the second sample is taken; one must. With the delay no finite jump
    /// of q makes a later sample fail any more (with the observer Phi is then taken at the
    /// reference velocity, docs/sampling.md; with the qdot input the jump fails at once), so this
    /// is the undelayed law; `a_failed_step_changes_nothing` covers the delay.
    #[test]
    fn a_step_failing_at_its_second_sample_changes_nothing() {
        for (computation_delay, velocity_source) in [(0.0, 2.0)] {
            let second = (0..3000).map(|i| 1e140 * 1.02f64.powi(i)).find(|&jump| {
                let (mut model, mut values) = running(computation_delay, velocity_source);
                values[Var::q.index()] = jump;
                model.do_step(&values, 10.0 * H, 5.0 * H, &mut Quiet).is_err_and(|e| {
                    e.message.contains("observer state w became non-finite at t = 0.044 ")
                })
            });
            let jump = second.expect("a jump of q that fails at the step's second sample");
            let (mut model, mut values) = running(computation_delay, velocity_source);
            let (mut twin, _) = running(computation_delay, velocity_source);
            values[Var::q.index()] = 1e-3;
            let mut bad = values.clone();
            bad[Var::q.index()] = jump;
            let message = fails_then_goes_on(&mut model, &mut twin, &values, &bad, 10.0 * H, 5.0 * H);
            assert!(message.contains("observer state w became non-finite at t = 0.044 "), "{message}");
        }
    }
}
