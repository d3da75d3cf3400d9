//! One step of Dormand & Prince's 5(4) pair (DOPRI5) and Hairer's starting step.
//!
//! Hairer, Nørsett & Wanner, *Solving ODEs I*, sec. II.4-5: the 5th-order solution is propagated
//! (local extrapolation), the embedded 4th-order one only estimates the error; the last stage is
//! the first of the next step (FSAL). No heap allocation: every buffer is a `[f64; N]` on the
//! stack. The step-size control around it is the caller's ([`Dopri5Ros4`](super::dopri5_ros4::Dopri5Ros4)).

use super::{IntegrationError, OdeSystem, StepStats};
use crate::finite::all_finite;

// Butcher tableau of Dormand & Prince (1980), row by row; the nodes c_i are not needed
// (autonomous system).
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0];
const A6: [f64; 5] = [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0];
/// 5th-order weights b1, b3, b4, b5, b6 (b2 = b7 = 0; = row 7 of the tableau, hence FSAL).
const B: [f64; 5] = [35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0];
/// Error weights e1, e3, e4, e5, e6, e7 (e2 = 0): 5th-order minus embedded 4th-order weights.
const E: [f64; 6] = [71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// The result of one DOPRI5 step.
pub struct Dopri5Step<const N: usize> {
    /// The 5th-order solution.
    pub new_x: [f64; N],
    /// f(new_x): the first stage of the next step (FSAL).
    pub k7: [f64; N],
    /// Scaled error norm (max over the components of |estimate_i|/(tolerance*(scale_i + |x_i|))).
    pub error: f64,
    /// Hairer's stiffness estimate `|h*lambda|^2 ~ h^2*|k7 - k6|^2/|new_x - y6|^2` (stages 6 and 7
    /// are both at c = 1; *Solving ODEs II*, sec. IV.2, eq. 2.11; dopri5.f): the step is
    /// stability-limited where it exceeds 3.25^2.
    pub stiffness_squared: f64,
}

/// One DOPRI5 step of size `step` from `x` with `k1 = f(x)`; `None` if a stage is not finite
/// (the caller shrinks the step). `last_stage` evaluates f at the new point (`system.derivative`
/// bit for bit). Evaluations are counted in `stats`.
#[inline]
pub fn dopri5_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &[f64; N],
    k1: &[f64; N],
    step: f64,
    tolerance: f64,
    scale: &[f64; N],
    stats: &mut StepStats,
    last_stage: impl FnOnce(&[f64; N]) -> [f64; N],
) -> Option<Dopri5Step<N>> {
    let h = step;
    let ([a21], [a31, a32], [a41, a42, a43]) = (A2, A3, A4);
    let ([a51, a52, a53, a54], [a61, a62, a63, a64, a65]) = (A5, A6);
    let [b1, b3, b4, b5, b6] = B;
    let [e1, e3, e4, e5, e6, e7] = E;
    let mut evaluate = |y: &[f64; N]| {
        stats.evaluations += 1;
        system.derivative(y)
    };
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i] + h * (a21 * k1[i]);
    }
    let k2 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (a31 * k1[i] + a32 * k2[i]);
    }
    let k3 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
    }
    let k4 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
    }
    let k5 = evaluate(&y);
    for i in 0..N {
        y[i] = x[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
    }
    let y6 = y;
    let k6 = evaluate(&y6);
    let mut new_x = [0.0; N];
    for i in 0..N {
        new_x[i] = x[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
    }
    // f(new_x), by the caller's function (which may also take J there); counted like the others.
    stats.evaluations += 1;
    let k7 = last_stage(&new_x);
    // One check of every stage and the solution, at the end: a non-finite stage makes the
    // later ones meaningless but harmless (plain arithmetic), and the step is refused all the same.
    if !all_finite([k2, k3, k4, k5, k6, k7, new_x].as_flattened()) {
        return None;
    }

    let mut error: f64 = 0.0;
    let (mut slope_change, mut point_change) = (0.0, 0.0);
    for i in 0..N {
        let estimate = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
        let allowed = tolerance * (scale[i] + x[i].abs().max(new_x[i].abs()));
        error = error.max(estimate.abs() / allowed);
        slope_change += (k7[i] - k6[i]) * (k7[i] - k6[i]);
        point_change += (new_x[i] - y6[i]) * (new_x[i] - y6[i]);
    }
    let stiffness_squared = if point_change > 0.0 { h * h * slope_change / point_change } else { 0.0 };
    error.is_finite().then_some(Dopri5Step { new_x, k7, error, stiffness_squared })
}

/// Starting step (Hairer, *Solving ODEs I*, sec. II.4, "starting step size"), at most `h`, from
/// `x` with `k1 = f(x)`; costs one evaluation of f (counted in `stats`). Shared by the
/// integrators.
pub fn starting_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &[f64; N],
    k1: &[f64; N],
    h: f64,
    tolerance: f64,
    scale: &[f64; N],
    stats: &mut StepStats,
) -> Result<f64, IntegrationError> {
    let weight = |i: usize| tolerance * (scale[i] + x[i].abs());
    let norm = |v: &[f64; N]| (0..N).map(|i| (v[i] / weight(i)).abs()).fold(0.0, f64::max);
    let state_norm = norm(x);
    let slope_norm = norm(k1);
    let mut step = if state_norm < 1e-5 || slope_norm < 1e-5 {
        1e-6 * h
    } else {
        0.01 * state_norm / slope_norm
    };
    step = step.min(h);
    let mut probe = *x;
    for i in 0..N {
        probe[i] += step * k1[i];
    }
    stats.evaluations += 1;
    let k_probe = system.derivative(&probe);
    if !all_finite(&k_probe) {
        return Err(IntegrationError::NonFinite);
    }
    let mut difference = [0.0; N];
    for i in 0..N {
        difference[i] = k_probe[i] - k1[i];
    }
    let curvature = norm(&difference) / step;
    let largest = curvature.max(slope_norm);
    let order_based = if largest <= 1e-15 {
        (1e-3 * step).max(1e-6 * h)
    } else {
        (0.01 / largest).powf(0.2)
    };
    Ok((100.0 * step).min(order_based).min(h))
}
