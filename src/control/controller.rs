//! The sampled friction controller of section 2: sliding surface (eq. 9), law (eqs. 11/20/34),
//! friction state observer (eqs. 37-38), RFNN estimator (eqs. 21-33) and approximation-error
//! estimator (eq. 41), tied together.
//!
//! **Sample-time ordering.** At a sample instant t_k:
//! 1. the output is computed from the states at t_k (integral I_k, observer w_k, U_hat_k, RFNN
//!    parameters and memory O(k-1)) and the inputs at t_k (q_k, qdot_k, reference at t_k):
//!    `u_k = sat(law(t_k))`. This is [`FrictionController::control`]; it changes nothing, so a
//!    master may call it as often as it likes (direct feedthrough);
//! 2. the states are advanced to t_{k+1} using the inputs at t_k and the applied u_k, which is
//!    held over [t_k, t_{k+1}) by the actuator: I by forward Euler with conditional integration,
//!    w by the exact exponential step of eq. 38 fed u_k, U_hat by forward Euler of eq. 41, the RFNN
//!    memory becomes O(k) and the parameters take one gradient step with delta_k.
//!    This is [`FrictionController::advance_sample`], which also returns the output of step 1.
//!
//! No state depends on an input later than its own sample, so the controller is causal and its
//! output at t_k is a function of the inputs at t_k (no hidden one-sample delay in u): the usual
//! order of a sampled loop (read sensors, compute and write u, then update the estimators).
//!
//! **Anti-windup.** Every integrator that feeds u (the integral of e, U_hat, the RFNN learning) is
//! frozen for a sample in which the unsaturated law is beyond +-u_max and its integrand would push
//! it further ([`integration_allowed`]). The observer is not frozen: it is fed the applied
//! (saturated) torque and stays consistent with the plant through saturation.
//!
//! The per-sample path allocates nothing; a sample costs about a dozen exponentials/divisions.

use super::adaptive::ApproximationErrorEstimator;
use super::bandwidth_cap::{self, EffectiveGains};
use super::disturbance_observer::DisturbanceObserver;
use super::friction_map::{FrictionMap, FrictionMapConfig, MapPoint};
use super::pid::{Pid, PidGains};
use super::laws::{
    control_law, inertial_feedforward, nominal_torque_from, saturate, Compensation, Mode, SlidingModeGains,
};
use super::observer::{FrictionStateObserver, ObserverInputs};
use super::reference::{ReferenceSample, ReferenceSource};
use super::rfnn::{LearningRates, LearningSignal, Rfnn, RfnnConfig, RfnnForward};
use super::sliding_surface::{integration_allowed, tracking_error, SlidingSurface, TrackingError};
use super::encoder::count_centre_offset;
use super::velocity::{VelocityEstimator, VelocitySource};
use crate::plant::BallScrew;

