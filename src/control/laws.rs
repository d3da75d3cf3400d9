//! The three control laws of the paper and the actuator saturation.
//!
//! All three share the nominal part of eq. 11,
//!
//! `u_nom = J*(c1*edot + qddot_d + c2*e) + sigma3*qdot + beta*s`, with `sigma3 = sigma1 + sigma2` (eq. 8),
//!
//! and differ in the friction compensation they add:
//!
//! | mode | law | added terms |
//! |---|---|---|
//! | [`Mode::Smc`] (0) | eq. 11 without the friction term T_z | none |
//! | [`Mode::Sob`] (1) | eq. 20 without T_d_hat | `T_z_hat = Phi(qdot)*z_hat` |
//! | [`Mode::SobRfnr`] (2) | eq. 34 | `T_z_hat + T_d_hat + U_hat` |
//! | [`Mode::SmcDob`] (3) | eq. 11 + disturbance observer | `d_hat` ([`super::disturbance_observer`]) |
//! | [`Mode::Pid`] (4) | PID + feedforward ([`super::pid`]) replaces the nominal part | none |
//! | [`Mode::SobMap`] (5) | eq. 20 + learned friction map | `T_z_hat + F_map(qdot_d) + U_hat` ([`super::friction_map`]) |
//!
//! Modes 3-5 are not in the paper: they are the baselines and the learning estimator of
//! "Beyond the paper" in the README. The command sent to the actuator is the law clipped to
//! `+-u_max` ([`saturate`]).

use super::reference::ReferenceSample;
use super::sliding_surface::TrackingError;
use crate::plant::BallScrew;

/// Which law the controller applies (interface parameter `mode`).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// 0: sliding mode control, eq. 11 without the friction term.
    Smc = 0,
    /// 1: SMC with the friction state observer, eq. 20 without T_d_hat.
    Sob = 1,
    /// 2: SOB + RFNN estimator + approximation-error estimator, eq. 34.
    SobRfnr = 2,
    /// 3: SMC + disturbance observer on the nominal rigid body (no friction model).
    SmcDob = 3,
    /// 4: PID with velocity and acceleration feedforward.
    Pid = 4,
    /// 5: SOB + friction map learned over the desired velocity + U_hat (eq. 41).
    SobMap = 5,
}

impl TryFrom<i32> for Mode {
    type Error = String;
    fn try_from(value: i32) -> Result<Self, String> {
        match value {
            0 => Ok(Mode::Smc),
            1 => Ok(Mode::Sob),
            2 => Ok(Mode::SobRfnr),
            3 => Ok(Mode::SmcDob),
            4 => Ok(Mode::Pid),
            5 => Ok(Mode::SobMap),
            _ => Err(format!(
                "mode = {value} must be 0 (SMC), 1 (SOB), 2 (SOB+RFNR), 3 (SMC+DOB), 4 (PID) or 5 (SOB+map)"
            )),
        }
    }
}

impl Mode {
    /// Whether the law adds the observer's friction estimate T_z_hat.
    #[inline]
    pub fn uses_observer(self) -> bool {
        matches!(self, Mode::Sob | Mode::SobRfnr | Mode::SobMap)
    }
    /// Whether the law adds T_d_hat and U_hat (and so whether the RFNN runs).
    #[inline]
    pub fn uses_estimators(self) -> bool {
        matches!(self, Mode::SobRfnr)
    }
    /// Whether the law adds U_hat (eq. 41), so whether the estimator runs.
    #[inline]
    pub fn uses_approximation_error(self) -> bool {
        matches!(self, Mode::SobRfnr | Mode::SobMap)
    }
}

/// Sliding-mode gains: c1 (1/s), c2 (1/s^2) of eq. 9 and beta (N.m.s/rad) of eq. 11.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct SlidingModeGains {
    pub c1: f64,
    pub c2: f64,
    pub beta: f64,
}

/// `J*(qddot_d + c1*edot + c2*e)`: the inertia times the reference part of sdot. It appears in
/// eq. 11 and again in eq. 38, so it is computed once.
#[inline]
pub fn inertial_feedforward(
    nominal: &BallScrew,
    gains: &SlidingModeGains,
    reference: &ReferenceSample,
    error: &TrackingError,
) -> f64 {
    nominal.inertia * (reference.acceleration + gains.c1 * error.velocity + gains.c2 * error.position)
}

/// The part common to all laws (eq. 11 without T_z):
/// `J*(c1*edot + qddot_d + c2*e) + sigma3*qdot + beta*s`, `sigma3 = sigma1 + sigma2`.
#[inline]
pub fn nominal_torque(
    nominal: &BallScrew,
    gains: &SlidingModeGains,
    reference: &ReferenceSample,
    error: &TrackingError,
    velocity: f64,
    sliding: f64,
) -> f64 {
    nominal_torque_from(nominal, gains, inertial_feedforward(nominal, gains, reference, error), velocity, sliding)
}

