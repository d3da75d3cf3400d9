//! Robust friction state observer, eqs. 37-38, as read in docs/paper-notes.md (misprint 2).
//!
//! Eq. 37 lost its dots; it is an algebraic output map
//!
//! `z_hat = w + (J/sigma1)*s + k1*e`                                                        (37)
//!
//! with the auxiliary state w integrated by
//!
//! `wdot = (1/sigma1)*[-sigma0*w - sigma2*qdot - J*(sigma0/sigma1)*s + u + Phi(qdot)*s
//!         - sigma0*k1*e - J*(qddot_d + c1*edot + c2*e) - T_d_hat - U_hat] - k1*edot`      (38)
//!
//! **Derivation of the error dynamics** (checked numerically in the tests). With the plant in the
//! form of eq. 19, `J*qddot = u - sigma3*qdot - Phi*z - T_d`, and `sdot = qddot_d - qddot + c1*edot
//! + c2*e`, the term `(J/sigma1)*sdot` of `d z_hat/dt` contributes
//! `(1/sigma1)*[J*(qddot_d + c1*edot + c2*e) - u + sigma3*qdot + Phi*z + T_d]`: u and the
//! J-term cancel against eq. 38, `k1*edot` cancels, and the three sigma0 terms recombine into
//! `-sigma0*z_hat`. What is left is
//! `sigma1*d z_hat/dt = -sigma0*z_hat + sigma1*qdot + Phi*z + Phi*s + (T_d - T_d_hat) - U_hat`.
//! The true state obeys `sigma1*zdot = sigma1*qdot - sigma1*f*z = sigma1*qdot + Phi*z - sigma0*z`
//! (eqs. 2, 7). Subtracting, with `z_tilde = z - z_hat`, `U = T_d - T_d_hat`, `U_tilde = U - U_hat`:
//!
//! `sigma1*d z_tilde/dt = -sigma0*z_tilde - Phi(qdot)*s - U_tilde`,
//!
//! for *any* torque u and any k1, provided the u in eq. 38 is the torque that actually acts on
//! the plant. So eq. 38 is fed the **applied (saturated)** command: with the unsaturated law the
//! cancellation fails exactly when the actuator saturates. In SOB mode `T_d_hat = U_hat = 0`.
//!
//! **Discretisation.** Eq. 38 is linear in w, `wdot = -a*w + F`, `a = sigma0/sigma1` (18.4 1/s
//! for the paper values), with a forcing F that depends only on the inputs and the other states.
//! We hold F at its sample value and integrate the linear part exactly (zero-order-hold /
//! exponential integrator): `w_{k+1} = exp(-a*h)*w_k + (1 - exp(-a*h))/a * F_k`. It is
//! unconditionally stable for any a*h > 0, reproduces the exact free decay (forward Euler's
//! factor `1 - a*h` is already 0.25 % off at 4 ms), is exact for a constant forcing, and costs the
//! same as Euler per sample since both coefficients are computed once at construction.

use crate::plant::BallScrew;

/// Signals eq. 38 needs at a sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObserverInputs {
    /// qdot (rad/s), the measured velocity.
    pub velocity: f64,
    /// e (rad).
    pub error: f64,
    /// edot (rad/s).
    pub error_rate: f64,
    /// s (rad/s), eq. 9.
    pub sliding: f64,
    /// `J*(qddot_d + c1*edot + c2*e)` (N.m), see [`super::laws::inertial_feedforward`].
    pub inertial_feedforward: f64,
    /// Phi(qdot) of the nominal model (N.m/rad), eq. 7.
    pub phi: f64,
    /// The torque actually applied to the plant (the saturated command) (N.m).
    pub applied_torque: f64,
    /// T_d_hat (N.m); 0 in SOB mode.
    pub lumped_uncertainty: f64,
    /// U_hat (N.m); 0 in SOB mode.
    pub approximation_error: f64,
}

/// The observer of eqs. 37-38 with its auxiliary state w.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct FrictionStateObserver {
    inertia: f64,
    stiffness: f64,
    damping: f64,
    viscous: f64,
    /// k1 of eq. 37 (dimensionless).
    k1: f64,
    /// w (rad), the auxiliary state of eq. 38.
    auxiliary: f64,
    /// exp(-a*h).
    decay: f64,
    /// (1 - exp(-a*h))/a (s).
    forcing_gain: f64,
    /// Weight of the cross term Phi*s: `min(1, this/Phi^2)` ([`super::bandwidth_cap`]).
    coupling_limit_squared: f64,
}