/// Parameters of the controller; field names follow docs/interface.md (FrictionController), and
/// [`Default`] gives its defaults.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// 0 = SMC, 1 = SOB, 2 = SOB+RFNR ([`Mode`]).
    pub mode: i32,
    /// 0 = external reference inputs, 1 = paper profile ([`ReferenceSource`]).
    pub reference: i32,
    /// Sampling period (s).
    pub sample_period: f64,
    /// Nominal model: J and the LuGre parameters sigma0, sigma1, sigma2, T_c, T_s, qdot_s,
    /// stribeck_exponent.
    pub nominal: BallScrew,
    /// c1 (1/s), eq. 9.
    pub c1: f64,
    /// c2 (1/s^2), eq. 9.
    pub c2: f64,
    /// beta (N.m.s/rad), eq. 11.
    pub beta: f64,
    /// k1, eq. 37.
    pub k1: f64,
    /// eta (N.m/rad), eq. 41.
    pub eta: f64,
    /// Actuator limit (N.m).
    pub u_max: f64,
    /// RFNN input normalisation of e (rad).
    pub rfnn_e_scale: f64,
    /// RFNN input normalisation of edot (rad/s).
    pub rfnn_edot_scale: f64,
    /// Learning rates per second.
    pub rfnn_lr_w: f64,
    pub rfnn_lr_m: f64,
    pub rfnn_lr_sigma: f64,
    pub rfnn_lr_r: f64,
    /// Seed of the RFNN initialisation.
    pub rfnn_seed: i32,
    /// delta of the learning law (not an interface variable; default e).
    pub rfnn_learning_signal: LearningSignal,
    /// Filter bandwidth of the disturbance observer of mode 3 (rad/s).
    pub dob_bandwidth: f64,
    /// PID gains of mode 4.
    pub pid: PidGains,
    /// Friction map of mode 5.
    pub map: FrictionMapConfig,
    /// 0 = the qdot input, 1 = backward difference of q, 2 = observer ([`VelocitySource`]).
    pub velocity_source: i32,
    /// Pole of the velocity observer (rad/s), see [`super::velocity`].
    pub velocity_observer_bandwidth: f64,
    /// Cap the design bandwidths by the sample period ([`super::bandwidth_cap`]).
    pub bandwidth_cap: bool,
    /// Counts per revolution of the encoder read as the q input, 0 = q used as is
    /// ([`super::encoder`]).
    pub q_encoder_counts: i32,
    /// `computation_delay = 1`: u on [t_k, t_k+1) is computed at t_k-1
    /// ([`super::delayed::ComputationDelay`], run by the FMU); the sample-period rule leaves the
    /// delayed reaching law its own margin ([`super::bandwidth_cap`]).
    pub computation_delay: bool,
}

impl Default for ControllerParams {
    /// The FrictionController FMU's defaults: its declared start values
    /// (src/models/friction_controller/variables.rs).
    fn default() -> Self {
        use crate::models::friction_controller::{parameters, START_VALUES};
        parameters(&START_VALUES).expect("the declared start values are valid parameters")
    }
}

impl ControllerParams {
    /// The RFNN learning rates per second (`rfnn_lr_*`).
    pub fn learning_rates(&self) -> LearningRates {
        LearningRates {
            output_weight: self.rfnn_lr_w,
            centre: self.rfnn_lr_m,
            width: self.rfnn_lr_sigma,
            recurrent: self.rfnn_lr_r,
        }
    }

    /// The velocity observer's bandwidth when the law uses it (velocity_source = 2).
    pub fn observed_velocity_bandwidth(&self) -> Option<f64> {
        (self.velocity_source == VelocitySource::Observer as i32).then_some(self.velocity_observer_bandwidth)
    }

    /// beta, eta and the RFNN rates the sampled law uses ([`bandwidth_cap`]).
    pub fn effective_gains(&self) -> EffectiveGains {
        let observed_velocity = self.observed_velocity_bandwidth();
        EffectiveGains::new(
            self.bandwidth_cap,
            &self.nominal,
            self.sample_period,
            self.beta,
            self.eta,
            self.learning_rates(),
            observed_velocity,
            self.computation_delay,
        )
    }

