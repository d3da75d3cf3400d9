//! Desired trajectory q_d(t) and its analytic derivatives.
//!
//! The paper (section 3.1) prints `q_d = 0.2*exp(2*pi*0.3*t)*sin(2*pi*0.05*t)`, which grows to
//! e^37 at 20 s. We read it as (docs/paper-notes.md, misprint 1)
//!
//! `q_d(t) = A*(1 - exp(-a*t))*sin(w*t)`, with `A = 0.2 rad`, `a = 2*pi*0.3 1/s`, `w = 2*pi*0.05 rad/s`,
//!
//! so that q_d(0) = qdot_d(0) = 0, the period is 20 s and the top speed is about 0.069 rad/s.
//! The velocity and acceleration are the exact derivatives (not finite differences), because the
//! observer (eq. 38) and the law (eq. 11) use qddot_d directly.

use core::f64::consts::PI;

/// Amplitude A of the paper profile (rad).
pub const PAPER_AMPLITUDE: f64 = 0.2;
/// Rate a = 2*pi*0.3 of the start-up envelope (1/s).
pub const PAPER_ENVELOPE_RATE: f64 = 2.0 * PI * 0.3;
/// Angular frequency w = 2*pi*0.05 of the sine (rad/s); period 20 s.
pub const PAPER_ANGULAR_FREQUENCY: f64 = 2.0 * PI * 0.05;

/// Desired position, velocity and acceleration at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceSample {
    /// q_d (rad).
    pub position: f64,
    /// qdot_d (rad/s).
    pub velocity: f64,
    /// qddot_d (rad/s^2).
    pub acceleration: f64,
}

/// Where the controller takes its reference from (interface parameter `reference`).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceSource {
    /// 0: the inputs q_ref, qdot_ref, qddot_ref.
    External = 0,
    /// 1: the paper profile, [`paper_reference`].
    Paper = 1,
}

impl TryFrom<i32> for ReferenceSource {
    type Error = String;
    fn try_from(value: i32) -> Result<Self, String> {
        match value {
            0 => Ok(ReferenceSource::External),
            1 => Ok(ReferenceSource::Paper),
            _ => Err(format!("reference = {value} must be 0 (external inputs) or 1 (paper profile)")),
        }
    }
}

impl ReferenceSource {
    /// The reference in use at time `t`: the paper profile, or `external` passed through.
    #[inline]
    pub fn sample(self, t: f64, external: ReferenceSample) -> ReferenceSample {
        match self {
            ReferenceSource::External => external,
            ReferenceSource::Paper => paper_reference(t),
        }
    }
}

/// The paper profile `q_d = A*(1 - exp(-a t))*sin(w t)` (misprint 1 corrected) with
///
/// - `qdot_d  = A*[a*E*S + (1 - E)*w*C]`,
/// - `qddot_d = A*[-a^2*E*S + 2*a*w*E*C - (1 - E)*w^2*S]`,
///
/// where `E = exp(-a t)`, `S = sin(w t)`, `C = cos(w t)`. Meant for t >= 0.
#[inline]
pub fn paper_reference(t: f64) -> ReferenceSample {
    let a = PAPER_ENVELOPE_RATE;
    let w = PAPER_ANGULAR_FREQUENCY;
    let envelope_decay = (-a * t).exp();
    let envelope = 1.0 - envelope_decay;
    let (sine, cosine) = (w * t).sin_cos();
    ReferenceSample {
        position: PAPER_AMPLITUDE * envelope * sine,
        velocity: PAPER_AMPLITUDE * (a * envelope_decay * sine + envelope * w * cosine),
        acceleration: PAPER_AMPLITUDE
            * (-a * a * envelope_decay * sine + 2.0 * a * w * envelope_decay * cosine
                - envelope * w * w * sine),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_rest() {
        let r = paper_reference(0.0);
        assert_eq!(r.position, 0.0);
        assert_eq!(r.velocity, 0.0);
        // qddot_d(0) = 2*A*a*w, the envelope times the sine slope.
        let expected = 2.0 * PAPER_AMPLITUDE * PAPER_ENVELOPE_RATE * PAPER_ANGULAR_FREQUENCY;
        assert!((r.acceleration - expected).abs() < 1e-15);
    }

    #[test]
    fn derivatives_match_central_differences() {
        let h = 1e-5;
        for i in 0..=400 {
            let t = 0.05 * i as f64;
            let r = paper_reference(t);
            let tm = (t - h).max(0.0);
            let tp = t + h;
            let (rm, rp) = (paper_reference(tm), paper_reference(tp));
            let dq = (rp.position - rm.position) / (tp - tm);
            let dv = (rp.velocity - rm.velocity) / (tp - tm);
            // One-sided at t = 0: first-order error h*qddot/2, else O(h^2).
            let tol = if i == 0 { 1e-5 } else { 1e-8 };
            assert!((dq - r.velocity).abs() < tol, "t={t}: {dq} vs {}", r.velocity);
            assert!((dv - r.acceleration).abs() < tol.max(1e-7), "t={t}: {dv} vs {}", r.acceleration);
        }
    }

    #[test]
    fn period_and_speed() {
        // After the envelope has settled (a*t >> 1) the profile is periodic with period 20 s.
        for i in 0..100 {
            let t = 20.0 + 0.1 * i as f64; // exp(-a*20) = 4e-17
            let (r1, r2) = (paper_reference(t), paper_reference(t + 20.0));
            assert!((r1.position - r2.position).abs() < 1e-12);
            assert!((r1.velocity - r2.velocity).abs() < 1e-12);
        }
        // Zero crossings of the sine at 10 s and 20 s, peak 0.2 rad at 25 s (envelope settled).
        assert!(paper_reference(10.0).position.abs() < 1e-12);
        assert!(paper_reference(20.0).position.abs() < 1e-12);
        assert!((paper_reference(25.0).position - 0.2).abs() < 1e-12);
        assert!(paper_reference(25.0).velocity.abs() < 1e-12);
        // Top speed about 0.069 rad/s (docs/paper-notes.md), near the Stribeck velocity.
        let top = (0..20000).map(|i| paper_reference(i as f64 * 1e-3).velocity.abs()).fold(0.0, f64::max);
        assert!((top - 0.069).abs() < 0.002, "top speed {top}");
    }

    #[test]
    fn source_selection() {
        assert_eq!(ReferenceSource::try_from(0), Ok(ReferenceSource::External));
        assert_eq!(ReferenceSource::try_from(1), Ok(ReferenceSource::Paper));
        assert!(ReferenceSource::try_from(2).unwrap_err().contains("reference = 2"));
        let ext = ReferenceSample { position: 1.0, velocity: 2.0, acceleration: 3.0 };
        assert_eq!(ReferenceSource::External.sample(7.0, ext), ext);
        assert_eq!(ReferenceSource::Paper.sample(7.0, ext), paper_reference(7.0));
    }
}
