//! The sweep's per-run metrics, computed as cosim/sweep_worker.py `metrics` computes them with
//! numpy, to the last bit: the same windows (steps ending after 1 s), the same chattering
//! threshold, and numpy's pairwise summation for the mean of e^2 (a plain running sum would
//! differ in the last bits over thousands of samples).

/// numpy's `pairwise_sum` for float64 (numpy/_core/src/umath/loops_utils.h.src): blocks of
/// up to 128 summed in 8 interleaved accumulators, longer arrays split in two at a multiple of 8.
pub fn numpy_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for &x in a {
            res += x;
        }
        res
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let mut i = 8;
        while i < n - n % 8 {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            res += a[i];
            i += 1;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        numpy_sum(&a[..n2]) + numpy_sum(&a[n2..])
    }
}

/// sqrt(mean(x^2)) as np.sqrt(np.mean(np.square(x))); nan for an empty trace.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let squares: Vec<f64> = x.iter().map(|v| v * v).collect();
    (numpy_sum(&squares) / x.len() as f64).sqrt()
}

/// np.max of values: nan if any is nan (numpy propagates it), `empty` for none.
fn max_or(values: impl Iterator<Item = f64>, empty: f64) -> f64 {
    let mut best: Option<f64> = None;
    for v in values {
        if v.is_nan() {
            return f64::NAN;
        }
        best = Some(best.map_or(v, |b: f64| b.max(v)));
    }
    best.unwrap_or(empty)
}

/// max |x|; nan for an empty trace.
pub fn peak(x: &[f64]) -> f64 {
    max_or(x.iter().map(|v| v.abs()), f64::NAN)
}

/// |u[k+1] - u[k]| of the steps that end after `t_from` (t[k+1] > t_from).
fn late_changes<'a>(t: &'a [f64], u: &'a [f64], t_from: f64) -> impl Iterator<Item = f64> + 'a {
    (1..u.len().min(t.len())).filter(move |&k| t[k] > t_from).map(move |k| (u[k] - u[k - 1]).abs())
}

/// cosim.metrics.peak_du_after(t, u, 1.0): the largest change of u per sample after 1 s; 0
/// when no step ends after it.
pub fn peak_du_after(t: &[f64], u: &[f64], t_from: f64) -> f64 {
    max_or(late_changes(t, u, t_from), 0.0)
}

/// The fraction of the steps after 1 s whose change of u exceeds `du_chatter`; 0 for none.
pub fn chatter(t: &[f64], u: &[f64], t_from: f64, du_chatter: f64) -> f64 {
    let (mut above, mut all) = (0usize, 0usize);
    for du in late_changes(t, u, t_from) {
        all += 1;
        above += (du > du_chatter) as usize;
    }
    if all == 0 { 0.0 } else { above as f64 / all as f64 }
}

/// The four metrics of one run: rms_e, max_e, max_du, chatter.
pub struct Metrics {
    pub rms_e: f64,
    pub max_e: f64,
    pub max_du: f64,
    pub chatter: f64,
}

pub fn metrics(t: &[f64], e: &[f64], u: &[f64], du_chatter: f64) -> Metrics {
    Metrics {
        rms_e: rms(e),
        max_e: peak(e),
        max_du: peak_du_after(t, u, 1.0),
        chatter: chatter(t, u, 1.0, du_chatter),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairwise_sum_is_exact_on_integers_and_splits_long_arrays() {
        let a: Vec<f64> = (1..=1000).map(|i| i as f64).collect();
        assert_eq!(numpy_sum(&a), 500500.0);
        // 0.1 summed 1000 times: a running sum gives 99.9999999999986, numpy 100.00000000000001
        // (np.sum(np.full(1000, 0.1))): the pairwise order, not the running one.
        let tenths = vec![0.1; 1000];
        assert_eq!(numpy_sum(&tenths), 100.00000000000001);
        assert_ne!(tenths.iter().sum::<f64>(), numpy_sum(&tenths));
    }

    #[test]
    fn windows_and_empty_traces_follow_cosim_metrics() {
        let t = [0.0, 0.5, 1.0, 1.5, 2.0];
        let u = [0.0, 5.0, 5.0, 3.0, 3.5];
        assert_eq!(peak_du_after(&t, &u, 1.0), 2.0); // the 0 -> 5 jump ends at 0.5 s: left out
        assert_eq!(chatter(&t, &u, 1.0, 1.0), 0.5);
        assert_eq!(peak_du_after(&t[..2], &u[..2], 1.0), 0.0);
        assert!(rms(&[]).is_nan() && peak(&[]).is_nan());
        assert!(peak(&[1.0, f64::NAN, 2.0]).is_nan());
        assert_eq!(rms(&[3.0, 4.0]), 12.5f64.sqrt());
    }
}