    /// Checks every parameter; the message names the first offending one by its interface name.
    pub fn validate(&self) -> Result<(), String> {
        Mode::try_from(self.mode)?;
        ReferenceSource::try_from(self.reference)?;
        VelocitySource::try_from(self.velocity_source)?;
        let reals: [(&str, f64); 21] = [
            ("velocity_observer_bandwidth", self.velocity_observer_bandwidth),
            ("dob_bandwidth", self.dob_bandwidth),
            ("pid_kp", self.pid.kp),
            ("pid_ki", self.pid.ki),
            ("pid_kd", self.pid.kd),
            ("map_velocity_range", self.map.velocity_range),
            ("map_rate", self.map.rate),
            ("map_leakage", self.map.leakage),
            ("sample_period", self.sample_period),
            ("J", self.nominal.inertia),
            ("c1", self.c1),
            ("c2", self.c2),
            ("beta", self.beta),
            ("k1", self.k1),
            ("eta", self.eta),
            ("u_max", self.u_max),
            ("rfnn_e_scale", self.rfnn_e_scale),
            ("rfnn_edot_scale", self.rfnn_edot_scale),
            ("rfnn_lr_w", self.rfnn_lr_w),
            ("rfnn_lr_m", self.rfnn_lr_m),
            ("rfnn_lr_sigma", self.rfnn_lr_sigma),
        ];
        for (name, value) in reals.iter().chain(&[("rfnn_lr_r", self.rfnn_lr_r)]) {
            if !value.is_finite() {
                return Err(format!("{name} = {value} is not finite"));
            }
        }
        self.nominal.friction.validate(crate::plant::lugre::LuGreParams::NAMES)?;
        let positive = |name: &str, v: f64| {
            if v > 0.0 { Ok(()) } else { Err(format!("{name} = {v} must be > 0")) }
        };
        let non_negative = |name: &str, v: f64| {
            if v >= 0.0 { Ok(()) } else { Err(format!("{name} = {v} must be >= 0")) }
        };
        positive("sample_period", self.sample_period)?;
        positive("J", self.nominal.inertia)?;
        // The observer divides by sigma1 (eqs. 37-38), so it must be strictly positive here.
        if self.nominal.friction.damping.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(format!(
                "sigma1 = {} must be > 0 (the observer divides by it)",
                self.nominal.friction.damping
            ));
        }
        positive("c1", self.c1)?;
        non_negative("c2", self.c2)?;
        positive("beta", self.beta)?;
        non_negative("k1", self.k1)?;
        non_negative("eta", self.eta)?;
        positive("u_max", self.u_max)?;
        positive("rfnn_e_scale", self.rfnn_e_scale)?;
        positive("rfnn_edot_scale", self.rfnn_edot_scale)?;
        non_negative("rfnn_lr_w", self.rfnn_lr_w)?;
        non_negative("rfnn_lr_m", self.rfnn_lr_m)?;
        non_negative("rfnn_lr_sigma", self.rfnn_lr_sigma)?;
        non_negative("rfnn_lr_r", self.rfnn_lr_r)?;
        positive("dob_bandwidth", self.dob_bandwidth)?;
        non_negative("pid_kp", self.pid.kp)?;
        non_negative("pid_ki", self.pid.ki)?;
        non_negative("pid_kd", self.pid.kd)?;
        positive("map_velocity_range", self.map.velocity_range)?;
        non_negative("map_rate", self.map.rate)?;
        non_negative("map_leakage", self.map.leakage)?;
        positive("velocity_observer_bandwidth", self.velocity_observer_bandwidth)?;
        if self.q_encoder_counts < 0 {
            return Err(format!("q_encoder_counts = {} must be >= 0 (0: the q input is used as it is)", self.q_encoder_counts));
        }
        Ok(())
    }
}

/// The controller outputs at one instant (names as in docs/interface.md, plus a few diagnostics).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Torque command, saturated to +-u_max (N.m).
    pub u: f64,
    /// The law before saturation (N.m).
    pub u_unsaturated: f64,
    /// Reference in use, q_d (rad), and its derivatives.
    pub q_d: f64,
    pub qdot_d: f64,
    pub qddot_d: f64,
    /// e = q_d - q (rad), eq. 10.
    pub e: f64,
    /// edot = qdot_d - qdot (rad/s).
    pub edot: f64,
    /// Sliding variable s (rad/s), eq. 9.
    pub s: f64,
    /// Phi(qdot) of the nominal model (N.m/rad), eq. 7.
    pub phi: f64,
    /// Observer estimate z_hat (rad), eq. 37. Computed in every mode, applied from mode 1 on.
    pub z_hat: f64,
    /// `T_z_hat = Phi(qdot)*z_hat` (N.m). In mode 0 it is reported but not applied.
    pub t_z_hat: f64,
    /// RFNN estimate T_d_hat (N.m); 0 unless mode 2.
    pub t_d_hat: f64,
    /// U_hat (N.m), eq. 41; 0 unless mode 2 or 5.
    pub u_hat: f64,
    /// Disturbance observer estimate d_hat (N.m); 0 unless mode 3.
    pub t_dob: f64,
    /// Learned friction map F_map(qdot_d) (N.m); 0 unless mode 5.
    pub t_map: f64,
    /// The velocity the law used (rad/s): the qdot input, or its estimate ([`VelocitySource`]).
    pub qdot_hat: f64,
}

