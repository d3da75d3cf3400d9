//! Adaptive estimator of the RFNN approximation error U = T_d - T_d_hat (eq. 41).
//!
//! The paper prints `dU_tilde/dt = eta*s`; as the estimator law it is `dU_hat/dt = eta*s`
//! (docs/paper-notes.md, misprint 3). With it the cross term `U_tilde*(s - Udot_hat/eta)` of eq. 40 vanishes.
//!
//! **Discretisation.** Forward Euler once per sample, `U_hat_{k+1} = U_hat_k + h*eta*s_k`: exact for
//! s held over the sample and causal (U_hat_k depends only on s before t_k). Like the integral of
//! e it uses conditional integration (see
//! [`integration_allowed`]): U_hat adds to u with
//! sign +1, so the update is skipped while the command is saturated and `s*u > 0`.

use super::sliding_surface::integration_allowed;

/// `U_hat` and its gain eta.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ApproximationErrorEstimator {
    /// eta (N.m/rad), the adaptation gain of eq. 41.
    pub eta: f64,
    estimate: f64,
}

impl ApproximationErrorEstimator {
    /// Starts at U_hat = 0.
    pub const fn new(eta: f64) -> Self {
        ApproximationErrorEstimator { eta, estimate: 0.0 }
    }

    /// The current estimate U_hat (N.m).
    #[inline]
    pub fn estimate(&self) -> f64 {
        self.estimate
    }

    /// Eq. 41 over one sample: `U_hat += h*eta*s`, unless blocked by the anti-windup test.
    /// Returns whether it integrated.
    #[inline]
    pub fn advance(&mut self, sliding: f64, h: f64, u_unsaturated: f64, u_max: f64) -> bool {
        let allowed = integration_allowed(u_unsaturated, u_max, sliding);
        if allowed {
            self.estimate += h * self.eta * sliding;
        }
        allowed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_eta_s() {
        let mut est = ApproximationErrorEstimator::new(2000.0);
        for _ in 0..250 {
            est.advance(1e-4, 0.004, 0.0, 3.0);
        }
        // 1 s of s = 1e-4 at eta = 2000: 0.2 N.m.
        assert!((est.estimate() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn anti_windup() {
        let mut est = ApproximationErrorEstimator::new(2000.0);
        assert!(!est.advance(1.0, 0.004, 4.0, 3.0));
        assert!(!est.advance(-1.0, 0.004, -4.0, 3.0));
        assert_eq!(est.estimate(), 0.0);
        assert!(est.advance(-1.0, 0.004, 4.0, 3.0));
        assert!((est.estimate() + 8.0).abs() < 1e-12);
    }
}
