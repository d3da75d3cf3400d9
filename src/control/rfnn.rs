//! Recurrent fuzzy neural network estimator of the lumped friction uncertainty T_d
//! (eqs. 21-28) with its on-line gradient learning (eqs. 29-33), as written out in docs/paper-notes.md
//! ("The RFNN learning law"). Structure 2-5-5-1 (docs/paper-notes.md 6).
//!
//! **Forward pass at sample N** (normalised inputs `x_1 = e/e_scale`, `x_2 = edot/edot_scale`):
//! - layer I, eqs. 21-22: `O_i(N) = x_i + r_i*O_i(N-1)` (r_i = w_i^I, the recurrent weights);
//! - layer II, eqs. 23-24: `mu_ik = exp(-(O_i - m_ik)^2/sigma_ik^2)`, five per input;
//! - layer III, eqs. 25-26: rule k is `Phi_k = mu_1k*mu_2k` (unit link weights), computed as one
//!   exponential `exp(-(d_1k^2/sigma_1k^2 + d_2k^2/sigma_2k^2))`;
//! - layer IV, eqs. 27-28: `T_d_hat = sum_k w_k*Phi_k`.
//!
//! **Learning, sign convention.** Gradient descent on `E = e^2/2` (eq. 29). Since e = q_d - q,
//! the output adds to u with sign +1 and the plant Jacobian dq/du is unknown but positive,
//! `dE/dtheta = -e*(dq/du)*dT_d_hat/dtheta`; absorbing the positive Jacobian into the rate gives
//! `theta += Ts*lr_theta*delta*dT_d_hat/dtheta` with `delta = e` (or s, [`LearningSignal`]).
//! The exact partial derivatives of the forward pass are ([`Rfnn::gradient`], each one checked
//! against central finite differences in the tests):
//! - `dT/dw_k = Phi_k`
//! - `dT/dm_ik = w_k*Phi_k*2*(O_i - m_ik)/sigma_ik^2`
//! - `dT/dsigma_ik = w_k*Phi_k*2*(O_i - m_ik)^2/sigma_ik^3`
//! - `dT/dr_i = [sum_k w_k*Phi_k*(-2*(O_i - m_ik)/sigma_ik^2)]*O_i(N-1)` (through O_i; the memory
//!   O_i(N-1) is treated as a constant, i.e. the usual truncated real-time gradient).
//!
//! These are exactly the four updates docs/paper-notes.md writes, all with sign `+delta`: its m and sigma
//! signs agree with the true gradient of T_d_hat times delta (no discrepancy found).
//! All updates of a sample use the parameters before the update. Afterwards `sigma_ik >= 0.05`
//! and `|r_i| <= 0.9` are enforced.
//!
//! **Initialisation.** Centres -1, -0.5, 0, 0.5, 1 and widths 0.5 on both normalised inputs;
//! output weights uniform in `[-INITIAL_OUTPUT_WEIGHT, INITIAL_OUTPUT_WEIGHT)`, recurrent weights
//! uniform in `[0, 0.2)`, drawn from an in-crate SplitMix64 generator keyed by the seed, so the
//! same seed gives bit-identical networks on every platform.

use crate::finite::all_finite;

/// Number of inputs (e, edot).
pub const INPUTS: usize = 2;
/// Memberships per input = number of rules = 5.
pub const RULES: usize = 5;
/// Initial centres on the normalised inputs.
pub const INITIAL_CENTRES: [f64; RULES] = [-1.0, -0.5, 0.0, 0.5, 1.0];
/// Initial width of every membership.
pub const INITIAL_WIDTH: f64 = 0.5;
/// Output weights start uniform in `[-INITIAL_OUTPUT_WEIGHT, INITIAL_OUTPUT_WEIGHT)` (N.m).
pub const INITIAL_OUTPUT_WEIGHT: f64 = 1e-3;
/// Recurrent weights start uniform in `[0, INITIAL_RECURRENT_WEIGHT)`.
pub const INITIAL_RECURRENT_WEIGHT: f64 = 0.2;
/// Lower bound kept on every width sigma_ik.
pub const MIN_WIDTH: f64 = 0.05;
/// Bound kept on |r_i|.
pub const MAX_RECURRENT_WEIGHT: f64 = 0.9;

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed, deterministic generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator keyed by a 64-bit seed.
    pub const fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }
    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The output-layer error signal delta of the learning law.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LearningSignal {
    /// delta = e, gradient descent on E = e^2/2 (eq. 29). The default.
    #[default]
    TrackingError,
    /// delta = s, the sliding variable of eq. 9.
    SlidingVariable,
}