/// The law evaluated at a sample instant, with the intermediate values that the state
/// update reuses ([`FrictionController::evaluate`], [`FrictionController::commit`]).
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    output: ControlOutput,
    error: TrackingError,
    /// The position input (rad) and the velocity the law used (rad/s).
    position: f64,
    velocity: f64,
    inertial_feedforward: f64,
    rfnn_pass: RfnnForward,
    map_point: Option<MapPoint>,
}

/// The sampled controller. Plain data (`Copy`), no heap.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug)]
pub struct FrictionController {
    params: ControllerParams,
    mode: Mode,
    reference: ReferenceSource,
    /// c1, c2 and the effective beta ([`bandwidth_cap`]).
    gains: SlidingModeGains,
    /// The PID gains of mode 4 in use ([`bandwidth_cap::pid_gains`]).
    pid_gains: PidGains,
    surface: SlidingSurface,
    observer: FrictionStateObserver,
    approximation: ApproximationErrorEstimator,
    rfnn: Rfnn,
    disturbance_observer: DisturbanceObserver,
    pid: Pid,
    map: FrictionMap,
    velocity: VelocityEstimator,
    /// Added to the q input: half a count with `q_encoder_counts`, else 0.
    position_offset: f64,
    /// Phi of eqs. 11 and 38 at the reference velocity instead of the law's velocity: with the
    /// velocity observer and the computation delay ([`bandwidth_cap::phi_at_reference`]).
    phi_at_reference: bool,
}


impl Evaluation {
    pub fn output(&self) -> &ControlOutput {
        &self.output
    }
    /// The velocity the law used (rad/s).
    pub fn velocity(&self) -> f64 {
        self.velocity
    }
    /// The position the law used (rad): the q input, with `q_encoder_counts` the middle of its
    /// count.
    pub fn position(&self) -> f64 {
        self.position
    }
}

impl FrictionController {
    /// A controller at its initial state (all estimator states 0, RFNN from the seed).
    pub fn new(params: ControllerParams) -> Result<Self, String> {
        params.validate()?;
        let effective = params.effective_gains();
        let rfnn = Rfnn::new(
            RfnnConfig {
                error_scale: params.rfnn_e_scale * effective.rfnn_input_scale,
                error_rate_scale: params.rfnn_edot_scale * effective.rfnn_input_scale,
                rates: effective.rates,
                signal: params.rfnn_learning_signal,
            },
            params.rfnn_seed,
        );
        let (cap, h) = (params.bandwidth_cap, params.sample_period);
        Ok(FrictionController {
            params,
            mode: Mode::try_from(params.mode)?,
            reference: ReferenceSource::try_from(params.reference)?,
            gains: SlidingModeGains { c1: params.c1, c2: params.c2, beta: effective.beta },
            pid_gains: bandwidth_cap::pid_gains(cap, &params.nominal, h, params.pid, params.computation_delay, params.q_encoder_counts),
            surface: SlidingSurface::new(params.c1, params.c2),
            observer: FrictionStateObserver::new(
                &params.nominal,
                params.k1,
                h,
                bandwidth_cap::coupling_limit_squared(cap, &params.nominal, h, params.observed_velocity_bandwidth().is_some()),
            ),
            approximation: ApproximationErrorEstimator::new(effective.eta),
            rfnn,
            disturbance_observer: DisturbanceObserver::new(
                &params.nominal,
                h,
                bandwidth_cap::dob_bandwidth(cap, h, params.dob_bandwidth),
            ),
            pid: Pid::default(),
            map: FrictionMap::new(
                FrictionMapConfig { rate: params.map.rate * effective.adaptation, ..params.map },
                &params.nominal.friction,
                params.sample_period,
            ),
            velocity: VelocityEstimator::new(
                VelocitySource::try_from(params.velocity_source)?,
                &params.nominal,
                params.sample_period,
                params.velocity_observer_bandwidth,
                // A ramp residual follows the friction through a reversal; with the computation
                // delay it chatters at 8-10 ms, so the delayed law keeps the constant one
                // (docs/sensing.md).
                !params.computation_delay,
            ),
            position_offset: count_centre_offset(params.q_encoder_counts),
            phi_at_reference: bandwidth_cap::phi_at_reference(cap, params.computation_delay, params.observed_velocity_bandwidth().is_some()),
        })
    }

