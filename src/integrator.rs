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
//! there); [`Dopri5Ros4`](crate::dopri5_ros4::Dopri5Ros4) switches to an L-stable Rosenbrock method
//! where the system is stiff, with the same DOPRI5 step elsewhere.
//!
//! The system may change between [`Dopri5::advance`] calls (a co-simulation master sets the
//! inputs), so each call evaluates its first derivative afresh; only the suggested step carries over.

/// Right-hand side of an autonomous ODE x' = f(x) (inputs are held constant over a call).
pub trait OdeSystem<const N: usize> {
    fn derivative(&self, x: &[f64; N]) -> [f64; N];

    /// f(x), given `earlier` = f(x) as evaluated at the same x by an earlier system (the previous
    /// call's, whose inputs may differ). Bit for bit equal to [`derivative`](Self::derivative);
    /// systems whose inputs enter simply override it to skip the state-dependent work (the plant
    /// re-uses zdot and with it the Stribeck curve's `exp`).
    fn derivative_from_earlier(&self, x: &[f64; N], _earlier: &[f64; N]) -> [f64; N] {
        self.derivative(x)
    }
}

/// An [`OdeSystem`] that also gives its Jacobian `df/dx`, for linearly implicit methods
/// ([`ros4_step`](crate::rosenbrock::ros4_step), [`Dopri5Ros4`](crate::dopri5_ros4::Dopri5Ros4)).
pub trait OdeJacobian<const N: usize>: OdeSystem<N> {
    fn jacobian(&self, x: &[f64; N]) -> nalgebra::SMatrix<f64, N, N>;

    /// Both at one point; override when they share work (the plant's share one `exp`). The
    /// derivative must be [`OdeSystem::derivative`]'s bit for bit.
    fn derivative_with_jacobian(&self, x: &[f64; N]) -> ([f64; N], nalgebra::SMatrix<f64, N, N>) {
        (self.derivative(x), self.jacobian(x))
    }

    /// The Jacobian does not depend on what may change between integration calls (the inputs):
    /// J at the end of one call serves as J at the start of the next. The plant's torque enters
    /// additively, so its state Jacobian is a function of the state alone.
    const JACOBIAN_IGNORES_INPUTS: bool = false;
}

/// Why [`Dopri5::advance`] failed. The state is left unchanged in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The state or its derivative is not finite (NaN or infinite), or `h` is NaN.
    NonFinite,
    /// The step size needed to meet the tolerance fell below `1e-14*h` (or `h` < 0).
    StepSizeUnderflow,
    /// More than [`Dopri5::max_steps_per_call`] sub-steps were attempted within one call.
    TooManySteps,
}

impl core::fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            IntegrationError::NonFinite => "state or derivative not finite",
            IntegrationError::StepSizeUnderflow => "step size underflow",
            IntegrationError::TooManySteps => "too many integration steps in one call",
        })
    }
}

impl std::error::Error for IntegrationError {}

/// The integrator's state between calls (see [`Dopri5::memory`]).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct StepMemory {
    pub suggested_step: Option<f64>,
    pub previous_error: f64,
    pub stats: StepStats,
}

/// Cumulative work counters (for benchmarks and tests).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Sub-steps whose error estimate met the tolerance.
    pub accepted_steps: u64,
    /// Sub-steps that were retried with a smaller step.
    pub rejected_steps: u64,
    /// Calls of [`OdeSystem::derivative`].
    pub evaluations: u64,
}

// Butcher tableau of Dormand & Prince (1980); the nodes c_i are not needed (autonomous system).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (= row 7 of the tableau, hence FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Step-size controller (Hairer's DOPRI5 defaults): h_new = h*SAFETY*err^-ALPHA*err_prev^BETA,
// the ratio clipped to [MIN_FACTOR, MAX_FACTOR].
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;
const MIN_FACTOR: f64 = 0.1;
const MAX_FACTOR: f64 = 5.0;
/// Smallest sub-step, relative to the call length `h`.
const MIN_RELATIVE_STEP: f64 = 1e-14;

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
        if let Some(h) = memory.suggested_step {
            if !(h.is_finite() && h > 0.0) {
                return Err(format!("integrator suggested step {h} must be finite and > 0"));
            }
        }
        if !(memory.previous_error.is_finite() && memory.previous_error > 0.0) {
            return Err(format!("integrator error memory {} must be finite and > 0", memory.previous_error));
        }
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

