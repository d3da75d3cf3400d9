//! One-sample-ahead prediction of the shaft, for a controller with a computation delay
//! (interface parameter `computation_delay = 1`).
//!
//! With the delay, the command that acts on `[t_k+1, t_k+2)` is computed from the measurement
//! of t_k, while the command `u_k` already committed for `[t_k, t_k+1)` is acting. The law is
//! evaluated at the state predicted for t_k+1 instead of the measured one.
//!
//! **The predictor model.** The shaft in the form of eq. 19,
//! `J*qddot = u - sigma3*qdot - d`, `sigma3 = sigma1 + sigma2` (eq. 8), with every friction and
//! model-mismatch torque lumped into `d` (for the nominal LuGre model `d = Phi(qdot)*z`, eq. 7).
//! For a torque `u` and a disturbance `d` held over one sample h it has the exact solution
//! (`a = sigma3/J`, `E = exp(-a*h)`, `v_inf = (u - d)/sigma3`):
//!
//! `v(h) = v_inf + (v0 - v_inf)*E`,  `q(h) = q0 + v_inf*h + (v0 - v_inf)*(1 - E)/a`.
//!
//! **Why the disturbance is measured, not modelled.** Predicting with the friction estimate
//! (`d_hat = T_z_hat + T_d_hat + U_hat`) leaves a velocity error of about
//! `(h/J)*(Phi*z_tilde + U_tilde)`: proportional to the observer error, and with Phi near -213
//! N.m/rad at the top speed of the reference it feeds back through `z_tilde -> u -> s -> z_tilde`.
//! Measured (`tests/computation_delay.rs`, 40 s, beta = 60): SOB in case 1 survives it
//! (6.6e-7 rad, beta window narrowed to about [60, 120]), but SOB+RFNR chatters in case 1 and
//! both chatter in case 2 (docs/paper-notes.md, "A one-sample computation delay"). Instead the constant `d` that reproduces
//! the last measured sample is solved from the same exact solution,
//!
//! `d_k-1 = u_k-1 - sigma3*(v_k - E*v_k-1)/(1 - E)`,
//!
//! and extrapolated along its slope over the last two samples,
//! `d_hat = d_k-1 + (d_k-1 - d_k-3)/2`. That is exact for a ramp, like the linear
//! `2*d_k-1 - d_k-2` it replaces, and the prediction error is the curvature of the true
//! disturbance over the sample, `O(h^2*ddot d)` in torque and `O(h^3)` in velocity, whatever
//! the observer's error: the delayed loop behaves as the undelayed one up to a perturbation that
//! does not grow with the estimation errors. Its price is a second difference of the measured
//! velocity, which amplifies velocity noise.
//!
//! **Why the two-sample slope.** With a plant inertia off the nominal one (ratio
//! `rho = J_nominal/J`), the measured d holds `(1 - rho)*u_k-1`: part of the command. The
//! linear extrapolation passes that part at the Nyquist rate with gain `|2 + 1| = 3`, which
//! closes a loop u -> d_hat -> predicted velocity -> u; the two-sample slope has gain
//! `|1.5 - 0.5| = 1` there (`1 - z^-2` vanishes at z = -1), as a held d would, and still
//! follows ramps. Measured on the default sweep (1000 draws, seed 11, velocity_source 0,
//! computation_delay 1): chatter of SOB 28 % -> 6 %, of SOB+RFNR 16 % -> 7 %.
//!
//! Until three disturbances have been measured (the first three samples), the predictor uses
//! the latest measured one, and before that the model estimate passed in.

use super::rigid_shaft::RigidShaft;
use crate::plant::BallScrew;

/// A predicted shaft state at the next sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PredictedShaft {
    /// q_hat at t_k+1 (rad).
    pub position: f64,
    /// qdot_hat at t_k+1 (rad/s).
    pub velocity: f64,
    /// The disturbance torque d_hat the prediction used (N.m).
    pub disturbance: f64,
}

/// The previous measurement and the torque held after it.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
struct HeldSample {
    velocity: f64,
    torque: f64,
}

/// The predictor of the module documentation, with its memory of the last two samples.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ShaftPredictor {
    shaft: RigidShaft,
    last: Option<HeldSample>,
    /// d_k-1, d_k-2 and d_k-3 (N.m), newest first; `measured` of them are valid.
    disturbances: [f64; 3],
    measured: u8,
}

impl ShaftPredictor {
    /// A predictor for the nominal model (sigma1 + sigma2 > 0 and J > 0) at `sample_period`.
    pub fn new(nominal: &BallScrew, sample_period: f64) -> Self {
        ShaftPredictor { shaft: RigidShaft::new(nominal, sample_period), last: None, disturbances: [0.0; 3], measured: 0 }
    }

    /// The disturbance that the next prediction would use now.
    #[inline]
    fn disturbance_estimate(&self, model_estimate: f64) -> f64 {
        match self.measured {
            0 => model_estimate,
            1 | 2 => self.disturbances[0],
            _ => 1.5 * self.disturbances[0] - 0.5 * self.disturbances[2],
        }
    }

    /// Takes the measurement (q_k, v_k) and the torque `u_k` committed for `[t_k, t_k+1)`, and
    /// returns the state predicted for t_k+1. `model_estimate` is the disturbance used while
    /// none has been measured yet. Returns the same prediction for the same history.
    pub fn predict(&mut self, position: f64, velocity: f64, torque: f64, model_estimate: f64) -> PredictedShaft {
        if let Some(last) = self.last {
            // The constant d that took the shaft from v_k-1 to v_k under u_k-1.
            let measured = self.shaft.disturbance(last.velocity, velocity, last.torque);
            self.disturbances = [measured, self.disturbances[0], self.disturbances[1]];
            self.measured = (self.measured + 1).min(3);
        }
        self.last = Some(HeldSample { velocity, torque });
        let disturbance = self.disturbance_estimate(model_estimate);
        let (position, velocity) = self.shaft.advance(position, velocity, torque, disturbance);
        PredictedShaft { position, velocity, disturbance }
    }

