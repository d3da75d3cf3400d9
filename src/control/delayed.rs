//! The controller with a one-sample computation delay (interface `computation_delay = 1`).
//!
//! A real digital controller reads the sensors at t_k and writes its command one sample later;
//! a Jacobi co-simulation master does the same to any controller. Here that delay is made part
//! of the controller, so that no output depends on an input at the same instant:
//!
//! - the command `u_k` that acts on `[t_k, t_k+1)` was computed at the previous sample;
//! - at t_k the controller takes the measurement (q_k, qdot_k) and
//!   1. advances every estimator (integral of e, observer w, U_hat, RFNN) exactly as without the
//!      delay: from the law evaluated at the *measured* sample, fed the *applied* torque u_k
//!      ([`FrictionController::commit`]); the observer's error dynamics hold for any applied u
//!      (docs/paper-notes.md, misprint 2), so the estimates stay those of the undelayed loop;
//!   2. predicts the shaft at t_k+1 under u_k with a measured disturbance
//!      ([`ShaftPredictor`], see its module for why the disturbance is measured, not modelled);
//!   3. evaluates the law at t_k+1 at the predicted state: that is u_k+1.
//!
//! The velocity of the measured sample is the one of `velocity_source` (the qdot input, a
//! difference of q or the observer of [`super::velocity`]); the predictor starts from it.
//!
//! The served outputs (u, e, s, z_hat, ...) are those of the law that produced u, at the
//! predicted state. With an external reference (`reference = 0`) the reference at t_k+1 is
//! extrapolated from its value, velocity and acceleration at t_k.

use super::controller::{ControlOutput, FrictionController};
use super::prediction::ShaftPredictor;
use super::reference::ReferenceSample;

/// The delayed controller's memory: the predictor and the command being applied.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ComputationDelay {
    predictor: ShaftPredictor,
    /// The outputs of the law whose u acts on the current sample interval.
    command: ControlOutput,
}

/// The external reference one sample ahead (constant acceleration).
fn extrapolate(reference: &ReferenceSample, h: f64) -> ReferenceSample {
    ReferenceSample {
        position: reference.position + h * reference.velocity + 0.5 * h * h * reference.acceleration,
        velocity: reference.velocity + h * reference.acceleration,
        acceleration: reference.acceleration,
    }
}

impl ComputationDelay {
    /// The delay at the start time `t0`: the first command is the law at `t0` from the
    /// measurement known at initialisation (`q0`, `qdot0`, the external reference then).
    pub fn new(controller: &FrictionController, t0: f64, q0: f64, qdot0: f64, external: &ReferenceSample) -> Self {
        let params = controller.params();
        ComputationDelay {
            predictor: ShaftPredictor::new(&params.nominal, params.sample_period),
            command: controller.control(t0, q0, qdot0, external),
        }
    }

    /// The outputs whose u acts now.
    pub fn command(&self) -> &ControlOutput {
        &self.command
    }

    /// One sample at `t` with the measurement (q, qdot) and reference inputs of that instant:
    /// advances `controller` and computes the command for `t_next`, which it returns. On error
    /// (a non-finite law or state) this predictor is unchanged and the message names what failed;
    /// so is `controller`, unless it was the law at the predicted state that failed, after the
    /// controller advanced (the caller then puts it back).
    pub fn sample(
        &mut self,
        controller: &mut FrictionController,
        t: f64,
        t_next: f64,
        q: f64,
        qdot: f64,
        external: &ReferenceSample,
    ) -> Result<ControlOutput, String> {
        let applied = self.command;
        let measured = controller.evaluate(t, q, qdot, external);
        controller.advance(t, &measured, applied.u, applied.u_unsaturated)?;
        let at_measurement = measured.output();
        // The model's disturbance d = Phi*z + T_d: only used before one has been measured.
        let model_disturbance = at_measurement.t_z_hat + at_measurement.t_d_hat + at_measurement.u_hat;
        let mut predictor = self.predictor;
        let predicted = predictor.predict(measured.position(), measured.velocity(), applied.u, model_disturbance);
        let h = t_next - t;
        let next = *controller
            .evaluate_at_state(t_next, predicted.position, predicted.velocity, &extrapolate(external, h))
            .output();
        if !(next.u.is_finite() && predictor.is_finite()) {
            return Err(format!(
                "the control law at the predicted state gave u = {:?} at t = {t_next:?} (q_hat = {:?}, qdot_hat = {:?}, d_hat = {:?})",
                next.u, predicted.position, predicted.velocity, predicted.disturbance
            ));
        }
        self.predictor = predictor;
        self.command = next;
        Ok(next)
    }

    /// Whether the stored values are finite (for a restored state).
    pub fn is_finite(&self) -> bool {
        self.predictor.is_finite() && self.command.u.is_finite()
    }
}