/// Learning rates per second; a sample multiplies them by the sample period.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct LearningRates {
    /// lr_w, output weights (interface `rfnn_lr_w`).
    pub output_weight: f64,
    /// lr_m, centres (`rfnn_lr_m`).
    pub centre: f64,
    /// lr_sigma, widths (`rfnn_lr_sigma`).
    pub width: f64,
    /// lr_r, recurrent weights (`rfnn_lr_r`).
    pub recurrent: f64,
}

/// Input normalisation and learning settings.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct RfnnConfig {
    /// e_scale (rad): x_1 = e/e_scale.
    pub error_scale: f64,
    /// edot_scale (rad/s): x_2 = edot/edot_scale.
    pub error_rate_scale: f64,
    pub rates: LearningRates,
    pub signal: LearningSignal,
}

/// Everything the forward pass at one sample produces (kept on the stack, no allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfnnForward {
    /// O_i(N-1), the recurrent memory the pass used.
    pub previous: [f64; INPUTS],
    /// O_i(N), the layer-I outputs.
    pub inputs: [f64; INPUTS],
    /// Phi_k, the rule firing strengths.
    pub rules: [f64; RULES],
    /// T_d_hat (N.m).
    pub output: f64,
}

/// Partial derivatives of T_d_hat with respect to every trainable parameter.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfnnGradient {
    pub output_weights: [f64; RULES],
    pub centres: [[f64; RULES]; INPUTS],
    pub widths: [[f64; RULES]; INPUTS],
    pub recurrent_weights: [f64; INPUTS],
}

/// The 2-5-5-1 RFNN: trainable parameters and the recurrent memory O_i(N-1).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct Rfnn {
    /// w_k = w_ko^IV.
    pub output_weights: [f64; RULES],
    /// m_ik.
    pub centres: [[f64; RULES]; INPUTS],
    /// sigma_ik.
    pub widths: [[f64; RULES]; INPUTS],
    /// r_i = w_i^I.
    pub recurrent_weights: [f64; INPUTS],
    /// O_i(N-1).
    pub memory: [f64; INPUTS],
    pub config: RfnnConfig,
}

impl Rfnn {
    /// The initial network for `seed` (see the module documentation), memory at zero.
    pub fn new(config: RfnnConfig, seed: i32) -> Self {
        // Sign-extend so that every i32 maps to a distinct 64-bit key.
        let mut rng = SplitMix64::new(seed as i64 as u64);
        let mut output_weights = [0.0; RULES];
        for w in &mut output_weights {
            *w = INITIAL_OUTPUT_WEIGHT * (2.0 * rng.next_f64() - 1.0);
        }
        let mut recurrent_weights = [0.0; INPUTS];
        for r in &mut recurrent_weights {
            *r = INITIAL_RECURRENT_WEIGHT * rng.next_f64();
        }
        Rfnn {
            output_weights,
            centres: [INITIAL_CENTRES; INPUTS],
            widths: [[INITIAL_WIDTH; RULES]; INPUTS],
            recurrent_weights,
            memory: [0.0; INPUTS],
            config,
        }
    }

