//! Sample-period-aware gains: the design bandwidths capped by what the sample can follow
//! (interface `bandwidth_cap = 1`; the rule and its stability map are in docs/sampling.md).
//!
//! The paper's gains are continuous-time gains. A held sample turns the reaching law of eq. 11
//! into explicit Euler on `J*sdot = -beta*s`, `s_k+1 = (1 - a)*s_k` with `a = beta*h/J`: stable
//! for a < 2, and one sample of delay leaves `z^2 - z + a` (stable for a < 1). The paper sits at
//! a = 0.98 (beta 60, h 4 ms, J 0.246); at 8 ms a = 1.95 and a plant 20 % lighter than its
//! nominal model leaves the window. So the reaching bandwidth `beta/J` is capped at
//! `REACHING_LIMIT/h` (a <= 1), and every other gain is scaled as the power of a bandwidth it
//! is, by the same ratio `r = beta_eff/beta`, so that the loop keeps the shape the defaults give
//! it at 4 ms:
//! - bandwidths (beta, pid_kd, dob_bandwidth): `* r`;
//! - gains of one integration on top of the reaching loop (eta of eq. 41, the RFNN learning
//!   rates, pid_kp, the friction map's rate): `* r^2` (e.g. `sqrt(eta/J)` is a frequency);
//! - pid_ki: `* r^3`.
//!
//! The observer's cross term `Phi(qdot)*s` in eq. 38 (the term that makes the error dynamics
//! skew-symmetric for the Lyapunov proof, `sigma1*z_tilde' = -sigma0*z_tilde - Phi*s`) couples
//! z_tilde and s at `w_c = |Phi|/sqrt(J*sigma1)`, about 200 rad/s at the reference's top speed
//! whatever beta is; held over 8-10 ms that loop is unstable. It is weighted by
//! `kappa = min(1, (COUPLING_LIMIT/(w_c*h))^2)`, so that the coupling's frequency stays below
//! `COUPLING_LIMIT/h`; with kappa = 0 the error dynamics are a cascade (z_tilde decays at
//! sigma0/sigma1 whatever s does, and drives s through Phi*z_tilde), stable for any h.
//!
//! At the paper's 4 ms with its defaults r = 1 and kappa >= 0.996 everywhere on the reference
//! (w_c*h <= 0.80): the paper's loop is unchanged there.
//!
//! Five more rules came from the default Monte Carlo sweep (docs/sampling.md, "The rules with
//! the velocity observer and the computation delay"): the RFNN's input scales are divided by r
//! (times `OBSERVED_RFNN_INPUT_FACTOR` with the velocity observer), the cross term's limit is
//! `OBSERVED_COUPLING_LIMIT` with the velocity observer, the delayed law's reaching limit is
//! `DELAYED_REACHING_LIMIT` where the cap acts, the PID's torque per told encoder count is at
//! most `PID_COUNT_TORQUE_LIMIT`, and with the velocity observer and the delay Phi is taken at
//! the reference velocity ([`phi_at_reference`]).

use super::pid::PidGains;
use super::rfnn::LearningRates;
use crate::plant::BallScrew;

