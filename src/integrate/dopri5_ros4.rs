//! Adaptive integrator that switches between DOPRI5 (explicit, order 5) where the system is not
//! stiff and the L-stable Rosenbrock method ROS4 (order 4) where it is.
//!
//! Hairer & Wanner, *Solving ODEs II*, sec. IV.2 (stiffness detection and switching, as in
//! dopri5.f) and IV.7 (ROS4). On the plant, stiffness comes from the bristle relaxation rate
//! |qdot|/g(qdot) (the z diagonal of the Jacobian): ~64 1/s on the paper's trajectory, where
//! DOPRI5 takes about one 4 ms step per call, and up to ~6e4 1/s in a runaway, where DOPRI5 would
//! be held at |h*lambda| <~ 3.3 (~320 evaluations per 4 ms call) and ROS4 takes about one.
//!
//! The choice is made per sub-step, from quantities at hand, so that nothing beyond
//! [`StepMemory`] needs saving (a restored run is bit-identical):
//! - at the start of each call, and after each ROS4 step, from the Jacobian at the current state:
//!   ROS4 if `max_i |J_ii| * h_next > 2.5` (the diagonal carries the bristle rate -|qdot|/g and the
//!   stick-phase damping; h_next the step about to be tried), DOPRI5 otherwise;
//! - after each DOPRI5 step, from Hairer's estimate |h*lambda| ~ h*|k7 - k6|/|x1 - y6| (free): ROS4
//!   for the next sub-step if it exceeds 3.25 at the next step.
//!
//! A DOPRI5 sub-step reuses its last stage (FSAL), a ROS4 sub-step needs f and J at its start.
//! Each call needs f and J at its start, under its own inputs. For a system whose Jacobian does
//! not depend on the inputs ([`OdeJacobian::JACOBIAN_IGNORES_INPUTS`], the plant), the last stage
//! of a call that ends with DOPRI5 is evaluated with J (one `exp` for both), and a call that
//! starts there takes J as it is and f from that stage through
//! [`OdeSystem::derivative_from_earlier`] (the plant only re-adds the new torque): the same
//! values, bit for bit, as evaluating both afresh, at about a fifth of the cost. Otherwise each
//! call evaluates f and J together at its start. The step-size controller is an I controller:
//! `h_new = h*0.9*err^(-1/q)` with q = 5 after a DOPRI5 step and q = 4 after a ROS4 step
//! (square roots only), the ratio clipped to [0.2, 5].

use nalgebra::SMatrix;

use super::call_progress::CallProgress;
use super::dormand_prince::{dopri5_step, starting_step};
use super::rosenbrock::ros4_step;
use super::{IntegrationError, OdeJacobian, StepMemory, StepStats};
use crate::finite::all_finite;

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 5.0;
/// DOPRI5's controller hits MAX_FACTOR for errors below (SAFETY/MAX_FACTOR)^5: no powf there.
const DOPRI5_SATURATION_ERROR: f64 = 1.889_568e-4;
/// ROS4 is used where `max|J_ii| * h` exceeds this.
const STIFF_JACOBIAN_DIAGONAL: f64 = 2.5;
/// DOPRI5 hands over to ROS4 where its own estimate of |h*lambda| exceeds this (dopri5.f).
const STIFF_DOPRI5_ESTIMATE: f64 = 3.25;

/// DOPRI5 / ROS4 switching integrator; see the module documentation.
#[derive(Clone, Debug)]
pub struct Dopri5Ros4<const N: usize> {
    tolerance: f64,
    scale: [f64; N],
    suggested_step: Option<f64>,
    /// Error norm of the last accepted step (part of [`StepMemory`]; the I controller does not
    /// read it).
    previous_error: f64,
    /// Upper bound on attempted sub-steps in one [`advance`](Self::advance) call.
    pub max_steps_per_call: u64,
    stats: StepStats,
    jacobian_evaluations: u64,
    stiff_steps: u64,
    /// The end of the last call, when its last sub-step was DOPRI5 and J ignores the inputs.
    carry: Option<Carry<N>>,
}

/// The state a call ended at, f there under that call's inputs (its FSAL stage) and J there.
#[derive(Clone, Copy, Debug)]
struct Carry<const N: usize> {
    state: [f64; N],
    slope: [f64; N],
    jacobian: SMatrix<f64, N, N>,
}