    /// Forward pass (eqs. 21-28) for the errors `e`, `edot` at the current sample, with the stored
    /// memory; does not change the network.
    #[inline]
    pub fn forward(&self, error: f64, error_rate: f64) -> RfnnForward {
        let x = [error / self.config.error_scale, error_rate / self.config.error_rate_scale];
        let previous = self.memory;
        let inputs = [
            x[0] + self.recurrent_weights[0] * previous[0],
            x[1] + self.recurrent_weights[1] * previous[1],
        ];
        // The exponents of all rules, then their exponentials: no value of the first loop has
        // to be kept across the calls of exp.
        let mut exponents = [0.0; RULES];
        for (k, exponent) in exponents.iter_mut().enumerate() {
            for (i, input) in inputs.iter().enumerate() {
                let d = input - self.centres[i][k];
                let sigma = self.widths[i][k];
                *exponent += d * d / (sigma * sigma);
            }
        }
        let rules = exponents.map(|exponent| (-exponent).exp());
        let output = rules.iter().zip(&self.output_weights).fold(0.0, |output, (rule, w)| output + w * rule);
        RfnnForward { previous, inputs, rules, output }
    }

    /// Exact partial derivatives of the forward output at `pass` (see the module documentation).
    #[inline]
    pub fn gradient(&self, pass: &RfnnForward) -> RfnnGradient {
        let mut g = RfnnGradient { output_weights: pass.rules, ..Default::default() };
        for i in 0..INPUTS {
            let mut d_output_d_input = 0.0;
            for k in 0..RULES {
                let d = pass.inputs[i] - self.centres[i][k];
                let sigma = self.widths[i][k];
                let inv_sigma2 = 1.0 / (sigma * sigma);
                let strength = self.output_weights[k] * pass.rules[k];
                let dm = strength * 2.0 * d * inv_sigma2;
                g.centres[i][k] = dm;
                g.widths[i][k] = dm * d / sigma;
                d_output_d_input -= dm;
            }
            g.recurrent_weights[i] = d_output_d_input * pass.previous[i];
        }
        g
    }

    /// Ends sample N: stores `O_i(N)` as the memory for the next pass and, if `learn`, applies the
    /// update `theta += h*lr_theta*delta*dT_d_hat/dtheta` (eqs. 30-33) to every parameter, all from
    /// the pre-update values, then the clamps `sigma_ik >= 0.05`, `|r_i| <= 0.9`. If a new value
    /// is not finite, changes nothing and names the first such parameter (or the memory).
    #[inline]
    pub fn end_sample(&mut self, pass: &RfnnForward, delta: f64, h: f64, learn: bool) -> Result<(), &'static str> {
        if !learn {
            if !all_finite(&pass.inputs) {
                return Err(MEMORY);
            }
            self.memory = pass.inputs;
            return Ok(());
        }
        let mut g = self.gradient(pass);
        let rates = self.config.rates;
        let (sw, sm, ss, sr) = (
            h * rates.output_weight * delta,
            h * rates.centre * delta,
            h * rates.width * delta,
            h * rates.recurrent * delta,
        );
        // In place; each gradient component takes the value it updated, to be put back if a
        // new value is not finite.
        for k in 0..RULES {
            let w = self.output_weights[k];
            self.output_weights[k] = w + sw * g.output_weights[k];
            g.output_weights[k] = w;
        }
        for i in 0..INPUTS {
            for k in 0..RULES {
                let (m, sigma) = (self.centres[i][k], self.widths[i][k]);
                self.centres[i][k] = m + sm * g.centres[i][k];
                self.widths[i][k] = at_least(sigma + ss * g.widths[i][k], MIN_WIDTH);
                (g.centres[i][k], g.widths[i][k]) = (m, sigma);
            }
            let r = self.recurrent_weights[i];
            self.recurrent_weights[i] = (r + sr * g.recurrent_weights[i]).clamp(-MAX_RECURRENT_WEIGHT, MAX_RECURRENT_WEIGHT);
            g.recurrent_weights[i] = r;
        }
        let parts = [
            &self.output_weights[..],
            self.centres.as_flattened(),
            self.widths.as_flattened(),
            &self.recurrent_weights,
            &pass.inputs,
        ];
        if !parts.iter().fold(true, |finite, part| finite & all_finite(part)) {
            let name = first_non_finite(parts);
            self.output_weights = g.output_weights;
            self.centres = g.centres;
            self.widths = g.widths;
            self.recurrent_weights = g.recurrent_weights;
            return Err(name);
        }
        self.memory = pass.inputs;
        Ok(())
    }

    /// Whether every parameter and the memory are finite; on failure names the first bad one.
    pub fn check_finite(&self) -> Result<(), &'static str> {
        let parts = [&self.output_weights[..], self.centres.as_flattened(), self.widths.as_flattened(), &self.recurrent_weights, &self.memory];
        if parts.iter().all(|part| all_finite(part)) {
            Ok(())
        } else {
            Err(first_non_finite(parts))
        }
    }
}