/// Largest `a = beta*h/J` of the reaching law: the held-sample pole `1 - a` stays >= 0.
pub const REACHING_LIMIT: f64 = 1.0;
/// `REACHING_LIMIT` of a law with the computation delay, once the cap acts (beta*h/J above
/// `REACHING_LIMIT`; below, the design's gains stay, so the paper's 4 ms loop in a Jacobi master
/// is the paper's). Its predictor is exact for the nominal J only: on a plant lighter by a
/// factor rho the true `a` is the nominal one over rho, and the delayed loop leaves its window
/// near a = 1. 0.8 keeps the true a <= 1 down to the sweep's lightest plant (J - 20 %). Measured
/// on the default sweep, chatter with computation_delay 1 of SOB+RFNR 6 -> 2 %, SMC+DOB
/// 5 -> 1 %; it costs SOB+RFNR's RMS e with the delay 25-55 % at 8-10 ms (docs/sampling.md).
pub const DELAYED_REACHING_LIMIT: f64 = 0.8;
/// Largest `w_c*h` of the observer's Phi*s coupling kept at full weight (docs/sampling.md).
pub const COUPLING_LIMIT: f64 = 0.8;
/// `COUPLING_LIMIT` when the law's velocity comes from the velocity observer (velocity_source =
/// 2): the z_tilde <-> s loop then closes through the observer's estimate, and measured on the
/// default sweep (computation_delay 1, h 7-10 ms) 0.8 leaves it oscillating at 0.8/h
/// (docs/sampling.md).
pub const OBSERVED_COUPLING_LIMIT: f64 = 0.5;
/// Factor on the RFNN's input scales (rfnn_e_scale, rfnn_edot_scale) when the law's velocity
/// comes from the velocity observer: the RFNN then learns a smooth function of e and edot rather
/// than the estimate's lag and noise, and its output's slope in edot (a velocity feedback gain on
/// top of beta) stays small (docs/sampling.md).
pub const OBSERVED_RFNN_INPUT_FACTOR: f64 = 10.0;
/// Largest change of u (N.m) one encoder count may make through the PID's kp (mode 4, with
/// `q_encoder_counts` told). At 40,000 counts the default kp of 5682 N.m/rad makes 0.89 N.m a
/// count, and the PID hunted between counts: the default sweep's PID+FF chattered in 8.6 % of
/// the draws, 0 % with this limit (2.2 % with 0.5, 0 % with 0.15; docs/sampling.md).
pub const PID_COUNT_TORQUE_LIMIT: f64 = 0.3;
/// Largest ratio of the U_hat loop's frequency `sqrt(eta/J)` to the velocity observer's
/// bandwidth (velocity_source = 2): the adaptation must not outrun the velocity it is fed.
pub const ADAPTATION_LIMIT: f64 = 0.9;

/// The largest `a = beta*h/J`: `REACHING_LIMIT`, or `DELAYED_REACHING_LIMIT` for a law with
/// the computation delay.
#[inline]
pub fn reaching_limit(delayed: bool) -> f64 {
    if delayed { DELAYED_REACHING_LIMIT } else { REACHING_LIMIT }
}

/// The factor r that caps `gain/J`: 1 while `gain*h/J <= REACHING_LIMIT`, else
/// `limit*J/(gain*h)` with `limit` from [`reaching_limit`] (so the delayed law's a steps from
/// REACHING_LIMIT down to DELAYED_REACHING_LIMIT where the cap starts to act).
#[inline]
pub fn bandwidth_ratio(gain: f64, inertia: f64, sample_period: f64, delayed: bool) -> f64 {
    // The delayed law's own limit takes over only where the cap acts at all (a > REACHING_LIMIT):
    // below, the gains stay the design's (the paper's 4 ms loop in a Jacobi master).
    if gain * sample_period <= REACHING_LIMIT * inertia {
        return 1.0;
    }
    reaching_limit(delayed) * inertia / sample_period / gain
}

/// The gains the sampled law uses, from the parameters as given.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct EffectiveGains {
    /// beta*r (N.m.s/rad).
    pub beta: f64,
    /// eta*r^2 (N.m/rad).
    pub eta: f64,
    /// The RFNN learning rates * r^2.
    pub rates: LearningRates,
    /// The ratio r itself.
    pub ratio: f64,
    /// The factor of the adaptation gains: r^2, times the velocity observer's limit.
    pub adaptation: f64,
    /// The factor of the RFNN's input scales: `1/r` (its output's slopes in e and edot are
    /// gains like beta), times `OBSERVED_RFNN_INPUT_FACTOR` with the velocity observer.
    pub rfnn_input_scale: f64,
}