    /// Changes the tunable parameters (c1, c2, beta, k1, eta, u_max, the RFNN learning rates)
    /// from the next sample on, keeping every state (integral of e, w, U_hat, RFNN weights and
    /// memory). Refuses a change of any other parameter, or an invalid value, naming it; the
    /// controller is then unchanged.
    pub fn retune(&mut self, params: ControllerParams) -> Result<(), String> {
        params.validate()?;
        let fixed_part = ControllerParams {
            c1: self.params.c1,
            c2: self.params.c2,
            beta: self.params.beta,
            k1: self.params.k1,
            eta: self.params.eta,
            u_max: self.params.u_max,
            rfnn_lr_w: self.params.rfnn_lr_w,
            rfnn_lr_m: self.params.rfnn_lr_m,
            rfnn_lr_sigma: self.params.rfnn_lr_sigma,
            rfnn_lr_r: self.params.rfnn_lr_r,
            ..params
        };
        if fixed_part != self.params {
            return Err("only c1, c2, beta, k1, eta, u_max and the RFNN learning rates can change after initialization".into());
        }
        self.params = params;
        let effective = params.effective_gains();
        self.gains = SlidingModeGains { c1: params.c1, c2: params.c2, beta: effective.beta };
        self.surface.c1 = params.c1;
        self.surface.c2 = params.c2;
        self.observer.set_gain(params.k1);
        self.approximation.eta = effective.eta;
        // The RFNN's input scales stay those of initialisation: what it learnt keeps its meaning.
        self.rfnn.config.rates = effective.rates;
        Ok(())
    }

    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn sample_period(&self) -> f64 {
        self.params.sample_period
    }
    /// The RFNN with its current parameters and memory (read-only: centres, widths, recurrent
    /// and output weights, to see how much the learning law of eqs. 29-33 moved them).
    pub fn rfnn(&self) -> &Rfnn {
        &self.rfnn
    }
    /// The friction map of mode 5 (read-only).
    pub fn friction_map(&self) -> &FrictionMap {
        &self.map
    }
    /// Integral of e at the current sample (rad.s).
    pub fn error_integral(&self) -> f64 {
        self.surface.error_integral()
    }

    /// Evaluates the law at the sample instant `t` from the states now and the inputs `q`,
    /// `qdot` (the velocity input, used only with `velocity_source = 0`); changes nothing.
    #[inline]
    pub fn evaluate(&self, t: f64, q: f64, qdot: f64, external: &ReferenceSample) -> Evaluation {
        let q = self.position(q);
        self.evaluate_at_state(t, q, self.velocity.estimate(q, qdot), external)
    }

    /// The position the controller takes from its q input: with `q_encoder_counts`, the middle of
    /// the count the reading names ([`super::encoder`]).
    #[inline]
    fn position(&self, q: f64) -> f64 {
        q + self.position_offset
    }

    /// [`evaluate`](Self::evaluate) written over `evaluation`, in place: an evaluation is large,
    /// and the FMU keeps the one it serves each sample.
    #[inline]
    pub fn evaluate_into(&self, t: f64, q: f64, qdot: f64, external: &ReferenceSample, evaluation: &mut Evaluation) {
        let q = self.position(q);
        *evaluation = self.law(t, q, self.velocity.estimate(q, qdot), external);
    }

    /// The law at the shaft state (`q`, `qdot`) given as is, bypassing the velocity source (the
    /// computation delay evaluates it at a predicted state); changes nothing.
    #[inline(never)] // the one copy of the law for every caller but evaluate_into
    pub fn evaluate_at_state(&self, t: f64, q: f64, qdot: f64, external: &ReferenceSample) -> Evaluation {
        self.law(t, q, qdot, external)
    }