enum Trial<const N: usize> {
    /// Accepted or rejected by the caller on `error`.
    Explicit { new_x: [f64; N], k7: [f64; N], error: f64, stiffness_squared: f64 },
    Rosenbrock { new_x: [f64; N], error: f64 },
    /// A stage was not finite or the matrix singular.
    Failed,
}

impl<const N: usize> Dopri5Ros4<N> {
    /// `tolerance`: local error tolerance; the error of component i is measured against
    /// `tolerance*(scale[i] + |x_i|)` (max over the components, |x_i| the larger of the values at
    /// the start and the end of the sub-step), as for the tests' `Dopri5`.
    ///
    /// Panics unless `tolerance` is finite and > 0 and every `scale[i]` is finite and > 0.
    pub fn new(tolerance: f64, scale: [f64; N]) -> Self {
        Self::try_new(tolerance, scale).unwrap_or_else(|message| panic!("{message}"))
    }

    /// [`new`](Self::new), with a message instead of a panic for a bad tolerance or scale.
    pub fn try_new(tolerance: f64, scale: [f64; N]) -> Result<Self, String> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(format!("tolerance = {tolerance} must be finite and > 0"));
        }
        check_scale(&scale)?;
        Ok(Dopri5Ros4 {
            tolerance,
            scale,
            suggested_step: None,
            previous_error: 1e-4,
            max_steps_per_call: 10_000_000,
            stats: StepStats::default(),
            jacobian_evaluations: 0,
            stiff_steps: 0,
            carry: None,
        })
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
        check_scale(&scale)?;
        self.scale = scale;
        // A new scale comes with a retuned system: nothing of the old one carries over.
        self.carry = None;
        Ok(())
    }

    /// The step the next sub-step will try (None after [`reset`](Self::reset)).
    pub fn suggested_step(&self) -> Option<f64> {
        self.suggested_step
    }

    /// Cumulative counters since construction or [`reset_stats`](Self::reset_stats);
    /// `evaluations` counts every evaluation of f, including those made with a Jacobian.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Jacobian evaluations since construction or [`reset_stats`](Self::reset_stats) (not part
    /// of [`StepMemory`]).
    pub fn jacobian_evaluations(&self) -> u64 {
        self.jacobian_evaluations
    }

    /// Sub-steps (accepted or rejected) taken with ROS4 since construction or
    /// [`reset_stats`](Self::reset_stats) (not part of [`StepMemory`]).
    pub fn stiff_steps(&self) -> u64 {
        self.stiff_steps
    }

    pub fn reset_stats(&mut self) {
        self.stats = StepStats::default();
        self.jacobian_evaluations = 0;
        self.stiff_steps = 0;
    }

    /// Forget the suggested step and the controller memory (new simulation). Keeps the stats.
    pub fn reset(&mut self) {
        self.suggested_step = None;
        self.previous_error = 1e-4;
        self.carry = None;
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
        // f and J at the restored state are evaluated afresh: bit for bit what a carry gives.
        self.carry = None;
        Ok(())
    }

    /// Advance x by exactly `h` (> 0) with adaptive sub-steps; the last one is clipped to land
    /// on `h`. `h == 0` does nothing. On error x is left unchanged.
    pub fn advance<S: OdeJacobian<N>>(&mut self, system: &S, x: &mut [f64; N], h: f64) -> Result<(), IntegrationError> {
        let Some(mut progress) = CallProgress::start(x, h, self.max_steps_per_call)? else {
            return Ok(());
        };

        let mut state = *x;
        // f and J at the start, under this call's inputs: from the last call's end if it is here.
        let (mut slope, mut jacobian) = match &self.carry {
            Some(carry) if same_bits(&carry.state, &state) => {
                let slope = system.derivative_from_earlier(&state, &carry.slope);
                if !all_finite(&slope) {
                    return Err(IntegrationError::NonFinite);
                }
                (slope, carry.jacobian)
            }
            _ => self.evaluate_with_jacobian(system, &state)?,
        };
        let mut have_jacobian = true;
        let mut proposed = match self.suggested_step {
            Some(step) => step,
            None => starting_step(system, &state, &slope, h, self.tolerance, &self.scale, &mut self.stats)?,
        };
        let mut stiff = stiffness_of(&jacobian) * proposed.min(h) > STIFF_JACOBIAN_DIAGONAL;
        let mut ending = None;

        let mut rejected_since_accept = false;
        loop {
            let (step, is_last) = progress.next_step(proposed)?;

            if stiff && !have_jacobian {
                (slope, jacobian) = self.evaluate_with_jacobian(system, &state)?;
                have_jacobian = true;
            }
            // J at the end of the call's last DOPRI5 stage, when the next call can start from it.
            let mut end_jacobian = None;
            let trial = if stiff {
                self.stiff_steps += 1;
                match ros4_step(system, &state, &slope, &jacobian, step, self.tolerance, &self.scale, &mut self.stats) {
                    Some(s) => Trial::Rosenbrock { new_x: s.new_x, error: s.error },
                    None => Trial::Failed,
                }
            } else {
                let carry_jacobian = is_last && S::JACOBIAN_IGNORES_INPUTS;
                let last_stage = |y: &[f64; N]| {
                    if carry_jacobian {
                        let (dx, j) = system.derivative_with_jacobian(y);
                        end_jacobian = Some(j);
                        dx
                    } else {
                        system.derivative(y)
                    }
                };
                let result = dopri5_step(system, &state, &slope, step, self.tolerance, &self.scale, &mut self.stats, last_stage);
                if end_jacobian.is_some() {
                    self.jacobian_evaluations += 1;
                    end_jacobian = end_jacobian.filter(|j| all_finite(j.as_slice()));
                }
                match result {
                    Some(s) => Trial::Explicit {
                        new_x: s.new_x,
                        k7: s.k7,
                        error: s.error,
                        stiffness_squared: s.stiffness_squared,
                    },
                    None => Trial::Failed,
                }
            };
            let (error, explicit) = match &trial {
                Trial::Explicit { error, .. } => (*error, true),
                Trial::Rosenbrock { error, .. } => (*error, false),
                Trial::Failed => (f64::INFINITY, !stiff),
            };

            if error <= 1.0 {
                self.stats.accepted_steps += 1;
                self.previous_error = error.max(1e-4);
                let next = next_step(step, proposed, error, explicit, rejected_since_accept);
                proposed = next;
                rejected_since_accept = false;
                progress.last_failure_nonfinite = false;
                match trial {
                    Trial::Explicit { new_x, k7, stiffness_squared, .. } => {
                        state = new_x;
                        slope = k7;
                        have_jacobian = false;
                        let ratio = next / step;
                        stiff = stiffness_squared * ratio * ratio > STIFF_DOPRI5_ESTIMATE * STIFF_DOPRI5_ESTIMATE;
                        if is_last {
                            ending = end_jacobian.map(|jacobian| Carry { state, slope, jacobian });
                        }
                    }
                    Trial::Rosenbrock { new_x, .. } => state = new_x,
                    Trial::Failed => unreachable!("a failed trial has an infinite error"),
                }
                if is_last {
                    break;
                }
                progress.elapsed += step;
                if !explicit {
                    (slope, jacobian) = self.evaluate_with_jacobian(system, &state)?;
                    have_jacobian = true;
                    stiff = stiffness_of(&jacobian) * proposed.min(progress.remaining()) > STIFF_JACOBIAN_DIAGONAL;
                }
            } else {
                self.stats.rejected_steps += 1;
                let factor = match trial {
                    Trial::Failed => {
                        progress.last_failure_nonfinite = true;
                        MIN_FACTOR
                    }
                    Trial::Explicit { stiffness_squared, .. } => {
                        progress.last_failure_nonfinite = false;
                        // Rejected because the step is beyond DOPRI5's stability: go implicit.
                        if stiffness_squared > STIFF_DOPRI5_ESTIMATE * STIFF_DOPRI5_ESTIMATE {
                            stiff = true;
                        }
                        step_factor(error, true).min(1.0)
                    }
                    Trial::Rosenbrock { .. } => {
                        progress.last_failure_nonfinite = false;
                        step_factor(error, false).min(1.0)
                    }
                };
                proposed = step * factor;
                rejected_since_accept = true;
            }
        }

        self.suggested_step = Some(proposed);
        self.carry = ending;
        *x = state;
        Ok(())
    }

    /// f at the end of the last call, if that is `x` and was carried: its FSAL stage, under that
    /// call's inputs (for [`OdeSystem::derivative_from_earlier`]).
    pub fn carried_slope(&self, x: &[f64; N]) -> Option<&[f64; N]> {
        self.carry.as_ref().filter(|carry| same_bits(&carry.state, x)).map(|carry| &carry.slope)
    }

    fn evaluate_with_jacobian<S: OdeJacobian<N>>(
        &mut self,
        system: &S,
        x: &[f64; N],
    ) -> Result<([f64; N], SMatrix<f64, N, N>), IntegrationError> {
        self.stats.evaluations += 1;
        self.jacobian_evaluations += 1;
        let (dx, jacobian) = system.derivative_with_jacobian(x);
        if all_finite(&dx) && all_finite(jacobian.as_slice()) {
            Ok((dx, jacobian))
        } else {
            Err(IntegrationError::NonFinite)
        }
    }
}