impl EffectiveGains {
    /// `enabled = false`: the gains as given (the paper's continuous-time gains used as such).
    /// `velocity_bandwidth`: the velocity observer's bandwidth (rad/s) when the law uses it
    /// (velocity_source = 2); the adaptation gains are then slowed further, so that the U_hat
    /// loop `sqrt(eta/J)` stays below `ADAPTATION_LIMIT` times it.
    pub fn new(
        enabled: bool,
        nominal: &BallScrew,
        sample_period: f64,
        beta: f64,
        eta: f64,
        rates: LearningRates,
        velocity_bandwidth: Option<f64>,
        delayed: bool,
    ) -> Self {
        let r = if enabled { bandwidth_ratio(beta, nominal.inertia, sample_period, delayed) } else { 1.0 };
        let mut r2 = r * r;
        if let (true, Some(w)) = (enabled, velocity_bandwidth) {
            let adaptation = (eta * r2 / nominal.inertia).sqrt();
            let limit = ADAPTATION_LIMIT * w;
            if adaptation > limit {
                r2 *= (limit / adaptation) * (limit / adaptation);
            }
        }
        EffectiveGains {
            beta: beta * r,
            eta: eta * r2,
            rates: LearningRates {
                output_weight: rates.output_weight * r2,
                centre: rates.centre * r2,
                width: rates.width * r2,
                recurrent: rates.recurrent * r2,
            },
            ratio: r,
            adaptation: r2,
            rfnn_input_scale: if enabled && velocity_bandwidth.is_some() { OBSERVED_RFNN_INPUT_FACTOR / r } else { 1.0 / r },
        }
    }
}

/// PID gains of mode 4 with their own ratio (from kd, its bandwidth-like gain): kd*r, kp*r^2,
/// ki*r^3. With a told encoder of `encoder_counts` (> 0) the ratio is lowered further until one
/// count moves u by at most `PID_COUNT_TORQUE_LIMIT` through kp.
pub fn pid_gains(enabled: bool, nominal: &BallScrew, sample_period: f64, gains: PidGains, delayed: bool, encoder_counts: i32) -> PidGains {
    let mut r = if enabled { bandwidth_ratio(gains.kd, nominal.inertia, sample_period, delayed) } else { 1.0 };
    if enabled && encoder_counts > 0 {
        let count = core::f64::consts::TAU / f64::from(encoder_counts);
        let per_count = gains.kp * r * r * count;
        if per_count > PID_COUNT_TORQUE_LIMIT {
            r *= (PID_COUNT_TORQUE_LIMIT / per_count).sqrt();
        }
    }
    PidGains { kp: gains.kp * r * r, ki: gains.ki * r * r * r, kd: gains.kd * r }
}

/// Whether Phi (eq. 7) is evaluated at the reference velocity qdot_d instead of the law's
/// velocity. `T_z_hat = Phi(qdot)*z_hat` is a function of the velocity with the slope
/// `Phi'(qdot)*z_hat`, about -3700*z_hat N.m.s/rad at 0.015 rad/s: a velocity feedback that
/// grows with z_hat. On a plant with 2-3x the nominal friction z_hat is 8-9 mrad and the slope
/// -30 N.m.s/rad, and with the velocity observer and the computation delay it drove a period-2
/// oscillation of u (traced on the default sweep; docs/sampling.md). At qdot_d it feeds nothing
/// back. Measured on the default sweep: SOB's chatter with the observer and the delay 22 -> 0 %,
/// SOB+RFNR's success there 89 -> 86 %. With the exact velocity it is worse (SOB+RFNR chatters in
/// half the delayed draws), so it is kept to that case.
pub fn phi_at_reference(enabled: bool, delayed: bool, observed_velocity: bool) -> bool {
    enabled && delayed && observed_velocity
}

/// The disturbance observer's filter bandwidth of mode 3, capped at `COUPLING_LIMIT/h`
/// (200 rad/s at 4 ms, the default, unchanged).
pub fn dob_bandwidth(enabled: bool, sample_period: f64, bandwidth: f64) -> f64 {
    if enabled { bandwidth.min(COUPLING_LIMIT / sample_period) } else { bandwidth }
}

