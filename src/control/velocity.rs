//! Where the controller's velocity comes from (interface parameter `velocity_source`): the
//! qdot input, a backward difference of the position input, or a model-based observer. Beyond
//! the paper: the paper's simulations use the exact velocity; its experiment had an encoder, and
//! docs/paper-notes.md warns that a velocity differentiated from a 10000-count encoder ruins the
//! observer of eqs. 37-38.
//!
//! **Backward difference** (`velocity_source = 1`): `v_k = (q_k - q_k-1)/h`, and 0 at the first
//! sample (the controller starts at rest; the qdot input is ignored). With an encoder of
//! resolution `res` it jumps by `res/h` whenever a count is crossed: 0.039 rad/s at 40,000 counts
//! and 4 ms, half the reference's top speed.
//!
//! **Observer** (`velocity_source = 2`). The nominal rigid body of eq. 19,
//! `J*qddot = u - sigma3*qdot - d`, discretised exactly over a sample for a held u and d
//! ([`RigidShaft`]), with d the LuGre friction estimate `T_z_hat = Phi*z_hat` in the modes that
//! compensate it (1, 2, 5; 0 in the others) and the RFNN's `T_d_hat` in mode 2, each clamped to
//! `+-2*T_s` (the controller's `velocity_model_friction` says why the RFNN's output is told and
//! the fast adaptive terms U_hat, T_map, T_dob are not), plus a residual `delta` that the
//! observer estimates itself, modelled constant:
//!
//! `x = (q, v, delta)`, `x_k+1 = A*x_k + b*(u_k - d_k)`, `y_k = q_k` (measured position).
//!
//! The residual state is what makes the velocity unbiased when the friction estimate is wrong
//! (modes 0 and 4 compensate nothing, so there d is the whole friction): without it a constant
//! torque error `dT` leaves a velocity bias of about `2*dT/(J*w)` for a double pole at `w`
//! (0.008 rad/s for the case-1 friction at 100 rad/s, a tenth of the top speed).
//!
//! **The residual's model.** Without the computation delay the residual is a ramp,
//! `x = (q, v, delta, delta_rate)`, four poles at `exp(-w*h)`
//! ([`VelocityObserver::with_ramp`]). Through a velocity reversal the friction the model is not
//! told changes sign over the pre-sliding displacement, a ramp of about 1.5 N.m/s for a plant
//! with 3x the nominal friction; a constant residual follows it with a velocity bias of about
//! `3*rate/(J*w^2)` (7e-3 rad/s, a tenth of the reference's top speed, in the middle of the
//! reversal), which the friction observer and the RFNN then learn from. The ramp model has no
//! bias for a ramp (tested). Measured on the default sweep (1000 draws, seed 11,
//! velocity_source 2, computation_delay 0): success of SOB+RFNR 89 -> 100 %, of SOB+map 34 ->
//! 100 %. With the computation delay the ramp model makes SOB+RFNR chatter in 16 % of the
//! draws (against 0), so the delayed law keeps the constant residual.
//!
//! It is a *current* estimator (Franklin, Powell and Workman, Digital Control, section 8.2): the
//! measurement of t_k corrects the prediction for t_k before the law uses it, so there is no
//! extra sample of delay: `x_hat_k = x_bar_k + L*(y_k - q_bar_k)`, then
//! `x_bar_k+1 = A*x_hat_k + b*(u_k - d_k)` with the applied (saturated) u_k. The estimation error
//! obeys `x_tilde_k+1 = (A - L*C*A)*x_tilde_k`; L is placed by Ackermann's formula for the
//! current estimator, `L = alpha(A) * [C*A; C*A^2; C*A^3]^-1 * [0, 0, 1]'`, with all three
//! poles at `z = exp(-w*h)`, `w = velocity_observer_bandwidth` (rad/s): a critically damped
//! error decay with time constant 1/w, no overshoot.
//!
//! **The bandwidth.** It trades the lag of the residual estimate (the unmodelled torque, mostly
//! the friction change at a velocity reversal and the fast adaptive terms, is followed with a
//! time constant of about 1/w) against the quantisation noise passed to the velocity, which grows
//! with w; the law multiplies velocity noise by about beta + J*c1 - sigma3 = 56 N.m.s/rad.
//! Measured at 40,000 counts, case 1 (`tests/sensing.rs`, RMS e / max du per sample after 1 s):
//! SOB 8.13e-5 / 0.05 N.m at 25 rad/s, 8.11e-5 / 0.21 at 50, 1.21e-4 / 0.91 at 100, 1.2e-3 / 6
//! (chattering) at 200; SOB+RFNR chatters at 25 (the residual lags U_hat's loop of about
//! 90 rad/s), 1.40e-4 at 50, 9.3e-5 at 100 (du 3.7) and 2.2e-4 at 200. The default 50 rad/s is
//! the one that keeps every mode bounded at every encoder of the table; it is a decade below the
//! 785 rad/s Nyquist rate of 4 ms, so the ZOH model of the torque is accurate, and well above the
//! c1 = 2 rad/s of the sliding surface. The law and every estimator use this velocity; the
//! position stays the measured one.

