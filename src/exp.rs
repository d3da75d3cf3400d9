//! `exp` for the per-step hot paths (the Stribeck decay of eq. 4 in every plant stage, the RFNN
//! memberships of eq. 25, the observer's nominal friction): about 20 instructions inline, where
//! the C library's costs about 50 behind a call, its PLT stub and its errno wrapper (15 % of a
//! native closed-loop step). Being the same code on every target, it also makes the FMUs'
//! trajectories independent of the platform's libm (msvcrt, glibc with or without FMA).
//!
//! Tang's table method, as in ARM's optimized-routines (glibc's and musl's `exp`):
//! `x = (k*128 + j)*ln2/128 + r` with |r| <= ln2/256, `exp(x) = 2^k * 2^(j/128) * exp(r)`,
//! `2^(j/128) = H[j]*(1 + T[j])` from a 128-entry table (src/exp_table.rs, written by
//! scripts/exp_table.py in 60-digit arithmetic), and `exp(r) - 1` by its Taylor polynomial of
//! degree 5 (truncation below 1e-18 relative for |r| <= ln2/256). Error within 1 ulp of the
//! correctly rounded result; tests compare with `f64::exp`.
//!
//! Only |x| in [2^-54, 512) takes this path, where 2^k is a normal number and nothing over- or
//! underflows; tiny, huge, infinite and NaN arguments go to `f64::exp`.

#[path = "exp_table.rs"]
mod table;

use table::{INV_LN2_N, LN2_N_HI, LN2_N_LO, TABLE};

/// 1.5*2^52: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6755399441055744.0;
/// The exponent field (top 12 bits less the sign) of 2^-54 and of 512.
const TINY_TOP: u64 = 0x3c9;
const HUGE_TOP: u64 = 0x408;

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    let top = (x.to_bits() >> 52) & 0x7ff;
    if top.wrapping_sub(TINY_TOP) >= HUGE_TOP - TINY_TOP {
        return x.exp();
    }
    // k*128 + j = round(x*128/ln2), and r = x - (k*128 + j)*ln2/128 in two parts (the high
    // product is exact).
    let shifted = x * INV_LN2_N + SHIFT;
    let ki = shifted.to_bits();
    let kd = shifted - SHIFT;
    let r = x - kd * LN2_N_HI - kd * LN2_N_LO;
    let [tail, scale_bits] = TABLE[(ki % 128) as usize];
    // 2^k enters through the exponent field: (ki << 45) adds k there (the table entry was
    // stored less j << 45).
    let scale = f64::from_bits(scale_bits.wrapping_add(ki << 45));
    let r2 = r * r;
    let expm1 = f64::from_bits(tail) + r + r2 * (0.5 + r * (1.0 / 6.0)) + r2 * r2 * (1.0 / 24.0 + r * (1.0 / 120.0));
    scale + scale * expm1
}

#[cfg(test)]
mod tests {
    use super::exp;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// Within 1 ulp of the C library everywhere it is used and beyond, and equal to it almost
    /// everywhere (both are within ~0.51 ulp of the exact value).
    #[test]
    fn agrees_with_the_c_library() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let (mut worst, mut differ, n) = (0, 0, 2_000_000);
        for i in 0..n {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            // Half the points over the whole range, half near 0 where the RFNN and the
            // Stribeck decay live.
            let x = if i % 2 == 0 { -745.0 + 1455.0 * unit } else { -40.0 * unit * unit };
            let d = ulps(exp(x), x.exp());
            worst = worst.max(d);
            differ += (d != 0) as u64;
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert!(differ * 1000 < n, "{differ} of {n} differ from the C library");
    }

    #[test]
    fn edges_and_special_values() {
        for x in [0.0, -0.0, 1e-300, -1e-17, 5e-17, 511.99, 512.0, -512.0, -511.99, 709.78, 709.8, -708.0, -745.0, -746.0, -1e6, 1e6] {
            assert!(ulps(exp(x), x.exp()) <= 1, "exp({x}) = {} vs {}", exp(x), x.exp());
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(1.0), std::f64::consts::E);
        assert_eq!(exp(-1.0), 1.0 / std::f64::consts::E);
        // Every table entry is hit by some j/128*ln2 and checked there.
        for j in -300..300 {
            let x = j as f64 * std::f64::consts::LN_2 / 128.0;
            assert!(ulps(exp(x), x.exp()) <= 1, "exp({x})");
        }
    }
}
