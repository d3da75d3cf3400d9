//! One step of the L-stable Rosenbrock method ROS4 for small stiff systems.
//!
//! Hairer & Wanner, *Solving ODEs II*, sec. IV.7, transformed form (eq. 7.25) for an autonomous
//! system x' = f(x) with Jacobian J = f'(x0):
//!
//! ```text
//! (I/(h*gamma) - J) u_i = f(x0 + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij/h) u_j,   i = 1..4
//! x1 = x0 + sum_i m_i u_i,        error estimate = sum_i e_i u_i
//! ```
//!
//! Coefficients: the L-stable set "LSTAB" of Table IV.7.2 (E. Hairer's ros4.f, subroutine
//! LSTAB): order 4 with an embedded order-3 estimate, 4 stages, 3 evaluations of f (stage 4 reuses
//! the f of stage 3), gamma = 0.57282. The method is L-stable for the exact gamma; with gamma
//! rounded as printed its stability function tends to R(inf) = -1.52e-5 instead of 0, still a
//! damping by 6.6e4 per step. So the stiff bristle relaxation (rate |qdot|/g up to ~6e4 1/s in a
//! runaway) is damped at any step, and the step is set by accuracy.
//!
//! The matrix `I/(h*gamma) - J` is inverted once per step with nalgebra's closed-form inverse on
//! the stack (N <= 4; measured 35 ns with four products for N = 3, against 113 ns for nalgebra's
//! pivoted LU and four solves).

use nalgebra::{SMatrix, SVector};

use super::{OdeSystem, StepStats};

const GAMMA: f64 = 0.572_82;
const A21: f64 = 2.0;
const A31: f64 = 1.867_943_637_803_922;
const A32: f64 = 0.234_444_971_139_915_6;
const C21: f64 = -7.137_615_036_412_310;
const C31: f64 = 2.580_708_087_951_457;
const C32: f64 = 0.651_595_007_644_797_5;
const C41: f64 = -2.137_148_994_382_534;
const C42: f64 = -0.321_466_969_123_762_6;
const C43: f64 = -0.694_974_250_178_177_9;
const M1: f64 = 2.255_570_073_418_735;
const M2: f64 = 0.287_049_326_218_679_2;
const M3: f64 = 0.435_317_943_184_018_0;
const M4: f64 = 1.093_502_252_409_163;
const E1: f64 = -0.281_543_193_214_115_5;
const E2: f64 = -0.072_761_991_249_389_20;
const E3: f64 = -0.108_219_620_149_531_1;
const E4: f64 = -1.093_502_252_409_163;

/// Order of the error estimate plus one: the estimate scales like h^4.
pub const ESTIMATOR_ORDER: u32 = 4;

/// The result of one ROS4 step.
pub struct Ros4Step<const N: usize> {
    pub new_x: [f64; N],
    /// Scaled error norm: max over i of |estimate_i|/(tolerance*(scale_i + max(|x_i|, |new_x_i|))).
    pub error: f64,
}

/// One ROS4 step of size `step` from `x` with `slope = f(x)` and `jacobian = f'(x)`. `None` if
/// the matrix is singular or a stage is not finite (the caller shrinks the step). Evaluations of
/// f are counted in `stats`.
#[inline]
pub fn ros4_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &[f64; N],
    slope: &[f64; N],
    jacobian: &SMatrix<f64, N, N>,
    step: f64,
    tolerance: f64,
    scale: &[f64; N],
    stats: &mut StepStats,
) -> Option<Ros4Step<N>> {
    let inverse = (SMatrix::<f64, N, N>::from_diagonal_element(1.0 / (GAMMA * step)) - jacobian).try_inverse()?;
    let inverse_step = 1.0 / step;
    let x0 = SVector::<f64, N>::from(*x);
    let mut evaluate = |y: SVector<f64, N>| -> Option<SVector<f64, N>> {
        stats.evaluations += 1;
        let d = system.derivative(&y.into());
        all_finite(&d).then(|| SVector::from(d))
    };

    let u1 = inverse * SVector::from(*slope);
    let f2 = evaluate(x0 + u1 * A21)?;
    let u2 = inverse * (f2 + u1 * (C21 * inverse_step));
    let f3 = evaluate(x0 + u1 * A31 + u2 * A32)?;
    let u3 = inverse * (f3 + (u1 * C31 + u2 * C32) * inverse_step);
    let u4 = inverse * (f3 + (u1 * C41 + u2 * C42 + u3 * C43) * inverse_step);

    let new_x: [f64; N] = (x0 + u1 * M1 + u2 * M2 + u3 * M3 + u4 * M4).into();
    if !all_finite(&new_x) {
        return None;
    }
    let estimate = u1 * E1 + u2 * E2 + u3 * E3 + u4 * E4;
    let mut error: f64 = 0.0;
    for i in 0..N {
        let allowed = tolerance * (scale[i] + x[i].abs().max(new_x[i].abs()));
        error = error.max(estimate[i].abs() / allowed);
    }
    error.is_finite().then_some(Ros4Step { new_x, error })
}