use super::rigid_shaft::RigidShaft;
use crate::plant::BallScrew;
use nalgebra::{Matrix3, Matrix4, RowSVector, SMatrix, SVector};

/// Default of `velocity_observer_bandwidth` (rad/s); see the module documentation.
pub const DEFAULT_VELOCITY_OBSERVER_BANDWIDTH: f64 = 50.0;

/// Interface parameter `velocity_source`.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocitySource {
    /// 0: the qdot input.
    Input = 0,
    /// 1: backward difference of the position input.
    Difference = 1,
    /// 2: the model-based observer of this module.
    Observer = 2,
}

impl TryFrom<i32> for VelocitySource {
    type Error = String;
    fn try_from(value: i32) -> Result<Self, String> {
        match value {
            0 => Ok(VelocitySource::Input),
            1 => Ok(VelocitySource::Difference),
            2 => Ok(VelocitySource::Observer),
            _ => Err(format!(
                "velocity_source = {value} must be 0 (qdot input), 1 (backward difference of q) or 2 (observer)"
            )),
        }
    }
}

/// L of the current estimator for `x_k+1 = A*x_k + ...`, `y_k = x_k[0]`, with every pole of the
/// error dynamics `A - L*C*A` at `pole` (Ackermann's formula:
/// `L = alpha(A) * [C*A; ...; C*A^N]^-1 * e_N`, `alpha(A) = (A - pole*I)^N`).
fn current_estimator_gain<const N: usize>(a: &SMatrix<f64, N, N>, pole: f64) -> SVector<f64, N> {
    let mut rows = [RowSVector::<f64, N>::zeros(); N];
    let mut row = RowSVector::<f64, N>::from_fn(|_, j| if j == 0 { 1.0 } else { 0.0 }) * a;
    for r in rows.iter_mut() {
        *r = row;
        row *= a;
    }
    let observability = SMatrix::<f64, N, N>::from_rows(&rows);
    let shifted = a - SMatrix::<f64, N, N>::identity() * pole;
    let mut alpha = shifted;
    for _ in 1..N {
        alpha *= shifted;
    }
    let inverse = observability.try_inverse().expect("the rigid body is observable from its position");
    alpha * inverse * SVector::<f64, N>::from_fn(|i, _| if i == N - 1 { 1.0 } else { 0.0 })
}

/// The observer of the module documentation: (q, v, delta, delta_rate) predicted for the next
/// sample. With the constant residual model delta_rate is 0 and its gain 0.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct VelocityObserver {
    shaft: RigidShaft,
    /// L of the current estimator: corrections of q, v, delta and delta_rate per unit innovation.
    gain: [f64; 4],
    /// x_bar for the next sample; None before the first measurement.
    prior: Option<[f64; 4]>,
}