/// [`nominal_torque`] from its feedforward part `J*(qddot_d + c1*edot + c2*e)` computed
/// already (the controller keeps it for eq. 38).
#[inline]
pub fn nominal_torque_from(nominal: &BallScrew, gains: &SlidingModeGains, feedforward: f64, velocity: f64, sliding: f64) -> f64 {
    let sigma3 = nominal.friction.damping + nominal.friction.viscous;
    feedforward + sigma3 * velocity + gains.beta * sliding
}

/// Friction-compensation terms a law may add to the nominal torque (N.m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Compensation {
    /// `T_z_hat = Phi(qdot)*z_hat` (eq. 20).
    pub friction_state: f64,
    /// `T_d_hat`, the RFNN output (eqs. 21-28).
    pub lumped_uncertainty: f64,
    /// `U_hat`, the approximation-error estimate (eq. 41).
    pub approximation_error: f64,
    /// `d_hat` of the disturbance observer (mode 3).
    pub disturbance: f64,
    /// `F_map(qdot_d)`, the learned friction map (mode 5).
    pub friction_map: f64,
}

/// The unsaturated law of `mode`: eq. 11 (no friction term), eq. 20 (without T_d_hat), eq. 34,
/// or a baseline. For [`Mode::Pid`] `nominal_torque` is the PID torque, which stands alone.
#[inline]
pub fn control_law(mode: Mode, nominal_torque: f64, compensation: &Compensation) -> f64 {
    match mode {
        Mode::Smc | Mode::Pid => nominal_torque,
        Mode::SmcDob => nominal_torque + compensation.disturbance,
        Mode::SobMap => {
            nominal_torque + compensation.friction_state + compensation.friction_map + compensation.approximation_error
        }
        Mode::Sob => nominal_torque + compensation.friction_state,
        Mode::SobRfnr => {
            nominal_torque
                + compensation.friction_state
                + compensation.lumped_uncertainty
                + compensation.approximation_error
        }
    }
}

/// Actuator saturation: `u` clipped to `[-u_max, u_max]` (NaN passes through).
#[inline]
pub fn saturate(u: f64, u_max: f64) -> f64 {
    u.clamp(-u_max, u_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::lugre::LuGreParams;

    #[test]
    fn mode_from_integer() {
        assert_eq!(Mode::try_from(0), Ok(Mode::Smc));
        assert_eq!(Mode::try_from(1), Ok(Mode::Sob));
        assert_eq!(Mode::try_from(2), Ok(Mode::SobRfnr));
        assert_eq!(Mode::try_from(5), Ok(Mode::SobMap));
        assert!(Mode::try_from(6).unwrap_err().starts_with("mode = 6"));
        assert!(Mode::try_from(-1).is_err());
        assert_eq!(Mode::SobRfnr as i32, 2);
    }

    #[test]
    fn laws_add_their_terms() {
        let plant = BallScrew::paper();
        let gains = SlidingModeGains { c1: 2.0, c2: 1.0, beta: 60.0 };
        let r = ReferenceSample { position: 0.1, velocity: 0.02, acceleration: 0.3 };
        let err = TrackingError { position: 1e-3, velocity: -2e-3 };
        let u0 = nominal_torque(&plant, &gains, &r, &err, 0.022, 0.5);
        let expected = 0.246 * (2.0 * -2e-3 + 0.3 + 1.0 * 1e-3) + (4.7 + 0.05) * 0.022 + 60.0 * 0.5;
        assert!((u0 - expected).abs() < 1e-14);
        let c = Compensation {
            friction_state: 0.1,
            lumped_uncertainty: 0.01,
            approximation_error: 0.001,
            disturbance: 0.2,
            friction_map: 0.03,
        };
        assert_eq!(control_law(Mode::Smc, u0, &c), u0);
        assert_eq!(control_law(Mode::Sob, u0, &c), u0 + 0.1);
        assert_eq!(control_law(Mode::SobRfnr, u0, &c), u0 + 0.1 + 0.01 + 0.001);
        assert_eq!(control_law(Mode::SmcDob, u0, &c), u0 + 0.2);
        assert_eq!(control_law(Mode::Pid, u0, &c), u0);
        assert_eq!(control_law(Mode::SobMap, u0, &c), u0 + 0.1 + 0.03 + 0.001);
        let _ = LuGreParams::paper();
    }

    #[test]
    fn saturation() {
        assert_eq!(saturate(5.0, 3.0), 3.0);
        assert_eq!(saturate(-5.0, 3.0), -3.0);
        assert_eq!(saturate(1.5, 3.0), 1.5);
        assert!(saturate(f64::NAN, 3.0).is_nan());
    }
}