/// `(COUPLING_LIMIT/h)^2*J*sigma1` (`OBSERVED_COUPLING_LIMIT` with the velocity observer): kappa
/// of the observer's cross term is `min(1, this/Phi^2)` ([`coupling_weight`]); infinite when the
/// cap is off.
pub fn coupling_limit_squared(enabled: bool, nominal: &BallScrew, sample_period: f64, observed_velocity: bool) -> f64 {
    if enabled {
        let limit = if observed_velocity { OBSERVED_COUPLING_LIMIT } else { COUPLING_LIMIT };
        let w = limit / sample_period;
        w * w * nominal.inertia * nominal.friction.damping
    } else {
        f64::INFINITY
    }
}

/// kappa = `min(1, limit_squared/Phi^2)` (module documentation).
#[inline]
pub fn coupling_weight(limit_squared: f64, phi: f64) -> f64 {
    let phi2 = phi * phi;
    if phi2 > limit_squared { limit_squared / phi2 } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rates() -> LearningRates {
        LearningRates { output_weight: 1e4, centre: 1.0, width: 1.0, recurrent: 1.0 }
    }

    #[test]
    fn the_papers_gains_are_unchanged_at_4_ms() {
        let g = EffectiveGains::new(true, &BallScrew::paper(), 0.004, 60.0, 2000.0, rates(), None, false);
        assert_eq!((g.beta, g.eta, g.ratio), (60.0, 2000.0, 1.0));
        assert_eq!(dob_bandwidth(true, 0.004, 200.0), 200.0);
        let pid = PidGains { kp: 5682.0, ki: 1.662e5, kd: 60.0 };
        assert_eq!(pid_gains(true, &BallScrew::paper(), 0.004, pid, false, 0), pid);
    }

    #[test]
    fn the_reaching_pole_stays_at_or_above_zero_and_the_powers_follow() {
        for h in [0.005, 0.008, 0.01, 0.05] {
            let g = EffectiveGains::new(true, &BallScrew::paper(), h, 60.0, 2000.0, rates(), None, false);
            let a = g.beta * h / BallScrew::paper().inertia;
            assert!((a - REACHING_LIMIT).abs() < 1e-12, "h {h}: a = {a}");
            let r = g.ratio;
            assert!(r < 1.0);
            assert!((g.eta - 2000.0 * r * r).abs() < 1e-9 && (g.rates.output_weight - 1e4 * r * r).abs() < 1e-6);
        }
        let off = EffectiveGains::new(false, &BallScrew::paper(), 0.01, 60.0, 2000.0, rates(), Some(50.0), false);
        assert_eq!((off.beta, off.eta), (60.0, 2000.0));
    }

    #[test]
    fn the_delayed_law_is_capped_lower_once_the_cap_acts() {
        let p = BallScrew::paper();
        // At the paper's 4 ms (a = 0.98) the delayed law keeps the paper's gains.
        let at_4 = EffectiveGains::new(true, &p, 0.004, 60.0, 2000.0, rates(), None, true);
        assert_eq!((at_4.beta, at_4.ratio), (60.0, 1.0));
        for h in [0.005, 0.008, 0.01] {
            let delayed = EffectiveGains::new(true, &p, h, 60.0, 2000.0, rates(), None, true);
            let undelayed = EffectiveGains::new(true, &p, h, 60.0, 2000.0, rates(), None, false);
            let a = |g: &EffectiveGains| g.beta * h / p.inertia;
            assert!((a(&delayed) - DELAYED_REACHING_LIMIT).abs() < 1e-12, "h {h}: {}", a(&delayed));
            assert!((a(&undelayed) - REACHING_LIMIT).abs() < 1e-12, "h {h}: {}", a(&undelayed));
        }
        let pid = PidGains { kp: 5682.0, ki: 1.662e5, kd: 60.0 };
        assert!((pid_gains(true, &p, 0.01, pid, true, 0).kd * 0.01 / p.inertia - DELAYED_REACHING_LIMIT).abs() < 1e-12);
        // A told 40,000-count encoder: one count moves u by PID_COUNT_TORQUE_LIMIT through kp,
        // with ki and kd following as powers of the same ratio; a fine encoder changes nothing.
        let coarse = pid_gains(true, &p, 0.004, pid, false, 40_000);
        let count = std::f64::consts::TAU / 40_000.0;
        assert!((coarse.kp * count - PID_COUNT_TORQUE_LIMIT).abs() < 1e-12, "{}", coarse.kp * count);
        let r = coarse.kd / pid.kd;
        assert!((coarse.kp - pid.kp * r * r).abs() < 1e-9 && (coarse.ki - pid.ki * r * r * r).abs() < 1e-6);
        assert_eq!(pid_gains(true, &p, 0.004, pid, false, 10_000_000), pid);
        assert_eq!(pid_gains(false, &p, 0.004, pid, false, 40_000), pid);
    }

    #[test]
    fn the_rfnn_inputs_scale_with_1_over_r_and_the_observer() {
        let p = BallScrew::paper();
        let at_4 = EffectiveGains::new(true, &p, 0.004, 60.0, 2000.0, rates(), None, false);
        assert_eq!(at_4.rfnn_input_scale, 1.0);
        let at_10 = EffectiveGains::new(true, &p, 0.01, 60.0, 2000.0, rates(), None, false);
        assert!((at_10.rfnn_input_scale * at_10.ratio - 1.0).abs() < 1e-12);
        let observed = EffectiveGains::new(true, &p, 0.004, 60.0, 2000.0, rates(), Some(50.0), false);
        assert_eq!(observed.rfnn_input_scale, OBSERVED_RFNN_INPUT_FACTOR);
        let off = EffectiveGains::new(false, &p, 0.01, 60.0, 2000.0, rates(), Some(50.0), false);
        assert_eq!(off.rfnn_input_scale, 1.0);
        // The observer's cross-term limit: 0.5/h instead of 0.8/h.
        let ratio = coupling_limit_squared(true, &p, 0.008, true) / coupling_limit_squared(true, &p, 0.008, false);
        assert!((ratio - (OBSERVED_COUPLING_LIMIT / COUPLING_LIMIT).powi(2)).abs() < 1e-12);
    }

    #[test]
    fn with_the_velocity_observer_the_adaptation_stays_below_its_bandwidth() {
        let p = BallScrew::paper();
        let g = EffectiveGains::new(true, &p, 0.004, 60.0, 2000.0, rates(), Some(50.0), false);
        assert_eq!(g.beta, 60.0);
        assert!(((g.eta / p.inertia).sqrt() - ADAPTATION_LIMIT * 50.0).abs() < 1e-9, "{}", g.eta);
        assert!((g.rates.output_weight / 1e4 - g.eta / 2000.0).abs() < 1e-12);
        // A fast observer leaves the gains alone.
        let fast = EffectiveGains::new(true, &p, 0.004, 60.0, 2000.0, rates(), Some(500.0), false);
        assert_eq!(fast.eta, 2000.0);
    }

    #[test]
    fn the_coupling_weight_caps_the_coupling_frequency() {
        let p = BallScrew::paper();
        for h in [0.004, 0.008, 0.01] {
            let limit = coupling_limit_squared(true, &p, h, false);
            for phi in [-400.0, -215.0, -50.0, 0.0, 86.4] {
                let kappa = coupling_weight(limit, phi);
                let w = (kappa * phi * phi / (p.inertia * p.friction.damping)).sqrt();
                assert!(w * h <= COUPLING_LIMIT * (1.0 + 1e-12), "h {h} phi {phi}: w*h = {}", w * h);
                assert!(kappa <= 1.0 && kappa > 0.0);
            }
        }
        // The paper's top speed (Phi ~ -215.5) at 4 ms: within 0.5 % of full weight.
        assert!(coupling_weight(coupling_limit_squared(true, &p, 0.004, false), -215.5) > 0.995);
        assert_eq!(coupling_weight(coupling_limit_squared(false, &p, 0.01, false), -1e4), 1.0);
    }
}
