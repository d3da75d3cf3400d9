//! Finiteness checks of state arrays, on the hot path of every step and sample.

/// Whether every element is finite, in one branch-free pass: `x*0` is `+-0` for a finite `x`
/// and NaN for an infinite or NaN one, and a sum of zeros cannot overflow, so the sum is zero
/// exactly when all are finite. (The short-circuit `iter().all(is_finite)` branches per element
/// and does not vectorise; these arrays are almost always finite, so the early exit buys nothing.)
#[inline]
pub fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(0.0, |sum, &v| sum + v * 0.0) == 0.0
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn finds_any_non_finite_element() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[0.0, -0.0, 1e308, -1e308, f64::MIN_POSITIVE, 5e-324]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..4 {
                let mut x = [1e308, -1e308, 3.0, -0.0];
                x[at] = bad;
                assert!(!all_finite(&x), "{bad} at {at}");
            }
        }
        // +inf and -inf together: inf*0 is NaN, so they do not cancel.
        assert!(!all_finite(&[f64::INFINITY, f64::NEG_INFINITY]));
    }
}