const MEMORY: &str = "RFNN recurrent memory";

/// `x` raised to `floor`, NaN kept (f64::max would turn a NaN width into the floor and hide
/// it from the finiteness check).
#[inline]
fn at_least(x: f64, floor: f64) -> f64 {
    if x < floor { floor } else { x }
}

/// The name of the first of the output weights, centres, widths, recurrent weights and memory
/// with a value that is not finite.
#[cold]
fn first_non_finite(parts: [&[f64]; 5]) -> &'static str {
    let names = ["RFNN output weights", "RFNN membership centres", "RFNN membership widths", "RFNN recurrent weights", MEMORY];
    parts.iter().zip(names).find(|(part, _)| !all_finite(part)).map_or("RFNN", |(_, name)| name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> RfnnConfig {
        RfnnConfig {
            error_scale: 1e-3,
            error_rate_scale: 1e-2,
            rates: LearningRates { output_weight: 1e4, centre: 1.0, width: 1.0, recurrent: 1.0 },
            signal: LearningSignal::TrackingError,
        }
    }

    /// A network with every parameter moved off its symmetric initial value, and non-zero memory.
    fn perturbed(seed: u64) -> Rfnn {
        let mut rng = SplitMix64::new(seed);
        let mut n = Rfnn::new(config(), 7);
        for k in 0..RULES {
            n.output_weights[k] = rng.next_f64() - 0.5;
            for i in 0..INPUTS {
                n.centres[i][k] += 0.3 * (rng.next_f64() - 0.5);
                n.widths[i][k] = 0.3 + 0.5 * rng.next_f64();
            }
        }
        n.recurrent_weights = [0.6 * rng.next_f64() - 0.3, 0.6 * rng.next_f64() - 0.3];
        n.memory = [rng.next_f64() - 0.5, rng.next_f64() - 0.5];
        n
    }

    fn central_difference(net: &Rfnn, e: f64, edot: f64, modify: impl Fn(&mut Rfnn, f64)) -> f64 {
        let h = 1e-6;
        let mut plus = *net;
        modify(&mut plus, h);
        let mut minus = *net;
        modify(&mut minus, -h);
        (plus.forward(e, edot).output - minus.forward(e, edot).output) / (2.0 * h)
    }

    #[test]
    fn every_derivative_matches_finite_differences() {
        let mut checked = 0;
        for trial in 0..20u64 {
            let net = perturbed(100 + trial);
            let mut rng = SplitMix64::new(trial);
            let e = 1e-3 * (2.0 * rng.next_f64() - 1.0);
            let edot = 1e-2 * (2.0 * rng.next_f64() - 1.0);
            let pass = net.forward(e, edot);
            let g = net.gradient(&pass);
            let close = |analytic: f64, numeric: f64, what: &str| {
                assert!(
                    (analytic - numeric).abs() <= 1e-7 * (1.0 + numeric.abs()),
                    "trial {trial} {what}: analytic {analytic}, finite difference {numeric}"
                );
            };
            for k in 0..RULES {
                let fd = central_difference(&net, e, edot, |n, h| n.output_weights[k] += h);
                close(g.output_weights[k], fd, &format!("dT/dw_{k}"));
                for i in 0..INPUTS {
                    let fd = central_difference(&net, e, edot, |n, h| n.centres[i][k] += h);
                    close(g.centres[i][k], fd, &format!("dT/dm_{i}{k}"));
                    let fd = central_difference(&net, e, edot, |n, h| n.widths[i][k] += h);
                    close(g.widths[i][k], fd, &format!("dT/dsigma_{i}{k}"));
                    checked += 3;
                }
            }
            for i in 0..INPUTS {
                let fd = central_difference(&net, e, edot, |n, h| n.recurrent_weights[i] += h);
                close(g.recurrent_weights[i], fd, &format!("dT/dr_{i}"));
                // And the chain through O_i: dT/dr_i = dT/dO_i * O_i(N-1).
                let fd_o = central_difference(&net, e, edot, |n, h| {
                    n.memory[i] += h / n.recurrent_weights[i]
                });
                close(g.recurrent_weights[i], fd_o * pass.previous[i], &format!("dT/dO_{i}*O_prev"));
            }
            assert!(g.centres.iter().flatten().any(|v| v.abs() > 1e-3), "gradient too small to test");
        }
        assert_eq!(checked, 20 * 30);
    }

    #[test]
    fn a_step_to_a_non_finite_value_changes_nothing() {
        let net = perturbed(5);
        let pass = net.forward(4e-4, -3e-3);
        // Only r learns, infinitely fast, from a zero memory: inf*0 = NaN.
        let mut recurrent = net;
        recurrent.config.rates = LearningRates { output_weight: 0.0, centre: 0.0, width: 0.0, recurrent: f64::MAX };
        let mut from_zero = pass;
        from_zero.previous[0] = 0.0;
        let mut memory = pass;
        memory.inputs[1] = f64::INFINITY;
        for (mut n, pass, delta, learn, name) in [
            (net, pass, f64::NAN, true, "RFNN output weights"),
            (net, pass, f64::MAX, true, "RFNN output weights"),
            (recurrent, from_zero, f64::MAX, true, "RFNN recurrent weights"),
            (net, memory, 1e-3, true, "RFNN membership centres"),
            (net, memory, 1e-3, false, "RFNN recurrent memory"),
        ] {
            let before = n;
            assert_eq!(n.end_sample(&pass, delta, 1.0, learn), Err(name));
            assert_eq!(n, before, "{name}");
        }
    }

    #[test]
    fn learning_step_is_gradient_ascent_on_t_times_delta() {
        // For a small step, T_d_hat changes by about h*delta*sum lr*(dT/dtheta)^2 >= 0 in the
        // direction of delta: the update raises T_d_hat when e > 0 (the shaft lags, more torque).
        let net = perturbed(3);
        let (e, edot) = (4e-4, -3e-3);
        let pass = net.forward(e, edot);
        let g = net.gradient(&pass);
        let rates = net.config.rates;
        let h = 1e-9;
        for delta in [1.0, -1.0] {
            let mut learned = net;
            learned.end_sample(&pass, delta, h, true).unwrap();
            learned.memory = net.memory; // compare at the same memory
            let change = learned.forward(e, edot).output - pass.output;
            let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
            let predicted = h * delta
                * (rates.output_weight * sq(&g.output_weights)
                    + rates.centre * g.centres.iter().map(|c| sq(c)).sum::<f64>()
                    + rates.width * g.widths.iter().map(|c| sq(c)).sum::<f64>()
                    + rates.recurrent * sq(&g.recurrent_weights));
            assert!(change * delta > 0.0);
            assert!((change - predicted).abs() < 1e-6 * predicted.abs(), "{change} vs {predicted}");
        }
    }

    #[test]
    fn same_seed_same_bits_different_seed_different_weights() {
        let a = Rfnn::new(config(), 0);
        let b = Rfnn::new(config(), 0);
        let bits = |n: &Rfnn| -> Vec<u64> {
            n.output_weights.iter().chain(&n.recurrent_weights).map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&a), bits(&b));
        for seed in [1, -1, 42, i32::MAX, i32::MIN] {
            let c = Rfnn::new(config(), seed);
            assert_ne!(bits(&a), bits(&c), "seed {seed}");
        }
        // Ranges of the initialisation.
        for seed in 0..50 {
            let n = Rfnn::new(config(), seed);
            assert!(n.output_weights.iter().all(|w| w.abs() <= INITIAL_OUTPUT_WEIGHT));
            assert!(n.recurrent_weights.iter().all(|r| (0.0..INITIAL_RECURRENT_WEIGHT).contains(r)));
            assert_eq!(n.centres, [INITIAL_CENTRES; INPUTS]);
            assert_eq!(n.widths, [[INITIAL_WIDTH; RULES]; INPUTS]);
        }
        // A run of learning is reproducible to the bit.
        let run = || {
            let mut n = Rfnn::new(config(), 5);
            for k in 0..1000 {
                let t = k as f64 * 0.004;
                let (e, edot) = (1e-3 * (3.0 * t).sin(), 3e-3 * (3.0 * t).cos());
                let pass = n.forward(e, edot);
                n.end_sample(&pass, e, 0.004, true).unwrap();
            }
            n
        };
        let (r1, r2) = (run(), run());
        assert_eq!(format!("{r1:?}"), format!("{r2:?}"));
    }

    #[test]
    fn splitmix_reference_values() {
        // Published SplitMix64 outputs for seed 1234567.
        let mut rng = SplitMix64::new(1234567);
        assert_eq!(rng.next_u64(), 6457827717110365317);
        assert_eq!(rng.next_u64(), 3203168211198807973);
    }

    #[test]
    fn clamps_hold() {
        let mut n = perturbed(9);
        let mut c = n.config;
        c.rates = LearningRates { output_weight: 1e6, centre: 1e6, width: 1e6, recurrent: 1e6 };
        n.config = c;
        for k in 0..2000 {
            let t = k as f64 * 0.004;
            let e = 2e-3 * (1.7 * t).sin();
            let edot = 2e-2 * (2.3 * t).cos();
            let pass = n.forward(e, edot);
            n.end_sample(&pass, if k % 2 == 0 { 1.0 } else { -1.0 }, 0.004, true).unwrap();
            assert!(n.widths.iter().flatten().all(|&s| s >= MIN_WIDTH), "width below clamp");
            assert!(n.recurrent_weights.iter().all(|r| r.abs() <= MAX_RECURRENT_WEIGHT));
        }
        // The clamps were actually exercised.
        assert!(n.recurrent_weights.iter().any(|r| r.abs() == MAX_RECURRENT_WEIGHT)
            || n.widths.iter().flatten().any(|&s| s == MIN_WIDTH));
    }

    #[test]
    fn memory_advances_without_learning() {
        let mut n = Rfnn::new(config(), 0);
        let before = n;
        let pass = n.forward(1e-3, 0.0);
        n.end_sample(&pass, 1.0, 0.004, false).unwrap();
        assert_eq!(n.output_weights, before.output_weights);
        assert_eq!(n.memory, [1.0 + before.recurrent_weights[0] * 0.0, 0.0]);
        let pass2 = n.forward(0.0, 0.0);
        assert_eq!(pass2.inputs[0], before.recurrent_weights[0] * 1.0);
    }

    #[test]
    fn the_width_floor_keeps_a_nan_visible() {
        assert!(super::at_least(f64::NAN, MIN_WIDTH).is_nan());
        assert_eq!(super::at_least(f64::NEG_INFINITY, MIN_WIDTH), MIN_WIDTH);
        assert_eq!(super::at_least(0.01, MIN_WIDTH), MIN_WIDTH);
        assert_eq!(super::at_least(0.3, MIN_WIDTH), 0.3);
    }
}