impl FrictionStateObserver {
    /// An observer for the nominal model `nominal` (which must have sigma0, sigma1 > 0) with gain
    /// `k1`, sampled every `sample_period`, the cross term Phi*s weighted by
    /// `min(1, coupling_limit_squared/Phi^2)` (infinity: the paper's eq. 38); w starts at 0.
    pub fn new(nominal: &BallScrew, k1: f64, sample_period: f64, coupling_limit_squared: f64) -> Self {
        let p = &nominal.friction;
        let a = p.stiffness / p.damping;
        // (1 - exp(-a h))/a, written with expm1 to keep precision for small a*h.
        let forcing_gain = -(-a * sample_period).exp_m1() / a;
        FrictionStateObserver {
            inertia: nominal.inertia,
            stiffness: p.stiffness,
            damping: p.damping,
            viscous: p.viscous,
            k1,
            auxiliary: 0.0,
            decay: (-a * sample_period).exp(),
            forcing_gain,
            coupling_limit_squared,
        }
    }

    /// The auxiliary state w (rad).
    #[inline]
    pub fn auxiliary(&self) -> f64 {
        self.auxiliary
    }

    /// Changes k1 of eq. 37 (a tuned gain); w is kept.
    #[inline]
    pub fn set_gain(&mut self, k1: f64) {
        self.k1 = k1;
    }

    /// Sets w (rad), e.g. for a test or an initialisation.
    #[inline]
    pub fn set_auxiliary(&mut self, w: f64) {
        self.auxiliary = w;
    }

    /// Eq. 37 (dots restored): `z_hat = w + (J/sigma1)*s + k1*e`.
    #[inline]
    pub fn bristle_deflection_estimate(&self, sliding: f64, error: f64) -> f64 {
        self.auxiliary + self.inertia / self.damping * sliding + self.k1 * error
    }

    /// The w-independent part F of eq. 38, `wdot = -(sigma0/sigma1)*w + F`.
    #[inline]
    pub fn auxiliary_forcing(&self, x: &ObserverInputs) -> f64 {
        let bracket = -self.viscous * x.velocity
            - self.inertia * self.stiffness / self.damping * x.sliding
            + x.applied_torque
            // kappa*(Phi*s), in that order: an overflowing Phi*s stays non-finite and is caught.
            + super::bandwidth_cap::coupling_weight(self.coupling_limit_squared, x.phi) * (x.phi * x.sliding)
            - self.stiffness * self.k1 * x.error
            - x.inertial_feedforward
            - x.lumped_uncertainty
            - x.approximation_error;
        bracket / self.damping - self.k1 * x.error_rate
    }

    /// Eq. 38: `wdot` at the current w.
    #[inline]
    pub fn auxiliary_rate(&self, x: &ObserverInputs) -> f64 {
        -self.stiffness / self.damping * self.auxiliary + self.auxiliary_forcing(x)
    }

