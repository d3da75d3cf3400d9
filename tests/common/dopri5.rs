//! Adaptive Dormand-Prince 5(4) integrator (DOPRI5) for small fixed-size systems.
//!
//! Hairer, Nørsett & Wanner, *Solving ODEs I*, sec. II.4-5: the 5th-order solution is propagated
//! (local extrapolation), the embedded 4th-order one only estimates the error; the last stage is
//! the first of the next step (FSAL); the step size follows a PI controller (sec. IV.2).
//! No heap allocation: every buffer is a `[f64; N]` on the stack.
//!
//! Stiff components: the plant's z equation relaxes at |qdot|/g(qdot), up to ~6e4 1/s in a runaway
//! of the paper's set and ~1e5 1/s for the Canudas de Wit set. There the step is bounded by the
//! stability region (|h*lambda| <~ 3.3) rather than by accuracy, and the controller settles at that
//! bound with ~2 % rejections: ~320 evaluations per 4 ms call at 57 rad/s, at any tolerance. No
//! stiffness switching is done here (tests/plant_accuracy.rs checks stability and accuracy
//! there); [`Dopri5Ros4`](frictionfmu::integrate::dopri5_ros4::Dopri5Ros4) switches to an L-stable Rosenbrock method
//! where the system is stiff, with the same DOPRI5 step elsewhere.
//!
//! The system may change between [`Dopri5::advance`] calls (a co-simulation master sets the
//! inputs), so each call evaluates its first derivative afresh; only the suggested step carries over.
//!
//! Test and benchmark code only (not compiled into the FMUs): the reference that the plant FMU's
//! [`Dopri5Ros4`](frictionfmu::integrate::dopri5_ros4::Dopri5Ros4) is compared with. Its tests
//! are in tests/dopri5.rs.

use frictionfmu::finite::all_finite;
use frictionfmu::integrate::call_progress::CallProgress;
use frictionfmu::integrate::dormand_prince::{dopri5_step, starting_step};
use frictionfmu::integrate::{IntegrationError, OdeSystem, StepMemory, StepStats};

// Step-size controller (Hairer's DOPRI5 defaults): h_new = h*SAFETY*err^-ALPHA*err_prev^BETA,
// the ratio clipped to [MIN_FACTOR, MAX_FACTOR].
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;
const MIN_FACTOR: f64 = 0.1;
const MAX_FACTOR: f64 = 5.0;

/// Adaptive DOPRI5 with FSAL within a call and a PI step-size controller.
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    tolerance: f64,
    scale: [f64; N],
    /// Step proposed by the controller for the next sub-step; `None` before the first step.
    suggested_step: Option<f64>,
    /// Error norm of the last accepted step (the I part of the PI controller).
    previous_error: f64,
    /// Upper bound on attempted sub-steps in one [`advance`](Self::advance) call.
    pub max_steps_per_call: u64,
    stats: StepStats,
}

impl<const N: usize> Dopri5<N> {
    /// `tolerance`: local error tolerance; the error of component i is measured against
    /// `tolerance*(scale[i] + |x_i|)` (max over the components, |x_i| the larger of the values at
    /// the start and the end of the sub-step).
    ///
    /// Panics unless `tolerance` is finite and > 0 and every `scale[i]` is finite and > 0.
    pub fn new(tolerance: f64, scale: [f64; N]) -> Self {
        assert!(
            tolerance.is_finite() && tolerance > 0.0,
            "tolerance = {tolerance} must be finite and > 0"
        );
        for (i, s) in scale.iter().enumerate() {
            assert!(
                s.is_finite() && *s > 0.0,
                "scale[{i}] = {s} must be finite and > 0"
            );
        }
        Dopri5 {
            tolerance,
            scale,
            suggested_step: None,
            previous_error: 1e-4,
            max_steps_per_call: 10_000_000,
            stats: StepStats::default(),
        }
    }

    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    pub fn scale(&self) -> [f64; N] {
        self.scale
    }