/// The result of one DOPRI5 step.
pub(crate) struct Dopri5Step<const N: usize> {
    /// The 5th-order solution.
    pub new_x: [f64; N],
    /// f(new_x): the first stage of the next step (FSAL).
    pub k7: [f64; N],
    /// Scaled error norm (max over the components of |estimate_i|/(tolerance*(scale_i + |x_i|))).
    pub error: f64,
    /// Hairer's stiffness estimate `|h*lambda|^2 ~ h^2*|k7 - k6|^2/|new_x - y6|^2` (stages 6 and 7
    /// are both at c = 1; *Solving ODEs II*, sec. IV.2, eq. 2.11; dopri5.f): the step is
    /// stability-limited where it exceeds 3.25^2.
    pub stiffness_squared: f64,
}

/// One DOPRI5 step of size `step` from `x` with `k1 = f(x)`; `None` if a stage is not finite
/// (the caller shrinks the step). `last_stage` evaluates f at the new point (`system.derivative`
/// bit for bit). Evaluations are counted in `stats`.
#[inline]
pub(crate) fn dopri5_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &[f64; N],
    k1: &[f64; N],
    step: f64,
    tolerance: f64,
    scale: &[f64; N],
    stats: &mut StepStats,
    last_stage: impl FnOnce(&[f64; N]) -> [f64; N],
) -> Option<Dopri5Step<N>> {
    let h = step;
    let mut evaluate = |y: &[f64; N]| {
        stats.evaluations += 1;
        system.derivative(y)
    };
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i] + h * (A21 * k1[i]);
    }
    let k2 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
    }
    let k3 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    }
    let k4 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    }
    let k5 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    }
    let y6 = y;
    let k6 = evaluate(&y6);
    let mut new_x = [0.0; N];
    for i in 0..N {
        new_x[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    }
    // f(new_x), by the caller's function (which may also take J there); counted like the others.
    stats.evaluations += 1;
    let k7 = last_stage(&new_x);
    // One check of every stage and the solution, at the end: a non-finite stage makes the
    // later ones meaningless but harmless (plain arithmetic), and the step is refused all the same.
    if !all_finite([k2, k3, k4, k5, k6, k7, new_x].as_flattened()) {
        return None;
    }

    let mut error: f64 = 0.0;
    let (mut slope_change, mut point_change) = (0.0, 0.0);
    for i in 0..N {
        let estimate = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let allowed = tolerance * (scale[i] + x[i].abs().max(new_x[i].abs()));
        error = error.max(estimate.abs() / allowed);
        slope_change += (k7[i] - k6[i]) * (k7[i] - k6[i]);
        point_change += (new_x[i] - y6[i]) * (new_x[i] - y6[i]);
    }
    let stiffness_squared = if point_change > 0.0 { h * h * slope_change / point_change } else { 0.0 };
    error.is_finite().then_some(Dopri5Step { new_x, k7, error, stiffness_squared })
}

/// Starting step (Hairer, *Solving ODEs I*, sec. II.4, "starting step size"), at most `h`, from
/// `x` with `k1 = f(x)`; costs one evaluation of f (counted in `stats`). Shared by the
/// integrators of this crate.
pub(crate) fn starting_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &[f64; N],
    k1: &[f64; N],
    h: f64,
    tolerance: f64,
    scale: &[f64; N],
    stats: &mut StepStats,
) -> Result<f64, IntegrationError> {
    let weight = |i: usize| tolerance * (scale[i] + x[i].abs());
    let norm = |v: &[f64; N]| (0..N).map(|i| (v[i] / weight(i)).abs()).fold(0.0, f64::max);
    let state_norm = norm(x);
    let slope_norm = norm(k1);
    let mut step = if state_norm < 1e-5 || slope_norm < 1e-5 {
        1e-6 * h
    } else {
        0.01 * state_norm / slope_norm
    };
    step = step.min(h);
    let mut probe = *x;
    for i in 0..N {
        probe[i] += step * k1[i];
    }
    stats.evaluations += 1;
    let k_probe = system.derivative(&probe);
    if !all_finite(&k_probe) {
        return Err(IntegrationError::NonFinite);
    }
    let mut difference = [0.0; N];
    for i in 0..N {
        difference[i] = k_probe[i] - k1[i];
    }
    let curvature = norm(&difference) / step;
    let largest = curvature.max(slope_norm);
    let order_based = if largest <= 1e-15 {
        (1e-3 * step).max(1e-6 * h)
    } else {
        (0.01 / largest).powf(0.2)
    };
    Ok((100.0 * step).min(order_based).min(h))
}