impl VelocityObserver {
    /// An observer for the nominal rigid body (sigma1 + sigma2 > 0, J > 0) at `sample_period`,
    /// with its three poles at `exp(-bandwidth*sample_period)` (bandwidth > 0, rad/s), or with a
    /// ramp residual and four poles there (`ramp`, [`with_ramp`](Self::with_ramp)).
    pub fn new(nominal: &BallScrew, sample_period: f64, bandwidth: f64, ramp: bool) -> Self {
        if ramp {
            return Self::with_ramp(nominal, sample_period, bandwidth);
        }
        let shaft = RigidShaft::new(nominal, sample_period);
        let gain = current_estimator_gain(&Self::transition(&shaft), (-bandwidth * sample_period).exp());
        VelocityObserver { shaft, gain: [gain[0], gain[1], gain[2], 0.0], prior: None }
    }

    /// The observer whose residual is a ramp (delta, delta_rate): over a sample the shaft is
    /// driven by the residual at the sample's midpoint, `delta + delta_rate*h/2`, and
    /// `delta_k+1 = delta_k + h*delta_rate_k`. Four poles at `exp(-w*h)`.
    pub fn with_ramp(nominal: &BallScrew, sample_period: f64, bandwidth: f64) -> Self {
        let shaft = RigidShaft::new(nominal, sample_period);
        let gain = current_estimator_gain(&Self::ramp_transition(&shaft), (-bandwidth * sample_period).exp());
        VelocityObserver { shaft, gain: [gain[0], gain[1], gain[2], gain[3]], prior: None }
    }

    /// A of the ramp observer, `x_k+1 = A*x_k + b*(u_k - d_k)`, from the exact solution of
    /// [`RigidShaft`]: its first three columns are the responses to a unit q, v and residual
    /// torque, the last one to a unit residual rate (the midpoint residual over the sample).
    fn ramp_transition(shaft: &RigidShaft) -> Matrix4<f64> {
        let h = shaft.sample_period;
        let (q1, v1) = shaft.advance(0.0, 1.0, 0.0, 0.0);
        let (qd, vd) = shaft.advance(0.0, 0.0, 0.0, 1.0);
        Matrix4::new(
            1.0, q1, qd, qd * h / 2.0, //
            0.0, v1, vd, vd * h / 2.0, //
            0.0, 0.0, 1.0, h, //
            0.0, 0.0, 0.0, 1.0,
        )
    }

    /// A of the constant-residual observer: the ramp observer's without its rate.
    fn transition(shaft: &RigidShaft) -> Matrix3<f64> {
        Self::ramp_transition(shaft).fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The current-estimator gain L (q, v, delta, delta_rate per rad of innovation).
    pub fn gain(&self) -> [f64; 4] {
        self.gain
    }

    /// The corrected state (q_hat, v_hat, delta_hat, delta_rate_hat) at the sample whose measured
    /// position is `position`; changes nothing. Before any prediction: at rest at the measured
    /// position.
    #[inline]
    pub fn corrected(&self, position: f64) -> [f64; 4] {
        match self.prior {
            None => [position, 0.0, 0.0, 0.0],
            Some(p) => {
                let innovation = position - p[0];
                [
                    p[0] + self.gain[0] * innovation,
                    p[1] + self.gain[1] * innovation,
                    p[2] + self.gain[2] * innovation,
                    p[3] + self.gain[3] * innovation,
                ]
            }
        }
    }

    /// Takes in the sample: the measured `position`, the `torque` applied until the next sample
    /// and the model's disturbance `disturbance` (N.m) over it; predicts the next sample.
    #[inline]
    pub fn advance(&mut self, position: f64, torque: f64, disturbance: f64) {
        let [q, v, residual, rate] = self.corrected(position);
        let h = self.shaft.sample_period;
        let (q1, v1) = self.shaft.advance(q, v, torque, disturbance + (residual + rate * (h / 2.0)));
        self.prior = Some([q1, v1, residual + rate * h, rate]);
    }

    pub fn is_finite(&self) -> bool {
        self.prior.is_none_or(|p| p.iter().all(|x| x.is_finite()))
    }
}

/// The velocity the controller uses, with the memory its source needs.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub enum VelocityEstimator {
    Input,
    Difference { sample_period: f64, last_position: Option<f64> },
    Observer(VelocityObserver),
}

