//! The position input as an incremental encoder gives it (interface parameter
//! `q_encoder_counts` of the controller). Beyond the paper, whose simulations use the exact q.
//!
//! An encoder counter reports the count N with `q` in `[N*res, (N+1)*res)`,
//! `res = 2*pi/encoder_counts`: the plant's `q_meas = floor(q/res)*res` and any counter that
//! truncates. Used as is, that reading is biased by `-res/2` on average, and a loop with integral
//! action (the integral of e in s, eq. 9; U_hat, eq. 41) drives the *reading* to the reference:
//! the true error keeps a mean of `-res/2`, an RMS floor of `res/2` (7.9e-5 rad at 40,000
//! counts; docs/sensing.md). Told the resolution, the controller takes the middle of the count,
//! `q_reading + res/2`, the estimate with the least worst-case error; what remains is the
//! position within the count, zero-mean, RMS `res/sqrt(12)` (4.5e-5 rad at 40,000 counts) for a
//! uniformly swept count.
//!
//! `q_encoder_counts = 0` (the default): the position input is used as it is (an exact q, or a
//! reading whose convention the controller is not told).

use std::f64::consts::PI;

/// The offset (rad) added to the position input: `pi/counts`, half a count; 0 for 0 counts.
#[inline]
pub fn count_centre_offset(counts: i32) -> f64 {
    if counts > 0 { PI / counts as f64 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The plant's reading (src/models/lugre_ball_screw: floor(q/res)*res).
    fn reading(q: f64, counts: i32) -> f64 {
        let res = TAU / counts as f64;
        (q / res).floor() * res
    }

    #[test]
    fn the_centred_reading_is_unbiased_and_at_most_half_a_count_off() {
        let counts = 40_000;
        let res = TAU / counts as f64;
        let offset = count_centre_offset(counts);
        let (mut sum, mut sum2, mut worst, n) = (0.0, 0.0, 0.0f64, 100_000);
        let (mut raw_sum, mut raw_sum2) = (0.0, 0.0);
        for k in 0..n {
            // Positions swept over many counts, on both sides of 0.
            let q = -0.3 + 0.6 * (k as f64 + 0.5) / n as f64;
            let raw = q - reading(q, counts);
            let centred = q - (reading(q, counts) + offset);
            (raw_sum, raw_sum2) = (raw_sum + raw, raw_sum2 + raw * raw);
            (sum, sum2) = (sum + centred, sum2 + centred * centred);
            worst = worst.max(centred.abs());
        }
        let nf = n as f64;
        // Raw: mean res/2, RMS res/sqrt(3); centred: mean 0, RMS res/sqrt(12), |error| <= res/2.
        assert!((raw_sum / nf - res / 2.0).abs() < 0.01 * res, "{}", raw_sum / nf / res);
        assert!(((raw_sum2 / nf).sqrt() - res / 3f64.sqrt()).abs() < 0.01 * res);
        assert!((sum / nf).abs() < 0.01 * res, "mean {}", sum / nf / res);
        assert!(((sum2 / nf).sqrt() - res / 12f64.sqrt()).abs() < 0.01 * res);
        assert!(worst <= res / 2.0 * (1.0 + 1e-9));
    }

    #[test]
    fn no_counts_no_offset() {
        assert_eq!(count_centre_offset(0), 0.0);
        assert_eq!(count_centre_offset(-5), 0.0);
        assert!((count_centre_offset(40_000) - 7.853981633974483e-5).abs() < 1e-18);
    }
}