pub(crate) use crate::finite::all_finite;

/// One call of an adaptive integrator over `[0, h]`: where it stands, how many sub-steps it
/// tried, why the last one failed. Shared by [`Dopri5`] and
/// [`Dopri5Ros4`](crate::dopri5_ros4::Dopri5Ros4).
pub(crate) struct CallProgress {
    h: f64,
    /// Time covered by the accepted sub-steps.
    pub elapsed: f64,
    min_step: f64,
    attempts: u64,
    max_attempts: u64,
    /// The last rejection came from a non-finite trial (reported as NonFinite on underflow).
    pub last_failure_nonfinite: bool,
}

impl CallProgress {
    /// Checks the call's arguments; `None` when there is nothing to do (h == 0).
    pub(crate) fn start<const N: usize>(x: &[f64; N], h: f64, max_attempts: u64) -> Result<Option<Self>, IntegrationError> {
        if h.is_nan() || !all_finite(x) {
            return Err(IntegrationError::NonFinite);
        }
        if h < 0.0 {
            return Err(IntegrationError::StepSizeUnderflow);
        }
        if h == 0.0 {
            return Ok(None);
        }
        if h.is_infinite() {
            return Err(IntegrationError::TooManySteps);
        }
        Ok(Some(CallProgress {
            h,
            elapsed: 0.0,
            min_step: MIN_RELATIVE_STEP * h,
            attempts: 0,
            max_attempts,
            last_failure_nonfinite: false,
        }))
    }

    /// What is left of the call.
    pub(crate) fn remaining(&self) -> f64 {
        self.h - self.elapsed
    }

    /// The next sub-step for the `proposed` size, and whether it ends the call: stretched by up
    /// to 1 % to reach the end, the rest split in two rather than leaving a sliver. Refuses a
    /// step below the resolution of time and more than `max_attempts` tries.
    pub(crate) fn next_step(&mut self, proposed: f64) -> Result<(f64, bool), IntegrationError> {
        let remaining = self.remaining();
        let (step, is_last) = if proposed * 1.01 >= remaining {
            (remaining, true)
        } else if proposed * 2.0 > remaining {
            (0.5 * remaining, false)
        } else {
            (proposed, false)
        };
        if step < self.min_step {
            return Err(if self.last_failure_nonfinite {
                IntegrationError::NonFinite
            } else {
                IntegrationError::StepSizeUnderflow
            });
        }
        self.attempts += 1;
        if self.attempts > self.max_attempts {
            return Err(IntegrationError::TooManySteps);
        }
        Ok((step, is_last))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = lambda*x, complex lambda as a 2-D real system.
    struct Linear2 {
        a: [[f64; 2]; 2],
    }
    impl OdeSystem<2> for Linear2 {
        fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
            [
                self.a[0][0] * x[0] + self.a[0][1] * x[1],
                self.a[1][0] * x[0] + self.a[1][1] * x[1],
            ]
        }
    }

    #[test]
    fn harmonic_oscillator_matches_cos_sin() {
        let system = Linear2 {
            a: [[0.0, 1.0], [-1.0, 0.0]],
        };
        let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
        let mut x = [1.0, 0.0];
        let h = 0.01;
        for n in 1..=1000 {
            solver.advance(&system, &mut x, h).unwrap();
            let t = n as f64 * h;
            assert!((x[0] - t.cos()).abs() < 1e-8, "t = {t}: {x:?}");
            assert!((x[1] + t.sin()).abs() < 1e-8, "t = {t}: {x:?}");
        }
    }