impl VelocityEstimator {
    /// `ramp`: the observer's residual is a ramp ([`VelocityObserver::with_ramp`]), else constant.
    pub fn new(source: VelocitySource, nominal: &BallScrew, sample_period: f64, bandwidth: f64, ramp: bool) -> Self {
        match source {
            VelocitySource::Input => VelocityEstimator::Input,
            VelocitySource::Difference => VelocityEstimator::Difference { sample_period, last_position: None },
            VelocitySource::Observer => VelocityEstimator::Observer(VelocityObserver::new(nominal, sample_period, bandwidth, ramp)),
        }
    }

    /// The velocity at the sample with the position input `position` and the velocity input
    /// `velocity_input` (used by [`VelocityEstimator::Input`] only); changes nothing.
    #[inline]
    pub fn estimate(&self, position: f64, velocity_input: f64) -> f64 {
        match self {
            VelocityEstimator::Input => velocity_input,
            VelocityEstimator::Difference { sample_period, last_position } => {
                last_position.map_or(0.0, |last| (position - last) / sample_period)
            }
            VelocityEstimator::Observer(observer) => observer.corrected(position)[1],
        }
    }

    /// Takes in the sample (see [`VelocityObserver::advance`]).
    #[inline]
    pub fn advance(&mut self, position: f64, torque: f64, disturbance: f64) {
        match self {
            VelocityEstimator::Input => {}
            VelocityEstimator::Difference { last_position, .. } => *last_position = Some(position),
            VelocityEstimator::Observer(observer) => observer.advance(position, torque, disturbance),
        }
    }

