//! Disturbance observer (DOB) on the nominal rigid-body model, for mode 3 (SMC + DOB): the
//! baseline a control engineer tries first, since it needs no friction model.
//!
//! Every torque the rigid body `J*qddot = u - sigma3*qdot - d` does not explain is lumped into d
//! ([`RigidShaft`]). At each sample the d that took the measured velocity from v_k-1 to v_k under
//! the applied u_k-1 is solved exactly, `d_k = u_k-1 - sigma3*(v_k - E*v_k-1)/(1 - E)`, and
//! low-pass filtered at the bandwidth `dob_bandwidth` (rad/s), exactly discretised:
//! `d_hat_k = d_hat_k-1 + (1 - exp(-w*h))*(d_k - d_hat_k-1)`. The law adds d_hat to the nominal
//! SMC torque. The filter trades rejection (d_hat lags d by about 1/w) against the noise of the
//! differentiated velocity; the default is discussed in the README.

use super::rigid_shaft::RigidShaft;
use crate::plant::BallScrew;

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceObserver {
    shaft: RigidShaft,
    /// 1 - exp(-w*h).
    filter_gain: f64,
    estimate: f64,
    /// The last measured velocity and the torque applied after it.
    last: Option<(f64, f64)>,
}

impl DisturbanceObserver {
    /// A DOB for the nominal model at `sample_period` with the filter bandwidth `bandwidth` (rad/s, > 0).
    pub fn new(nominal: &BallScrew, sample_period: f64, bandwidth: f64) -> Self {
        DisturbanceObserver {
            shaft: RigidShaft::new(nominal, sample_period),
            filter_gain: -(-bandwidth * sample_period).exp_m1(),
            estimate: 0.0,
            last: None,
        }
    }

    /// d_hat once the velocity `velocity` measured now is taken in; changes nothing.
    #[inline]
    pub fn estimate_with(&self, velocity: f64) -> f64 {
        match self.last {
            Some((v0, torque)) => {
                let measured = self.shaft.disturbance(v0, velocity, torque);
                self.estimate + self.filter_gain * (measured - self.estimate)
            }
            None => self.estimate,
        }
    }

    /// Takes in the sample: the velocity measured now and the torque applied until the next one.
    #[inline]
    pub fn advance(&mut self, velocity: f64, applied_torque: f64) {
        self.estimate = self.estimate_with(velocity);
        self.last = Some((velocity, applied_torque));
    }

    /// The current estimate d_hat (N.m).
    pub fn estimate(&self) -> f64 {
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_a_constant_disturbance_at_the_filter_rate() {
        let nominal = BallScrew::paper();
        let (h, w) = (0.004, 50.0);
        let shaft = RigidShaft::new(&nominal, h);
        let mut dob = DisturbanceObserver::new(&nominal, h, w);
        let (mut q, mut v, d) = (0.0, 0.0, 0.15);
        let mut estimates = vec![];
        for k in 0..200 {
            let u = 0.3 * (k as f64 * 0.05).sin();
            dob.advance(v, u);
            estimates.push(dob.estimate());
            (q, v) = shaft.advance(q, v, u, d);
        }
        let _ = q;
        // First-order convergence: after n samples of measurements the error is d*exp(-w*h*n).
        for (n, &est) in estimates.iter().enumerate().skip(1).take(50) {
            let expected = d * (1.0 - (-w * h * n as f64).exp());
            assert!((est - expected).abs() < 1e-12, "sample {n}: {est} vs {expected}");
        }
        assert!((estimates[199] - d).abs() < 1e-9);
        // estimate_with is what advance stores.
        let peek = dob.estimate_with(v);
        dob.advance(v, 0.0);
        assert_eq!(peek, dob.estimate());
    }
}
