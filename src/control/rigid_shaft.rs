//! The nominal rigid-body shaft of eq. 19 with every friction and mismatch torque lumped into one
//! disturbance, discretised exactly for a torque held over a sample:
//!
//! `J*qddot = u - sigma3*qdot - d`, `sigma3 = sigma1 + sigma2` (eq. 8).
//!
//! For u and d held over h (`a = sigma3/J`, `E = exp(-a*h)`, `v_inf = (u - d)/sigma3`):
//! `v(h) = v_inf + (v0 - v_inf)*E`, `q(h) = q0 + v_inf*h + (v0 - v_inf)*(1 - E)/a`,
//! and, inverted, the constant d that takes the shaft from v0 to v1 under u:
//! `d = u - sigma3*(v1 - E*v0)/(1 - E)`.
//!
//! Used by the one-sample predictor ([`super::prediction`]), the disturbance observer of mode 3
//! ([`super::disturbance_observer`]) and the velocity observer ([`super::velocity`]).

use crate::plant::BallScrew;

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct RigidShaft {
    /// sigma3 (N.m.s/rad).
    pub damping: f64,
    /// J (kg.m2).
    pub inertia: f64,
    /// E = exp(-sigma3*h/J).
    pub decay: f64,
    /// 1 - E, from expm1 for precision.
    pub one_minus_decay: f64,
    /// (1 - E)/a (s).
    pub position_gain: f64,
    /// h (s).
    pub sample_period: f64,
}

impl RigidShaft {
    /// The nominal model's rigid body (sigma1 + sigma2 > 0, J > 0) at `sample_period`.
    pub fn new(nominal: &BallScrew, sample_period: f64) -> Self {
        let damping = nominal.friction.damping + nominal.friction.viscous;
        let a = damping / nominal.inertia;
        let one_minus_decay = -(-a * sample_period).exp_m1();
        RigidShaft {
            damping,
            inertia: nominal.inertia,
            decay: 1.0 - one_minus_decay,
            one_minus_decay,
            position_gain: one_minus_decay / a,
            sample_period,
        }
    }

    /// (q, v) one sample later under the held torque and disturbance.
    #[inline]
    pub fn advance(&self, position: f64, velocity: f64, torque: f64, disturbance: f64) -> (f64, f64) {
        let terminal = (torque - disturbance) / self.damping;
        let transient = velocity - terminal;
        (
            position + terminal * self.sample_period + transient * self.position_gain,
            terminal + transient * self.decay,
        )
    }

    /// The constant disturbance that takes the velocity from `v0` to `v1` in one sample under `torque`.
    #[inline]
    pub fn disturbance(&self, v0: f64, v1: f64, torque: f64) -> f64 {
        torque - self.damping * (v1 - self.decay * v0) / self.one_minus_decay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inversion_recovers_the_disturbance_and_the_solution_is_exact() {
        let shaft = RigidShaft::new(&BallScrew::paper(), 0.004);
        let (q1, v1) = shaft.advance(0.1, 0.05, 0.7, 0.2);
        assert!((shaft.disturbance(0.05, v1, 0.7) - 0.2).abs() < 1e-12);
        // Against the closed form with the paper's numbers: a = 4.75/0.246.
        let a: f64 = 4.75 / 0.246;
        let e = (-a * 0.004).exp();
        let v_inf = 0.5 / 4.75;
        assert!((v1 - (v_inf + (0.05 - v_inf) * e)).abs() < 1e-15);
        assert!((q1 - (0.1 + v_inf * 0.004 + (0.05 - v_inf) * (1.0 - e) / a)).abs() < 1e-15);
    }
}