/// The step to propose after an accepted `step` of scaled error `error`: `step*factor` with
/// `factor = SAFETY*err^(-1/q)` in [MIN_FACTOR, MAX_FACTOR] (at most 1 right after a rejection).
/// A step shortened to land on the call's end (`step < proposed`) says little about the proposed
/// one, so the proposal is kept unless the factor raises it; whether it does is decided with
/// multiplications (`factor > proposed/step` iff `err < (SAFETY*step/proposed)^q`), so the root is
/// only taken when it matters (the result is the same as always taking it).
#[inline]
fn next_step(step: f64, proposed: f64, error: f64, explicit: bool, rejected_since_accept: bool) -> f64 {
    if step < proposed {
        if rejected_since_accept {
            return proposed;
        }
        let t = SAFETY * step / proposed;
        let t2 = t * t;
        let threshold = if explicit { t2 * t2 * t } else { t2 * t2 };
        if error >= threshold {
            return proposed;
        }
    }
    let mut factor = step_factor(error, explicit).min(MAX_FACTOR);
    if rejected_since_accept {
        factor = factor.min(1.0);
    }
    (step * factor).max(if step < proposed { proposed } else { 0.0 })
}

/// `SAFETY*err^(-1/q)`, at least MIN_FACTOR (the caller applies the upper bound): q = 5 after
/// DOPRI5 (powf only where the factor is not saturated anyway), q = 4 after ROS4 (two roots).
#[inline]
fn step_factor(error: f64, explicit: bool) -> f64 {
    let factor = if explicit {
        if error <= DOPRI5_SATURATION_ERROR {
            MAX_FACTOR
        } else {
            SAFETY * error.powf(-0.2)
        }
    } else {
        SAFETY / error.max(1e-300).sqrt().sqrt()
    };
    factor.max(MIN_FACTOR)
}