    /// [`evaluate_at_state`](Self::evaluate_at_state), inlined where it is written to a place
    /// that is not a local (the FMU's served evaluation) so that it is built there, not copied.
    #[inline(always)]
    fn law(&self, t: f64, q: f64, qdot: f64, external: &ReferenceSample) -> Evaluation {
        let nominal = &self.params.nominal;
        let reference = self.reference.sample(t, *external);
        let error = tracking_error(&reference, q, qdot);
        let s = self.surface.value(&error);
        let phi = nominal.friction.phi(if self.phi_at_reference { reference.velocity } else { qdot });
        let z_hat = self.observer.bristle_deflection_estimate(s, error.position);
        let t_z_hat = phi * z_hat;
        let (rfnn_pass, t_d_hat) = if self.mode.uses_estimators() {
            let pass = self.rfnn.forward(error.position, error.velocity);
            (pass, pass.output)
        } else {
            (RfnnForward::default(), 0.0)
        };
        let u_hat = if self.mode.uses_approximation_error() { self.approximation.estimate() } else { 0.0 };
        let t_dob = if self.mode == Mode::SmcDob { self.disturbance_observer.estimate_with(qdot) } else { 0.0 };
        let map_point = (self.mode == Mode::SobMap).then(|| self.map.locate(&reference));
        let t_map = map_point.map_or(0.0, |p| self.map.value(&p));
        let feedforward = inertial_feedforward(nominal, &self.gains, &reference, &error);
        let u_nominal = nominal_torque_from(nominal, &self.gains, feedforward, qdot, s);
        let compensation = Compensation {
            friction_state: t_z_hat,
            lumped_uncertainty: t_d_hat,
            approximation_error: u_hat,
            disturbance: t_dob,
            friction_map: t_map,
        };
        let base = match self.mode {
            Mode::Pid => self.pid.law(&self.pid_gains, nominal, &reference, &error),
            _ => u_nominal,
        };
        let u_unsaturated = control_law(self.mode, base, &compensation);
        Evaluation {
            output: ControlOutput {
                u: saturate(u_unsaturated, self.params.u_max),
                u_unsaturated,
                q_d: reference.position,
                qdot_d: reference.velocity,
                qddot_d: reference.acceleration,
                e: error.position,
                edot: error.velocity,
                s,
                phi,
                z_hat,
                t_z_hat,
                t_d_hat,
                u_hat,
                t_dob,
                t_map,
                qdot_hat: qdot,
            },
            error,
            position: q,
            velocity: qdot,
            inertial_feedforward: feedforward,
            rfnn_pass,
            map_point,
        }
    }