    /// Advances w by one sample with the forcing held at `x` (exact exponential integration of
    /// the linear part, see the module documentation).
    #[inline]
    pub fn advance(&mut self, x: &ObserverInputs) {
        self.auxiliary = self.decay * self.auxiliary + self.forcing_gain * self.auxiliary_forcing(x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::laws::{inertial_feedforward, nominal_torque, saturate, SlidingModeGains};
    use crate::control::reference::paper_reference;
    use crate::control::sliding_surface::tracking_error;
    use crate::plant::lugre::LuGreParams;

    #[test]
    fn exponential_step_matches_free_decay_and_constant_forcing() {
        let nominal = BallScrew::paper();
        let h = 0.004;
        let mut obs = FrictionStateObserver::new(&nominal, 0.0, h, f64::INFINITY);
        let a = 86.4 / 4.7;
        // Free decay: all inputs zero, F = 0.
        obs.set_auxiliary(1.0);
        obs.advance(&ObserverInputs::default());
        assert!((obs.auxiliary() - (-a * h).exp()).abs() < 1e-15);
        // Constant forcing: F = u/sigma1, fixed point w* = F/a reached exactly in the limit.
        let x = ObserverInputs { applied_torque: 0.47, ..Default::default() };
        let f = obs.auxiliary_forcing(&x);
        assert!((f - 0.1).abs() < 1e-15);
        obs.set_auxiliary(0.0);
        for _ in 0..5000 {
            obs.advance(&x);
        }
        assert!((obs.auxiliary() - f / a).abs() < 1e-14);
        assert!((obs.auxiliary_rate(&x)).abs() < 1e-12);
    }

    /// Continuous-time check of `sigma1*d(z - z_hat)/dt = -sigma0*z_tilde - Phi*s - U_tilde` along a
    /// closed-loop trajectory of the *case-2* plant (so T_d != 0), with k1 != 0, an arbitrary known
    /// T_d_hat(t), U_hat driven by eta*s, a perturbed and saturated torque. The derivative of z_tilde
    /// is a central finite difference of the RK4 trajectory, independent of the formulas.
    #[test]
    fn error_dynamics_hold_along_a_trajectory() {
        let nominal = BallScrew::paper();
        let plant = BallScrew { inertia: 0.246, friction: LuGreParams::paper().doubled() };
        let gains = SlidingModeGains { c1: 2.0, c2: 1.0, beta: 60.0 };
        let (k1, eta, u_max) = (0.5, 2000.0, 0.2);
        let obs = FrictionStateObserver::new(&nominal, k1, 0.004, f64::INFINITY); // h unused here
        let td_hat = |t: f64| 0.02 * (3.0 * t).sin();
        let nf = &nominal.friction;

        // Extended state: [q, qdot, z, integral e, w, U_hat].
        type X = [f64; 6];
        // Returns (derivative, z_hat, z_tilde rhs / sigma1).
        let eval = |t: f64, x: &X| -> (X, f64, f64) {
            let [q, v, z, integral, w, u_hat] = *x;
            let r = paper_reference(t);
            let err = tracking_error(&r, q, v);
            let s = err.velocity + gains.c1 * err.position + gains.c2 * integral;
            let mut o = obs;
            o.set_auxiliary(w);
            let z_hat = o.bristle_deflection_estimate(s, err.position);
            let phi = nf.phi(v);
            let law = nominal_torque(&nominal, &gains, &r, &err, v, s) + phi * z_hat + td_hat(t) + u_hat;
            let u = saturate(law + 0.3 * (7.0 * t).sin(), u_max);
            let x_obs = ObserverInputs {
                velocity: v,
                error: err.position,
                error_rate: err.velocity,
                sliding: s,
                inertial_feedforward: inertial_feedforward(&nominal, &gains, &r, &err),
                phi,
                applied_torque: u,
                lumped_uncertainty: td_hat(t),
                approximation_error: u_hat,
            };
            let dp = plant.derivative(&[q, v, z], u);
            // Lumped uncertainty of eq. 19 relative to the nominal model.
            let sigma3 = nf.damping + nf.viscous;
            let t_d = u - nominal.inertia * dp[1] - sigma3 * v - phi * z;
            let u_tilde = (t_d - td_hat(t)) - u_hat;
            let rhs = (-nf.stiffness * (z - z_hat) - phi * s - u_tilde) / nf.damping;
            let dx = [dp[0], dp[1], dp[2], err.position, o.auxiliary_rate(&x_obs), eta * s];
            (dx, z_hat, rhs)
        };
        let rk4 = |t: f64, x: &X, h: f64| -> X {
            let add = |a: &X, b: &X, c: f64| -> X { core::array::from_fn(|i| a[i] + c * b[i]) };
            let k1 = eval(t, x).0;
            let k2 = eval(t + h / 2.0, &add(x, &k1, h / 2.0)).0;
            let k3 = eval(t + h / 2.0, &add(x, &k2, h / 2.0)).0;
            let k4 = eval(t + h, &add(x, &k3, h)).0;
            core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        };
        let h = 1e-5;
        let mut x: X = [0.0, 0.0, 0.0, 0.0, 0.002, 0.0];
        let mut t = 0.0;
        let mut prev = (x, eval(0.0, &x).1);
        x = rk4(t, &x, h);
        t += h;
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        let mut saturated = 0;
        let mut maxu: f64 = 0.0;
        for step in 1..300_000 {
            let next = rk4(t, &x, h);
            let (_, z_hat, rhs) = eval(t, &x);
            if step % 100 == 0 {
                let z_tilde_prev = prev.0[2] - prev.1;
                let z_tilde_next = next[2] - eval(t + h, &next).1;
                let fd = (z_tilde_next - z_tilde_prev) / (2.0 * h);
                worst = worst.max((fd - rhs).abs());
                scale = scale.max(rhs.abs());
                let r = paper_reference(t);
                let err = tracking_error(&r, x[0], x[1]);
                let s = err.velocity + gains.c1 * err.position + gains.c2 * x[3];
                let law = nominal_torque(&nominal, &gains, &r, &err, x[1], s)
                    + nf.phi(x[1]) * z_hat + td_hat(t) + x[5];
                maxu = maxu.max((law + 0.3 * (7.0 * t).sin()).abs());
                if (law + 0.3 * (7.0 * t).sin()).abs() > u_max {
                    saturated += 1;
                }
            }
            prev = (x, z_hat);
            x = next;
            t += h;
        }
        assert!(scale > 1e-3, "trivial trajectory: max |rhs| = {scale}");
        assert!(saturated > 0, "the check should cover saturated samples too; max |u| {maxu} worst {worst}");
        assert!(worst < 1e-6 * scale.max(1.0), "max |fd - rhs| = {worst}, scale {scale}");
    }
}