    pub fn is_finite(&self) -> bool {
        match self {
            VelocityEstimator::Input => true,
            VelocityEstimator::Difference { last_position, .. } => last_position.is_none_or(f64::is_finite),
            VelocityEstimator::Observer(observer) => observer.is_finite(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector4};

    const H: f64 = 0.004;

    fn observer(bandwidth: f64) -> VelocityObserver {
        VelocityObserver::new(&BallScrew::paper(), H, bandwidth, false)
    }

    #[test]
    fn the_error_dynamics_have_the_placed_triple_pole() {
        for w in [10.0, 50.0, 200.0] {
            let obs = observer(w);
            let a = VelocityObserver::transition(&obs.shaft);
            let l = Vector3::new(obs.gain[0], obs.gain[1], obs.gain[2]);
            let c = Vector3::new(1.0, 0.0, 0.0).transpose();
            let m = a - l * (c * a);
            // Characteristic polynomial z^3 - tr*z^2 + minors*z - det = (z - p)^3.
            let p = (-w * H).exp();
            let minors = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] + m[(0, 0)] * m[(2, 2)]
                - m[(0, 2)] * m[(2, 0)]
                + m[(1, 1)] * m[(2, 2)]
                - m[(1, 2)] * m[(2, 1)];
            assert!((m.trace() - 3.0 * p).abs() < 1e-9, "w {w}: trace {}", m.trace());
            assert!((minors - 3.0 * p * p).abs() < 1e-9, "w {w}: minors {minors}");
            assert!((m.determinant() - p * p * p).abs() < 1e-9, "w {w}: det {}", m.determinant());
        }
    }

    /// The rigid body driven exactly (ZOH) by `torque(k)` against the true disturbance `d_true`;
    /// the observer is told `d_model`. Returns the velocity errors per sample.
    fn run_rigid(bandwidth: f64, d_true: f64, d_model: f64, v0: f64, n: usize) -> Vec<f64> {
        let shaft = RigidShaft::new(&BallScrew::paper(), H);
        let mut obs = observer(bandwidth);
        let (mut q, mut v) = (0.3, v0);
        let mut errors = vec![];
        for k in 0..n {
            let u = 0.2 + 0.1 * (0.02 * k as f64).sin();
            errors.push(obs.corrected(q)[1] - v);
            obs.advance(q, u, d_model);
            (q, v) = shaft.advance(q, v, u, d_true);
        }
        errors
    }

    #[test]
    fn converges_on_a_known_trajectory_despite_a_wrong_friction_estimate() {
        // Started at rest while the shaft moves at 0.05 rad/s, told a disturbance 0.08 N.m off:
        // the residual state absorbs the offset, and the error vanishes at the placed rate.
        let errors = run_rigid(50.0, 0.1, 0.02, 0.05, 500);
        assert!((errors[0] + 0.05).abs() < 1e-15);
        // After 1 s = 50 time constants the error is at rounding level.
        let late = errors[250..].iter().fold(0.0f64, |m, e| m.max(e.abs()));
        assert!(late < 1e-12, "velocity error after 1 s: {late}");
        // The decay is that of a triple pole at exp(-w*h): at 0.2 s (10 time constants) the error
        // is below 0.05*(1 + 10 + 50)*exp(-10) plus the offset's share, i.e. small but not zero.
        assert!(errors[50].abs() < 1e-3 && errors[50].abs() > 1e-9, "{}", errors[50]);
    }

    /// Smooth motion q = A*sin(w*t) (top speed 0.069 rad/s like the paper's reference), produced
    /// on the rigid body by the torque that the observer is given; the measurement is q floored
    /// to whole counts. Returns RMS velocity errors of (backward difference, observer).
    fn quantised_errors(counts: f64, bandwidth: f64) -> (f64, f64) {
        let nominal = BallScrew::paper();
        let shaft = RigidShaft::new(&nominal, H);
        let res = std::f64::consts::TAU / counts;
        let mut obs = observer(bandwidth);
        let (amplitude, omega) = (0.22, 2.0 * std::f64::consts::PI * 0.05);
        let mut difference = VelocityEstimator::new(VelocitySource::Difference, &nominal, H, bandwidth, false);
        let (mut q, mut v) = (0.0, amplitude * omega);
        let (mut sum_d, mut sum_o, mut n) = (0.0, 0.0, 0);
        for k in 0..10_000 {
            let t = k as f64 * H;
            let measured = (q / res).floor() * res;
            // The torque holding the sinusoid's acceleration over the sample, plus friction 0.1 N.m
            // that the observer is told only half of.
            let acceleration = -amplitude * omega * omega * (omega * (t + H / 2.0)).sin();
            let friction = 0.1 * v.signum();
            let u = nominal.inertia * acceleration + 4.75 * v + friction;
            if k > 500 {
                sum_d += (difference.estimate(measured, 0.0) - v).powi(2);
                sum_o += (obs.corrected(measured)[1] - v).powi(2);
                n += 1;
            }
            difference.advance(measured, u, 0.0);
            obs.advance(measured, u, 0.5 * friction);
            (q, v) = shaft.advance(q, v, u, friction);
        }
        ((sum_d / n as f64).sqrt(), (sum_o / n as f64).sqrt())
    }

    #[test]
    fn rejects_quantisation_noise_better_than_differencing() {
        for counts in [40_000.0, 10_000.0, 4_000.0] {
            let (diff, obs) = quantised_errors(counts, DEFAULT_VELOCITY_OBSERVER_BANDWIDTH);
            let res = std::f64::consts::TAU / counts;
            println!("{counts} counts: RMS velocity error, difference {diff:.3e}, observer {obs:.3e} rad/s");
            // Differencing: of the order of res/h (between a fifth and a whole of it).
            assert!(diff > 0.2 * res / H && diff < res / H, "difference {diff}");
            assert!(obs < diff / 10.0, "{counts} counts: observer {obs} vs difference {diff}");
        }
    }

    #[test]
    fn the_ramp_observer_has_the_placed_quadruple_pole() {
        for w in [10.0, 50.0, 200.0] {
            let obs = VelocityObserver::with_ramp(&BallScrew::paper(), H, w);
            let a = VelocityObserver::ramp_transition(&obs.shaft);
            let l = Vector4::from(obs.gain);
            let c = Vector4::new(1.0, 0.0, 0.0, 0.0).transpose();
            // (z - p)^4 is the characteristic polynomial iff (M - p*I)^4 = 0 (Cayley-Hamilton,
            // M non-derogatory: it is a companion-like observer matrix).
            let fourth = |p: f64| {
                let shifted = a - l * (c * a) - Matrix4::identity() * p;
                (shifted * shifted * shifted * shifted).abs().max()
            };
            let p = (-w * H).exp();
            assert!(fourth(p) < 1e-7, "w {w}: (M - pI)^4 = {:e}", fourth(p));
            // A pole 1 % off leaves a residue orders of magnitude larger.
            assert!(fourth(0.99 * p) > 1e3 * fourth(p), "w {w}: {:e}", fourth(0.99 * p));
        }
    }

    /// The rigid body under a residual torque ramping at `rate` N.m/s that no observer is told:
    /// the velocity error late in the run, for the constant and the ramp residual models.
    fn ramp_bias(rate: f64) -> (f64, f64) {
        let shaft = RigidShaft::new(&BallScrew::paper(), H);
        let mut constant = VelocityObserver::new(&BallScrew::paper(), H, 50.0, false);
        let mut ramp = VelocityObserver::new(&BallScrew::paper(), H, 50.0, true);
        let (mut q, mut v) = (0.0, 0.0);
        let mut late = (0.0f64, 0.0f64);
        for k in 0..1000 {
            // The ramp's mean over the sample, as the exact ZOH response to it needs.
            let d = rate * (k as f64 + 0.5) * H;
            if k > 500 {
                late.0 = late.0.max((constant.corrected(q)[1] - v).abs());
                late.1 = late.1.max((ramp.corrected(q)[1] - v).abs());
            }
            constant.advance(q, 0.3, 0.0);
            ramp.advance(q, 0.3, 0.0);
            (q, v) = shaft.advance(q, v, 0.3, d);
        }
        late
    }

    #[test]
    fn the_ramp_residual_follows_a_friction_ramp_without_bias() {
        // 1.5 N.m/s: the friction of a 3x plant changing sign through a reversal in 0.4 s.
        let (constant, ramp) = ramp_bias(1.5);
        // The constant model lags: a bias of the order of 3*rate/(J*w^2) (7e-3 rad/s).
        assert!(constant > 1e-3, "constant residual: {constant:e}");
        assert!(ramp < 1e-9, "ramp residual: {ramp:e}");
    }

    #[test]
    fn source_from_integer_and_the_first_samples() {
        assert_eq!(VelocitySource::try_from(0), Ok(VelocitySource::Input));
        assert_eq!(VelocitySource::try_from(2), Ok(VelocitySource::Observer));
        assert!(VelocitySource::try_from(3).unwrap_err().starts_with("velocity_source = 3"));
        let nominal = BallScrew::paper();
        let input = VelocityEstimator::new(VelocitySource::Input, &nominal, H, 50.0, false);
        assert_eq!(input.estimate(1.0, 0.25), 0.25);
        let mut diff = VelocityEstimator::new(VelocitySource::Difference, &nominal, H, 50.0, false);
        assert_eq!(diff.estimate(1.0, 0.25), 0.0);
        diff.advance(1.0, 0.0, 0.0);
        assert!((diff.estimate(1.002, 0.25) - 0.5).abs() < 1e-12);
        let obs = VelocityEstimator::new(VelocitySource::Observer, &nominal, H, 50.0, false);
        assert_eq!(obs.estimate(1.0, 0.25), 0.0);
    }
}