use crate::finite::all_finite;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::OdeJacobian;

    /// x' = A*x.
    struct Linear2([[f64; 2]; 2]);
    impl OdeSystem<2> for Linear2 {
        fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
            let a = &self.0;
            [a[0][0] * x[0] + a[0][1] * x[1], a[1][0] * x[0] + a[1][1] * x[1]]
        }
    }
    impl OdeJacobian<2> for Linear2 {
        fn jacobian(&self, _x: &[f64; 2]) -> SMatrix<f64, 2, 2> {
            let a = &self.0;
            SMatrix::<f64, 2, 2>::new(a[0][0], a[0][1], a[1][0], a[1][1])
        }
    }

    /// x' = -x^2 (nonlinear, so the order conditions beyond the linear ones are exercised).
    struct Quadratic;
    impl OdeSystem<1> for Quadratic {
        fn derivative(&self, x: &[f64; 1]) -> [f64; 1] {
            [-x[0] * x[0]]
        }
    }
    impl OdeJacobian<1> for Quadratic {
        fn jacobian(&self, x: &[f64; 1]) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(-2.0 * x[0])
        }
    }

    fn run_fixed<const N: usize, S: OdeJacobian<N>>(system: &S, x0: [f64; N], h: f64, steps: usize) -> [f64; N] {
        let mut x = x0;
        let mut stats = StepStats::default();
        for _ in 0..steps {
            let (f, j) = system.derivative_with_jacobian(&x);
            x = ros4_step(system, &x, &f, &j, h, 1.0, &[1.0; N], &mut stats).unwrap().new_x;
        }
        assert_eq!(stats.evaluations, 2 * steps as u64, "two evaluations besides f(x0) per step");
        x
    }

    #[test]
    fn fourth_order_convergence_on_a_nonlinear_problem() {
        // x(t) = 1/(1 + t) from x(0) = 1; global error at t = 1 must fall like h^4.
        let error = |steps: usize| (run_fixed(&Quadratic, [1.0], 1.0 / steps as f64, steps)[0] - 0.5).abs();
        let ratio = error(20) / error(40);
        assert!((13.0..19.0).contains(&ratio), "ratio {ratio}");
        // And the oscillator, a linear system with complex eigenvalues.
        let oscillator = Linear2([[0.0, 1.0], [-1.0, 0.0]]);
        let error = |steps: usize| {
            let x = run_fixed(&oscillator, [1.0, 0.0], 1.0 / steps as f64, steps);
            (x[0] - 1f64.cos()).abs().max((x[1] + 1f64.sin()).abs())
        };
        let ratio = error(20) / error(40);
        assert!((13.0..19.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn l_stable_a_huge_step_on_a_stiff_decay_damps_it() {
        // x' = -1e8*x with h = 1: h*lambda = -1e8, where the stability function is at its limit
        // R(inf) = -1.52e-5 (0 for the exact gamma; Hairer's coefficients round it to 0.57282).
        // An explicit method would blow up by ~1e40.
        let stiff = Linear2([[-1e8, 0.0], [0.0, -1.0]]);
        let x = run_fixed(&stiff, [1.0, 1.0], 1.0, 1);
        assert!(x[0].abs() < 2e-5, "{x:?}");
        let x = run_fixed(&stiff, [1.0, 1.0], 0.25, 4);
        assert!(x[0].abs() < 1e-18, "{x:?}");
        assert!((x[1] - (-1f64).exp()).abs() < 0.05, "{x:?}"); // the slow mode at order 4 with h = 1
    }

    #[test]
    fn error_estimate_vanishes_on_a_constant_slope_and_flags_a_large_step() {
        use crate::integrate::Clock;
        let mut stats = StepStats::default();
        let step = ros4_step(&Clock, &[0.0], &[1.0], &SMatrix::zeros(), 0.3, 1e-10, &[1.0], &mut stats).unwrap();
        assert!((step.new_x[0] - 0.3).abs() < 1e-15 && step.error < 1e-3, "{} {}", step.new_x[0], step.error);
        let (f, j) = Quadratic.derivative_with_jacobian(&[1.0]);
        let big = ros4_step(&Quadratic, &[1.0], &f, &j, 1.0, 1e-10, &[1.0], &mut stats).unwrap();
        assert!(big.error > 1.0, "{}", big.error);
    }
}