    #[test]
    fn fifth_order_convergence_on_a_fixed_step() {
        // With a huge tolerance no step is rejected and every call is one step of length h:
        // the global error must fall like h^5.
        let system = Linear2 {
            a: [[0.0, 1.0], [-1.0, 0.0]],
        };
        let error_at = |h: f64| {
            let mut solver = Dopri5::new(1e3, [1.0, 1.0]);
            let mut x = [1.0, 0.0];
            let n = (1.0 / h).round() as usize;
            for _ in 0..n {
                solver.advance(&system, &mut x, h).unwrap();
            }
            assert_eq!(solver.stats().accepted_steps, n as u64);
            (x[0] - 1f64.cos()).abs().max((x[1] + 1f64.sin()).abs())
        };
        let ratio = error_at(0.1) / error_at(0.05);
        assert!((25.0..40.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn stiff_decay_stays_stable_at_long_calls() {
        // x' = -1e5*(x - 1), y' = -y: the step is limited by stability, not accuracy.
        let system = Linear2 {
            a: [[-1e5, 0.0], [0.0, -1.0]],
        };
        struct Shifted(Linear2);
        impl OdeSystem<2> for Shifted {
            fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
                let d = self.0.derivative(&[x[0] - 1.0, x[1]]);
                [d[0], d[1]]
            }
        }
        let system = Shifted(system);
        let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
        let mut x = [0.0, 1.0];
        for _ in 0..20 {
            solver.advance(&system, &mut x, 0.05).unwrap();
        }
        assert!((x[0] - 1.0).abs() < 1e-10, "{x:?}");
        assert!((x[1] - (-1.0f64).exp()).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn lands_exactly_on_the_call_length() {
        // x' = 1: the state is the elapsed time, so any drift would show.
        struct Clock;
        impl OdeSystem<1> for Clock {
            fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
                [1.0]
            }
        }
        let mut solver = Dopri5::new(1e-10, [1.0]);
        let mut x = [0.0];
        solver.advance(&Clock, &mut x, 0.3).unwrap();
        assert!((x[0] - 0.3).abs() <= 4.0 * f64::EPSILON, "{x:?}"); // roundoff of the sum only
        let mut y = [0.0];
        for _ in 0..1000 {
            solver.advance(&Clock, &mut y, 0.004).unwrap();
        }
        assert!((y[0] - 4.0).abs() <= 1e-12, "{y:?}");
    }

    #[test]
    fn first_derivative_is_recomputed_each_call() {
        // x' = u with u changed between calls: FSAL across calls would use the stale u.
        struct Input(f64);
        impl OdeSystem<1> for Input {
            fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
                [self.0]
            }
        }
        let mut solver = Dopri5::new(1e-10, [1.0]);
        let mut x = [0.0];
        solver.advance(&Input(1.0), &mut x, 1.0).unwrap();
        solver.advance(&Input(-3.0), &mut x, 1.0).unwrap();
        assert!((x[0] + 2.0).abs() < 1e-14, "{x:?}");
    }

    #[test]
    fn errors_leave_the_state_unchanged() {
        struct Blowup;
        impl OdeSystem<1> for Blowup {
            fn derivative(&self, x: &[f64; 1]) -> [f64; 1] {
                [x[0] * x[0]] // x = 1/(1 - t): infinite at t = 1
            }
        }
        let mut solver = Dopri5::new(1e-10, [1.0]);
        let mut x = [1.0];
        let result = solver.advance(&Blowup, &mut x, 2.0);
        assert!(
            matches!(
                result,
                Err(IntegrationError::StepSizeUnderflow | IntegrationError::NonFinite)
            ),
            "{result:?}"
        );
        assert_eq!(x, [1.0]);

        struct NotANumber;
        impl OdeSystem<1> for NotANumber {
            fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
                [f64::NAN]
            }
        }
        assert_eq!(
            solver.advance(&NotANumber, &mut x, 1.0),
            Err(IntegrationError::NonFinite)
        );
        let mut bad = [f64::INFINITY];
        assert_eq!(
            solver.advance(&Clock1, &mut bad, 1.0),
            Err(IntegrationError::NonFinite)
        );

        let mut limited = Dopri5::new(1e-12, [1.0, 1.0]);
        limited.max_steps_per_call = 10;
        let oscillator = Linear2 {
            a: [[0.0, 1.0], [-1.0, 0.0]],
        };
        let mut y = [1.0, 0.0];
        assert_eq!(
            limited.advance(&oscillator, &mut y, 100.0),
            Err(IntegrationError::TooManySteps)
        );
        assert_eq!(y, [1.0, 0.0]);
    }

    struct Clock1;
    impl OdeSystem<1> for Clock1 {
        fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
            [1.0]
        }
    }

    #[test]
    fn smooth_calls_take_few_steps_once_warmed_up() {
        let system = Linear2 {
            a: [[0.0, 1.0], [-1.0, 0.0]],
        };
        let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
        let mut x = [1.0, 0.0];
        solver.advance(&system, &mut x, 0.004).unwrap();
        solver.reset_stats();
        for _ in 0..1000 {
            solver.advance(&system, &mut x, 0.004).unwrap();
        }
        let stats = solver.stats();
        assert_eq!(stats.rejected_steps, 0);
        assert!(stats.accepted_steps <= 2000, "{stats:?}");
    }
}
