//! Tracking error (eq. 10) and the integral-type sliding surface (eq. 9).
//!
//! `e = q_d - q` (eq. 10), `edot = qdot_d - qdot`, `s = edot + c1*e + c2*integral(e dt)` (eq. 9).
//!
//! **Discretisation of the integral.** The controller is sampled: the integral is a state that
//! advances once per sample period h by the *forward Euler* (left rectangle) rule,
//! `I_{k+1} = I_k + h*e_k`, where `e_k` is the error at the sample instant t_k. This is causal
//! (I_k only uses errors before t_k, so s_k is a function of I_k and the inputs at t_k, which keeps
//! the output a direct feedthrough of the inputs) and exact for an error held over the sample.
//! The lag of h/2 against the trapezoid rule changes s by `c2*h*e/2 = 0.002*e`, negligible next to
//! `c1*e = 2*e`.
//!
//! **Anti-windup: conditional integration.** The integral is frozen for a sample when the
//! unsaturated command exceeds the limit (|u| > u_max) *and* integrating would push the command
//! further into saturation. u grows with the integral through `beta*s` (du/dI = beta*c2 > 0 plus
//! the smaller observer term), so "further into saturation" means `e*u > 0`; see
//! [`integration_allowed`]. When the error would pull the command back out of saturation, the
//! integral keeps running.

use super::reference::ReferenceSample;

/// Tracking error and its rate (eq. 10 and its derivative).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackingError {
    /// e = q_d - q (rad).
    pub position: f64,
    /// edot = qdot_d - qdot (rad/s).
    pub velocity: f64,
}

/// Eq. 10: `e = q_d - q`, and `edot = qdot_d - qdot`.
#[inline]
pub fn tracking_error(reference: &ReferenceSample, position: f64, velocity: f64) -> TrackingError {
    TrackingError {
        position: reference.position - position,
        velocity: reference.velocity - velocity,
    }
}

/// Conditional-integration test shared by every integrator that feeds the command (integral of
/// e, U_hat, RFNN learning): returns false only when the unsaturated command `u_unsaturated` is
/// beyond `+-u_max` and the integrand `driving` has the sign that would push it further out.
#[inline]
pub fn integration_allowed(u_unsaturated: f64, u_max: f64, driving: f64) -> bool {
    !(u_unsaturated.abs() > u_max && driving * u_unsaturated > 0.0)
}

/// The integral-type sliding surface of eq. 9 with its integral state.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct SlidingSurface {
    /// c1 (1/s).
    pub c1: f64,
    /// c2 (1/s^2).
    pub c2: f64,
    /// integral of e up to the current sample instant (rad.s).
    error_integral: f64,
}

impl SlidingSurface {
    /// A surface with the integral at zero.
    pub const fn new(c1: f64, c2: f64) -> Self {
        SlidingSurface { c1, c2, error_integral: 0.0 }
    }

    /// Integral of e up to the current sample (rad.s).
    #[inline]
    pub fn error_integral(&self) -> f64 {
        self.error_integral
    }

    /// Eq. 9: `s = edot + c1*e + c2*I`, with I the integral at the current sample.
    #[inline]
    pub fn value(&self, error: &TrackingError) -> f64 {
        error.velocity + self.c1 * error.position + self.c2 * self.error_integral
    }

    /// Advances the integral by one sample of length `h` (forward Euler, `I += h*e`), unless the
    /// anti-windup test [`integration_allowed`] blocks it for this unsaturated command.
    /// Returns whether it integrated.
    #[inline]
    pub fn advance(&mut self, error: &TrackingError, h: f64, u_unsaturated: f64, u_max: f64) -> bool {
        let allowed = integration_allowed(u_unsaturated, u_max, error.position);
        if allowed {
            self.error_integral += h * error.position;
        }
        allowed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_and_surface() {
        let r = ReferenceSample { position: 1.0, velocity: 0.5, acceleration: 0.0 };
        let err = tracking_error(&r, 0.25, 1.0);
        assert_eq!(err, TrackingError { position: 0.75, velocity: -0.5 });
        let mut surface = SlidingSurface::new(2.0, 1.0);
        assert_eq!(surface.value(&err), -0.5 + 1.5);
        assert!(surface.advance(&err, 0.004, 0.0, 3.0));
        assert!((surface.error_integral() - 0.003).abs() < 1e-18);
        assert!((surface.value(&err) - (1.0 + 0.003)).abs() < 1e-15);
    }

    #[test]
    fn forward_euler_integral_of_a_ramp() {
        // e_k = k*h: sum_{k<n} h*k*h = h^2 n(n-1)/2, the left-rectangle value.
        let mut surface = SlidingSurface::new(2.0, 1.0);
        let h = 0.01;
        for k in 0..100 {
            let e = TrackingError { position: k as f64 * h, velocity: 0.0 };
            surface.advance(&e, h, 0.0, 3.0);
        }
        assert!((surface.error_integral() - h * h * 100.0 * 99.0 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn anti_windup_blocks_only_the_direction_into_saturation() {
        let u_max = 3.0;
        // Not saturated: always integrates, whatever the sign.
        assert!(integration_allowed(2.9, u_max, 1.0));
        assert!(integration_allowed(-2.9, u_max, 1.0));
        // Saturated high: positive e would push further up: blocked; negative e pulls back: runs.
        assert!(!integration_allowed(3.5, u_max, 1e-3));
        assert!(integration_allowed(3.5, u_max, -1e-3));
        // Saturated low, mirrored.
        assert!(!integration_allowed(-3.5, u_max, -1e-3));
        assert!(integration_allowed(-3.5, u_max, 1e-3));
        // Exactly at the limit is not beyond it.
        assert!(integration_allowed(3.0, u_max, 1.0));

        let mut surface = SlidingSurface::new(2.0, 1.0);
        let push = TrackingError { position: 0.1, velocity: 0.0 };
        let pull = TrackingError { position: -0.1, velocity: 0.0 };
        for _ in 0..1000 {
            assert!(!surface.advance(&push, 0.004, 10.0, u_max));
        }
        assert_eq!(surface.error_integral(), 0.0, "integral wound up under saturation");
        assert!(surface.advance(&pull, 0.004, 10.0, u_max));
        assert!((surface.error_integral() + 0.0004).abs() < 1e-18);
    }
}