    /// Names the first internal state that is not finite.
    pub fn check_finite(&self) -> Result<(), &'static str> {
        if !self.surface.error_integral().is_finite() {
            Err("integral of e")
        } else if !self.observer.auxiliary().is_finite() {
            Err("observer state w")
        } else if !self.approximation.estimate().is_finite() {
            Err("U_hat")
        } else if !self.disturbance_observer.estimate().is_finite() {
            Err("disturbance observer estimate")
        } else if !self.pid.error_integral().is_finite() {
            Err("PID integral")
        } else if !self.map.is_finite() {
            Err("friction map")
        } else if !self.velocity.is_finite() {
            Err("velocity estimator")
        } else {
            self.rfnn.check_finite()
        }
    }

    /// The law at time `t` for the measured position `q` (rad) and velocity `qdot` (rad/s), with
    /// `external` used as the reference when `reference = 0`. Does not change any state.
    #[inline]
    pub fn control(&self, t: f64, q: f64, qdot: f64, external: &ReferenceSample) -> ControlOutput {
        self.evaluate(t, q, qdot, external).output
    }

    /// Computes the output at the sample instant `t` (as [`control`](Self::control)), applies its
    /// saturated u, and advances every state by one sample period. Returns the output at `t`.
    /// On a non-finite state the controller is left unchanged and the error names the state.
    #[inline]
    pub fn advance_sample(
        &mut self,
        t: f64,
        q: f64,
        qdot: f64,
        external: &ReferenceSample,
    ) -> Result<ControlOutput, String> {
        let evaluation = self.evaluate(t, q, qdot, external);
        self.commit(t, &evaluation, evaluation.output.u, evaluation.output.u_unsaturated)
    }

    /// The friction torque the velocity observer is told (N.m): the LuGre estimate
    /// `T_z_hat = Phi(qdot_hat)*z_hat` (eqs. 7, 20, 37) in the modes that compensate it (1, 2, 5),
    /// plus the RFNN's `T_d_hat` (eqs. 24-28) in mode 2; 0 in the others. The observer's
    /// residual state estimates the rest.
    ///
    /// Why T_d_hat: with a friction 2-3x the nominal model, the residual would otherwise carry
    /// the whole mismatch, which flips sign at every velocity reversal and varies along the
    /// Stribeck curve; followed with the residual's lag of about 1/w it leaves a velocity error
    /// that the sliding surface turns into a position error of about v_tilde/c1. The RFNN's
    /// output is the controller's model of that mismatch, learned slowly (its rates are those of
    /// the adaptation, [`bandwidth_cap`]). Measured on the default sweep (1000 draws, seed 11,
    /// velocity_source 2, delay 0): SOB+RFNR's success 22 % -> 49 %, its chatter 20 % -> 7 %.
    ///
    /// Why not U_hat, T_map, T_dob: those are fast integrators of e or s, not models of the
    /// shaft. Told them, the observer predicts no acceleration from their changes (it takes them
    /// for friction that cancels them), sees their effect only through the position innovation,
    /// and the U_hat loop (eq. 41, eta = 2000: about 90 rad/s on J) loses its margin: measured,
    /// SOB+RFNR then chatters at 8 and 10 ms with computation_delay 1 on the nominal plant.
    /// Untold, their torque is in the applied u, so the prediction contains it.
    ///
    /// Each clamped to `+-2*T_s` (nominal): the LuGre friction never exceeds T_s in steady sliding
    /// and about twice that with the sigma1*zdot transient and case 2's doubled friction, while
    /// `Phi*z_hat` held over a sample is a stiff term (Phi reaches -sigma1*sigma0/T_c*|v|, about
    /// -4600*|v|): when the law saturates it is no longer cancelled by u, and unbounded it would
    /// make the exact one-sample prediction diverge.
    #[inline]
    fn velocity_model_friction(&self, out: &ControlOutput) -> f64 {
        if self.mode.uses_observer() {
            let bound = 2.0 * self.params.nominal.friction.stiction;
            out.t_z_hat.clamp(-bound, bound) + out.t_d_hat.clamp(-bound, bound)
        } else {
            0.0
        }
    }

    /// Advances every state by one sample from `ev`, an [`evaluate`](Self::evaluate) of this
    /// state at `t`, with `applied_torque` fed to the observer and `applied_unsaturated` (the law
    /// behind the applied torque) deciding the anti-windup. Returns `ev`'s output. On error (a
    /// non-finite law or state) the controller is unchanged and the message names what failed.
    #[inline]
    pub fn commit(
        &mut self,
        t: f64,
        ev: &Evaluation,
        applied_torque: f64,
        applied_unsaturated: f64,
    ) -> Result<ControlOutput, String> {
        self.advance(t, ev, applied_torque, applied_unsaturated)?;
        Ok(ev.output)
    }

    /// [`commit`](Self::commit) without its output: every state advances in a copy, and the
    /// copies replace the states only once all of them are finite (the friction map, the
    /// velocity source and the RFNN, last, advance in place and keep a copy of what they change
    /// instead), so that a failed sample changes nothing.
    #[inline]
    pub fn advance(
        &mut self,
        t: f64,
        ev: &Evaluation,
        applied_torque: f64,
        applied_unsaturated: f64,
    ) -> Result<(), String> {
        let h = self.params.sample_period;
        let u_max = self.params.u_max;
        let out = &ev.output;
        if !(out.u.is_finite() && applied_torque.is_finite()) {
            // Name the law, not the first state it would poison.
            return Err(format!(
                "the control law gave u = {:?} at t = {t:?} (q = {:?}, qdot = {:?}, q_d = {:?})",
                out.u, ev.position, ev.velocity, out.q_d
            ));
        }
        let mode = self.mode;
        let mut surface = self.surface;
        surface.advance(&ev.error, h, applied_unsaturated, u_max);
        let mut observer = self.observer;
        observer.advance(&ObserverInputs {
            velocity: ev.velocity,
            error: out.e,
            error_rate: out.edot,
            sliding: out.s,
            inertial_feedforward: ev.inertial_feedforward,
            phi: out.phi,
            applied_torque,
            // The observer subtracts whatever the law adds for the mismatch (eq. 38).
            lumped_uncertainty: out.t_d_hat + out.t_map,
            approximation_error: out.u_hat,
        });
        let mut approximation = self.approximation;
        if mode.uses_approximation_error() {
            approximation.advance(out.s, h, applied_unsaturated, u_max);
        }
        // The mode's own estimator, if it has one.
        let disturbance_observer = (mode == Mode::SmcDob).then(|| {
            let mut observer = self.disturbance_observer;
            observer.advance(ev.velocity, applied_torque);
            observer
        });
        let pid = (mode == Mode::Pid).then(|| {
            let mut pid = self.pid;
            pid.advance(&ev.error, h, applied_unsaturated, u_max);
            pid
        });
        // The map in place (its tables are large), with a copy of what it changes to put back.
        let map_before = match (mode, ev.map_point) {
            (Mode::SobMap, Some(point)) => {
                let before = self.map.checkpoint(&point);
                if integration_allowed(applied_unsaturated, u_max, out.u_hat) {
                    self.map.learn(&point, out.u_hat, h);
                }
                self.map.follow(&point);
                Some(before)
            }
            _ => None,
        };
        // The velocity source takes in the measured position, the applied torque and the
        // friction model's estimate ([`velocity_model_friction`]); in place too, with a copy.
        let velocity_before = match self.velocity {
            VelocityEstimator::Input => None,
            velocity => {
                let friction = self.velocity_model_friction(out);
                self.velocity.advance(ev.position, applied_torque, friction);
                Some(velocity)
            }
        };
        // In the order of check_finite; the states a mode does not advance are as they were,
        // finite.
        let non_finite = if !surface.error_integral().is_finite() {
            Some("integral of e")
        } else if !observer.auxiliary().is_finite() {
            Some("observer state w")
        } else if !approximation.estimate().is_finite() {
            Some("U_hat")
        } else if !disturbance_observer.is_none_or(|observer| observer.estimate().is_finite()) {
            Some("disturbance observer estimate")
        } else if !pid.is_none_or(|pid| pid.error_integral().is_finite()) {
            Some("PID integral")
        } else if map_before.is_some() && !self.map.is_finite() {
            Some("friction map")
        } else if velocity_before.is_some() && !self.velocity.is_finite() {
            Some("velocity estimator")
        } else if mode.uses_estimators() {
            let delta = match self.rfnn.config.signal {
                LearningSignal::TrackingError => out.e,
                LearningSignal::SlidingVariable => out.s,
            };
            let learn = integration_allowed(applied_unsaturated, u_max, delta);
            self.rfnn.end_sample(&ev.rfnn_pass, delta, h, learn).err()
        } else {
            None
        };
        if let Some(state) = non_finite {
            if let Some(before) = map_before {
                self.map.restore(&before);
            }
            if let Some(before) = velocity_before {
                self.velocity = before;
            }
            return Err(format!(
                "controller state {state} became non-finite at t = {t:?} (q = {:?}, qdot = {:?}, u = {:?})",
                ev.position,
                ev.velocity,
                out.u
            ));
        }
        self.surface = surface;
        // w alone: the rest of the observer is its constants.
        self.observer.set_auxiliary(observer.auxiliary());
        self.approximation = approximation;
        if let Some(observer) = disturbance_observer {
            self.disturbance_observer = observer;
        }
        if let Some(pid) = pid {
            self.pid = pid;
        }
        Ok(())
    }
}