/// Stiffness indicator: the largest |J_ii| (the plant's bristle rate |qdot|/g sits on the z
/// diagonal). A system whose fast modes are off the diagonal is seen as non-stiff and integrated
/// by DOPRI5, whose own estimate then hands it to ROS4 where DOPRI5 is stability-limited.
#[inline]
fn stiffness_of<const N: usize>(jacobian: &SMatrix<f64, N, N>) -> f64 {
    (0..N).map(|i| jacobian[(i, i)].abs()).fold(0.0, f64::max)
}

fn same_bits<const N: usize>(a: &[f64; N], b: &[f64; N]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn check_scale<const N: usize>(scale: &[f64; N]) -> Result<(), String> {
    for (i, s) in scale.iter().enumerate() {
        if !(s.is_finite() && *s > 0.0) {
            return Err(format!("scale[{i}] = {s} must be finite and > 0"));
        }
    }
    Ok(())
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::OdeSystem;

    /// x' = A*(x - x_eq).
    struct Linear2 {
        a: [[f64; 2]; 2],
        equilibrium: [f64; 2],
    }
    impl OdeSystem<2> for Linear2 {
        fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
            let d = [x[0] - self.equilibrium[0], x[1] - self.equilibrium[1]];
            [self.a[0][0] * d[0] + self.a[0][1] * d[1], self.a[1][0] * d[0] + self.a[1][1] * d[1]]
        }
    }
    impl OdeJacobian<2> for Linear2 {
        fn jacobian(&self, _x: &[f64; 2]) -> SMatrix<f64, 2, 2> {
            SMatrix::<f64, 2, 2>::new(self.a[0][0], self.a[0][1], self.a[1][0], self.a[1][1])
        }
    }

    const OSCILLATOR: Linear2 = Linear2 { a: [[0.0, 1.0], [-1.0, 0.0]], equilibrium: [0.0, 0.0] };

    #[test]
    fn a_non_stiff_system_is_integrated_by_dopri5_alone() {
        let mut solver = Dopri5Ros4::new(1e-10, [1.0, 1.0]);
        let mut x = [1.0, 0.0];
        for n in 1..=1000 {
            solver.advance(&OSCILLATOR, &mut x, 0.01).unwrap();
            let t = n as f64 * 0.01;
            assert!((x[0] - t.cos()).abs() < 1e-8 && (x[1] + t.sin()).abs() < 1e-8, "t = {t}: {x:?}");
        }
        assert_eq!(solver.stiff_steps(), 0);
        assert_eq!(solver.jacobian_evaluations(), 1000); // one with the fresh f of each call
    }

    #[test]
    fn a_stiff_system_is_handed_to_ros4_and_takes_few_steps() {
        // x' = -1e5*(x - 1), y' = -y: DOPRI5 would need ~1.5e4 steps per 0.05 s call.
        let system = Linear2 { a: [[-1e5, 0.0], [0.0, -1.0]], equilibrium: [1.0, 0.0] };
        let mut solver = Dopri5Ros4::new(1e-10, [1.0, 1.0]);
        let mut x = [0.0, 1.0];
        for _ in 0..20 {
            solver.advance(&system, &mut x, 0.05).unwrap();
        }
        assert!((x[0] - 1.0).abs() < 1e-10, "{x:?}");
        assert!((x[1] - (-1.0f64).exp()).abs() < 1e-9, "{x:?}");
        let stats = solver.stats();
        assert!(solver.stiff_steps() > 0);
        assert!(stats.evaluations < 2000, "{stats:?}");
    }

    #[test]
    fn lands_exactly_on_the_call_length_and_refuses_bad_input_unchanged() {
        use crate::integrate::Clock;
        let mut solver = Dopri5Ros4::new(1e-10, [1.0]);
        let mut y = [0.0];
        for _ in 0..1000 {
            solver.advance(&Clock, &mut y, 0.004).unwrap();
        }
        assert!((y[0] - 4.0).abs() <= 1e-12, "{y:?}");
        let mut bad = [f64::NAN];
        assert_eq!(solver.advance(&Clock, &mut bad, 1.0), Err(IntegrationError::NonFinite));
        let mut x = [1.0];
        assert_eq!(solver.advance(&Clock, &mut x, -1.0), Err(IntegrationError::StepSizeUnderflow));
        assert_eq!(x, [1.0]);

        struct Blowup;
        impl OdeSystem<1> for Blowup {
            fn derivative(&self, x: &[f64; 1]) -> [f64; 1] {
                [x[0] * x[0]] // 1/(1 - t): infinite at t = 1
            }
        }
        impl OdeJacobian<1> for Blowup {
            fn jacobian(&self, x: &[f64; 1]) -> SMatrix<f64, 1, 1> {
                SMatrix::<f64, 1, 1>::new(2.0 * x[0])
            }
        }
        let result = solver.advance(&Blowup, &mut x, 2.0);
        assert!(
            matches!(result, Err(IntegrationError::StepSizeUnderflow | IntegrationError::NonFinite | IntegrationError::TooManySteps)),
            "{result:?}"
        );
        assert_eq!(x, [1.0]);
    }

    #[test]
    fn a_restored_memory_continues_bit_identically() {
        let system = Linear2 { a: [[-3e4, 100.0], [0.0, -0.5]], equilibrium: [0.2, 0.0] };
        let mut solver = Dopri5Ros4::new(1e-10, [1.0, 1.0]);
        let mut x = [0.0, 1.0];
        for _ in 0..10 {
            solver.advance(&system, &mut x, 0.004).unwrap();
        }
        let (saved_memory, saved_x) = (solver.memory(), x);
        let mut straight = x;
        for _ in 0..10 {
            solver.advance(&system, &mut straight, 0.004).unwrap();
        }
        let mut restored = Dopri5Ros4::new(1e-10, [1.0, 1.0]);
        restored.set_memory(saved_memory).unwrap();
        let mut again = saved_x;
        for _ in 0..10 {
            restored.advance(&system, &mut again, 0.004).unwrap();
        }
        assert_eq!(again, straight);
        assert_eq!(restored.stats(), solver.stats());
        let bad = StepMemory { suggested_step: Some(f64::NAN), ..saved_memory };
        assert!(restored.set_memory(bad).is_err());
    }

    #[test]
    fn set_scale_refuses_a_bad_scale_and_keeps_the_old_one() {
        let mut solver = Dopri5Ros4::new(1e-10, [1.0, 2.0]);
        assert!(solver.set_scale([1.0, 0.0]).unwrap_err().contains("scale[1]"));
        assert!(solver.set_scale([f64::INFINITY, 1.0]).is_err());
        assert_eq!(solver.scale(), [1.0, 2.0]);
        solver.set_scale([0.5, 0.25]).unwrap();
        assert_eq!(solver.scale(), [0.5, 0.25]);
    }
}
