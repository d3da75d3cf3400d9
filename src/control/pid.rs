//! PID with velocity and acceleration feedforward, for mode 4: the other baseline.
//!
//! `u = J*qddot_d + sigma3*qdot_d + kp*e + ki*integral(e) + kd*edot`, saturated to +-u_max, with
//! the integral frozen while saturated and pushing further (the same conditional integration as
//! the SMC's integral, [`integration_allowed`]).
//!
//! **Tuning procedure** ([`PidGains::tuned`]): on the nominal rigid body `J*qddot = u -
//! sigma3*qdot` the error obeys `J*e''' + (sigma3 + kd)*e'' + kp*e' + ki*e = 0` (differentiated
//! once); placing its three poles at `-w` (critically damped, no overshoot),
//! `kd = 3*J*w - sigma3`, `kp = 3*J*w^2`, `ki = J*w^3`. The bandwidth w is chosen with the same
//! derivative (velocity) gain as the SMC at its defaults, `kd ~ beta = 60 N.m.s/rad`, so that the
//! two spend the same control effort on the same velocity noise: `w = (beta + sigma3)/(3*J)`
//! = 87.7 rad/s for the paper's values, `w*h = 0.35` at 4 ms (well inside the sampled
//! loop's stability, which we check in the tests).

use super::reference::ReferenceSample;
use super::sliding_surface::{integration_allowed, TrackingError};
use crate::plant::BallScrew;

/// kp (N.m/rad), ki (N.m/(rad.s)), kd (N.m.s/rad).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl PidGains {
    /// Triple pole at -`bandwidth` (rad/s) for the nominal rigid body (module documentation).
    pub fn tuned(nominal: &BallScrew, bandwidth: f64) -> Self {
        let j = nominal.inertia;
        let sigma3 = nominal.friction.damping + nominal.friction.viscous;
        PidGains { kp: 3.0 * j * bandwidth * bandwidth, ki: j * bandwidth.powi(3), kd: 3.0 * j * bandwidth - sigma3 }
    }

    /// The bandwidth whose derivative gain equals `kd` (the inverse of [`tuned`](Self::tuned) in kd).
    pub fn bandwidth_for_derivative_gain(nominal: &BallScrew, kd: f64) -> f64 {
        (kd + nominal.friction.damping + nominal.friction.viscous) / (3.0 * nominal.inertia)
    }
}

/// The PID's integral state.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Pid {
    error_integral: f64,
}

impl Pid {
    /// The unsaturated law (module documentation).
    #[inline]
    pub fn law(&self, gains: &PidGains, nominal: &BallScrew, reference: &ReferenceSample, error: &TrackingError) -> f64 {
        let sigma3 = nominal.friction.damping + nominal.friction.viscous;
        nominal.inertia * reference.acceleration
            + sigma3 * reference.velocity
            + gains.kp * error.position
            + gains.ki * self.error_integral
            + gains.kd * error.velocity
    }

    /// Forward Euler of the integral over one sample, unless blocked by the anti-windup test.
    #[inline]
    pub fn advance(&mut self, error: &TrackingError, h: f64, u_unsaturated: f64, u_max: f64) {
        if integration_allowed(u_unsaturated, u_max, error.position) {
            self.error_integral += h * error.position;
        }
    }

    pub fn error_integral(&self) -> f64 {
        self.error_integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::rigid_shaft::RigidShaft;

    #[test]
    fn tuning_places_a_triple_pole() {
        let nominal = BallScrew::paper();
        let w = PidGains::bandwidth_for_derivative_gain(&nominal, 60.0);
        assert!((w - 64.75 / 0.738).abs() < 1e-12);
        let g = PidGains::tuned(&nominal, w);
        assert!((g.kd - 60.0).abs() < 1e-12);
        // J*s^3 + (sigma3 + kd)*s^2 + kp*s + ki = J*(s + w)^3: the polynomial vanishes at -w with
        // its first two derivatives.
        let j = nominal.inertia;
        let p = |s: f64| j * s.powi(3) + (4.75 + g.kd) * s * s + g.kp * s + g.ki;
        let dp = |s: f64| 3.0 * j * s * s + 2.0 * (4.75 + g.kd) * s + g.kp;
        let ddp = |s: f64| 6.0 * j * s + 2.0 * (4.75 + g.kd);
        assert!(p(-w).abs() < 1e-6 * g.ki && dp(-w).abs() < 1e-9 * g.kp && ddp(-w).abs() < 1e-9 * g.kd);
    }

    #[test]
    fn sampled_loop_on_the_nominal_rigid_body_tracks_a_ramp() {
        // The sampled loop at 4 ms is stable and, with the feedforward, exact on a ramp.
        let nominal = BallScrew::paper();
        let h = 0.004;
        let gains = PidGains::tuned(&nominal, PidGains::bandwidth_for_derivative_gain(&nominal, 60.0));
        let shaft = RigidShaft::new(&nominal, h);
        let mut pid = Pid::default();
        let (mut q, mut v) = (0.01, 0.0); // start off the reference
        let mut last = f64::INFINITY;
        for k in 0..2000 {
            let t = k as f64 * h;
            let r = ReferenceSample { position: 0.05 * t, velocity: 0.05, acceleration: 0.0 };
            let e = TrackingError { position: r.position - q, velocity: r.velocity - v };
            let u = pid.law(&gains, &nominal, &r, &e);
            pid.advance(&e, h, u, 100.0);
            (q, v) = shaft.advance(q, v, u, 0.0);
            last = e.position.abs();
        }
        assert!(last < 1e-9, "{last}");
    }
}