    /// Whether every stored value is finite.
    pub fn is_finite(&self) -> bool {
        self.disturbances.iter().all(|d| d.is_finite())
            && self.last.is_none_or(|s| s.velocity.is_finite() && s.torque.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::lugre::LuGreParams;

    /// Exact integration of `J*vdot = u - sigma3*v - d(t)` by fine RK4 (d may vary in time).
    fn integrate(nominal: &BallScrew, q: f64, v: f64, u: f64, d: impl Fn(f64) -> f64, t0: f64, h: f64) -> (f64, f64) {
        let sigma3 = nominal.friction.damping + nominal.friction.viscous;
        let j = nominal.inertia;
        let n = 2000;
        let dt = h / n as f64;
        let (mut q, mut v) = (q, v);
        for i in 0..n {
            let t = t0 + i as f64 * dt;
            let f = |t: f64, v: f64| (u - sigma3 * v - d(t)) / j;
            let k1 = f(t, v);
            let k2 = f(t + dt / 2.0, v + dt / 2.0 * k1);
            let k3 = f(t + dt / 2.0, v + dt / 2.0 * k2);
            let k4 = f(t + dt, v + dt * k3);
            let (l1, l2, l3, l4) = (v, v + dt / 2.0 * k1, v + dt / 2.0 * k2, v + dt * k3);
            q += dt / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4);
            v += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        (q, v)
    }

    #[test]
    fn one_sample_solution_is_exact_for_a_constant_disturbance() {
        let nominal = BallScrew::paper();
        let p = RigidShaft::new(&nominal, 0.004);
        let (q, v) = p.advance(0.1, 0.05, 0.7, 0.2);
        let (q_ref, v_ref) = integrate(&nominal, 0.1, 0.05, 0.7, |_| 0.2, 0.0, 0.004);
        assert!((q - q_ref).abs() < 1e-15, "{q} vs {q_ref}");
        assert!((v - v_ref).abs() < 1e-14, "{v} vs {v_ref}");
    }

    #[test]
    fn measured_disturbance_is_recovered_exactly_when_constant() {
        let nominal = BallScrew::paper();
        let h = 0.004;
        let mut p = ShaftPredictor::new(&nominal, h);
        let d = 0.137;
        let (mut q, mut v) = (0.0, 0.0);
        let torques = [0.3, -0.2, 0.5, 0.1];
        for (k, &u) in torques.iter().enumerate() {
            // The model estimate is only used at the first sample.
            let predicted = p.predict(q, v, u, if k == 0 { d } else { f64::NAN });
            let (q1, v1) = integrate(&nominal, q, v, u, |_| d, 0.0, h);
            assert!((predicted.disturbance - d).abs() < 1e-9, "k = {k}: d_hat = {}", predicted.disturbance);
            assert!((predicted.velocity - v1).abs() < 1e-12 && (predicted.position - q1).abs() < 1e-14);
            (q, v) = (q1, v1);
        }
    }

    #[test]
    fn an_alternating_disturbance_is_not_amplified() {
        // d measured as +-1 on alternate samples (the Nyquist rate): the estimate stays within
        // +-1, where the linear 2*d_k-1 - d_k-2 would give +-3.
        let mut p = ShaftPredictor::new(&BallScrew::paper(), 0.004);
        p.measured = 3;
        for k in 0..6 {
            let d = if k % 2 == 0 { 1.0 } else { -1.0 };
            p.disturbances = [d, -d, d];
            let estimate = p.disturbance_estimate(f64::NAN);
            assert_eq!(estimate, d, "k {k}");
        }
        // A ramp d = 0.1*k is continued exactly.
        p.disturbances = [0.3, 0.2, 0.1];
        assert!((p.disturbance_estimate(f64::NAN) - 0.4).abs() < 1e-15);
    }

    #[test]
    fn the_extrapolation_follows_a_ramp_and_its_error_is_third_order() {
        // d(t) = d0 + r*t: after two measured samples the prediction error in v is O(h^3).
        let nominal = BallScrew { friction: LuGreParams::paper().doubled(), ..BallScrew::paper() };
        let velocity_error = |h: f64| {
            let mut p = ShaftPredictor::new(&nominal, h);
            let d = |t: f64| 0.1 + 40.0 * t * t;
            let (mut q, mut v, mut worst) = (0.0, 0.02, 0.0f64);
            for k in 0..6 {
                let t = k as f64 * h;
                let u = 0.2 + 0.1 * k as f64;
                let predicted = p.predict(q, v, u, d(t));
                let (q1, v1) = integrate(&nominal, q, v, u, d, t, h);
                if k >= 3 {
                    worst = worst.max((predicted.velocity - v1).abs());
                }
                (q, v) = (q1, v1);
            }
            worst
        };
        let (coarse, fine) = (velocity_error(0.008), velocity_error(0.004));
        // Halving h divides the error by about 8.
        assert!(coarse / fine > 6.0 && coarse / fine < 10.0, "{coarse} / {fine}");
        // Of the size h^3*|d''|/J (d'' = 80 N.m/s^2 here).
        let scale = 0.004f64.powi(3) * 80.0 / nominal.inertia;
        assert!(fine < 2.0 * scale, "{fine} vs {scale}");
    }
}