    /// Changes the error scale (e.g. after a friction parameter is retuned); refuses a scale
    /// that is not finite and > 0 in every component, keeping the old one.
    pub fn set_scale(&mut self, scale: [f64; N]) -> Result<(), String> {
        for (i, s) in scale.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(format!("scale[{i}] = {s} must be finite and > 0"));
            }
        }
        self.scale = scale;
        Ok(())
    }

    /// The step the next sub-step will try (None after [`reset`](Self::reset)).
    pub fn suggested_step(&self) -> Option<f64> {
        self.suggested_step
    }

    /// Cumulative counters since construction or [`reset_stats`](Self::reset_stats).
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    pub fn reset_stats(&mut self) {
        self.stats = StepStats::default();
    }

    /// Forget the suggested step and the controller memory (new simulation). Keeps the stats.
    pub fn reset(&mut self) {
        self.suggested_step = None;
        self.previous_error = 1e-4;
    }

    /// What carries over from one call to the next; with it restored, a continuation is
    /// bit-identical to an uninterrupted run (FMU state save/restore).
    pub fn memory(&self) -> StepMemory {
        StepMemory { suggested_step: self.suggested_step, previous_error: self.previous_error, stats: self.stats }
    }

    /// Restores [`memory`](Self::memory); refuses values the step controller could not have made.
    pub fn set_memory(&mut self, memory: StepMemory) -> Result<(), String> {
        memory.validate()?;
        self.suggested_step = memory.suggested_step;
        self.previous_error = memory.previous_error;
        self.stats = memory.stats;
        Ok(())
    }

    /// Advance x by exactly `h` (> 0) with adaptive sub-steps. The suggested step is kept across
    /// calls (so a 4 ms call in smooth conditions usually takes one or two sub-steps); the last
    /// sub-step is clipped to land on `h`. `h == 0` does nothing. On error x is left unchanged.
    pub fn advance<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        x: &mut [f64; N],
        h: f64,
    ) -> Result<(), IntegrationError> {
        let Some(mut progress) = CallProgress::start(x, h, self.max_steps_per_call)? else {
            return Ok(());
        };

        let mut state = *x;
        // Fresh k1: the inputs inside `system` may differ from the previous call.
        let mut k1 = self.evaluate(system, &state)?;
        let mut proposed = match self.suggested_step {
            Some(step) => step,
            None => self.initial_step(system, &state, &k1, h)?,
        };

        let mut rejected_since_accept = false;

        loop {
            let (step, is_last) = progress.next_step(proposed)?;
            let trial = self.try_step(system, &state, &k1, step);
            match trial {
                Some((new_state, k7, error)) if error <= 1.0 => {
                    self.stats.accepted_steps += 1;
                    let mut factor =
                        SAFETY * error.max(1e-300).powf(-ALPHA) * self.previous_error.powf(BETA);
                    factor = factor.clamp(MIN_FACTOR, MAX_FACTOR);
                    if rejected_since_accept {
                        factor = factor.min(1.0);
                    }
                    self.previous_error = error.max(1e-4);
                    let mut next = step * factor;
                    if step < proposed {
                        // The step was shortened to meet `h`: its error says little about
                        // the step the controller had proposed.
                        next = next.max(proposed);
                    }
                    proposed = next;
                    state = new_state;
                    k1 = k7;
                    rejected_since_accept = false;
                    progress.last_failure_nonfinite = false;
                    if is_last {
                        break;
                    }
                    progress.elapsed += step;
                }
                rejected => {
                    self.stats.rejected_steps += 1;
                    let factor = match rejected {
                        Some((_, _, error)) => {
                            progress.last_failure_nonfinite = false;
                            (SAFETY * error.powf(-ALPHA)).clamp(MIN_FACTOR, 1.0)
                        }
                        None => {
                            progress.last_failure_nonfinite = true;
                            MIN_FACTOR
                        }
                    };
                    proposed = step * factor;
                    rejected_since_accept = true;
                }
            }
        }

        self.suggested_step = Some(proposed);
        *x = state;
        Ok(())
    }

    fn evaluate<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        x: &[f64; N],
    ) -> Result<[f64; N], IntegrationError> {
        self.stats.evaluations += 1;
        let dx = system.derivative(x);
        if all_finite(&dx) {
            Ok(dx)
        } else {
            Err(IntegrationError::NonFinite)
        }
    }

    /// One DOPRI5 step (see [`dopri5_step`]); `None` if a stage is not finite.
    fn try_step<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        x: &[f64; N],
        k1: &[f64; N],
        step: f64,
    ) -> Option<([f64; N], [f64; N], f64)> {
        dopri5_step(system, x, k1, step, self.tolerance, &self.scale, &mut self.stats, |y| system.derivative(y))
            .map(|s| (s.new_x, s.k7, s.error))
    }

    /// Starting step (see [`starting_step`]), at most `h`.
    fn initial_step<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        x: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> Result<f64, IntegrationError> {
        starting_step(system, x, k1, h, self.tolerance, &self.scale, &mut self.stats)
    }
}
