//! The tests' plain DOPRI5 (tests/common/dopri5.rs): accuracy, order, stability at long calls,
//! landing on the call length, fresh first derivative per call, errors, warm-up.

mod common;

use common::dopri5::Dopri5;
use frictionfmu::integrate::{IntegrationError, OdeSystem};

/// x' = lambda*x, complex lambda as a 2-D real system.
struct Linear2 {
    a: [[f64; 2]; 2],
}
impl OdeSystem<2> for Linear2 {
    fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
        [
            self.a[0][0] * x[0] + self.a[0][1] * x[1],
            self.a[1][0] * x[0] + self.a[1][1] * x[1],
        ]
    }
}

#[test]
fn harmonic_oscillator_matches_cos_sin() {
    let system = Linear2 {
        a: [[0.0, 1.0], [-1.0, 0.0]],
    };
    let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
    let mut x = [1.0, 0.0];
    let h = 0.01;
    for n in 1..=1000 {
        solver.advance(&system, &mut x, h).unwrap();
        let t = n as f64 * h;
        assert!((x[0] - t.cos()).abs() < 1e-8, "t = {t}: {x:?}");
        assert!((x[1] + t.sin()).abs() < 1e-8, "t = {t}: {x:?}");
    }
}

#[test]
fn fifth_order_convergence_on_a_fixed_step() {
    // With a huge tolerance no step is rejected and every call is one step of length h:
    // the global error must fall like h^5.
    let system = Linear2 {
        a: [[0.0, 1.0], [-1.0, 0.0]],
    };
    let error_at = |h: f64| {
        let mut solver = Dopri5::new(1e3, [1.0, 1.0]);
        let mut x = [1.0, 0.0];
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            solver.advance(&system, &mut x, h).unwrap();
        }
        assert_eq!(solver.stats().accepted_steps, n as u64);
        (x[0] - 1f64.cos()).abs().max((x[1] + 1f64.sin()).abs())
    };
    let ratio = error_at(0.1) / error_at(0.05);
    assert!((25.0..40.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn stiff_decay_stays_stable_at_long_calls() {
    // x' = -1e5*(x - 1), y' = -y: the step is limited by stability, not accuracy.
    let system = Linear2 {
        a: [[-1e5, 0.0], [0.0, -1.0]],
    };
    struct Shifted(Linear2);
    impl OdeSystem<2> for Shifted {
        fn derivative(&self, x: &[f64; 2]) -> [f64; 2] {
            let d = self.0.derivative(&[x[0] - 1.0, x[1]]);
            [d[0], d[1]]
        }
    }
    let system = Shifted(system);
    let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
    let mut x = [0.0, 1.0];
    for _ in 0..20 {
        solver.advance(&system, &mut x, 0.05).unwrap();
    }
    assert!((x[0] - 1.0).abs() < 1e-10, "{x:?}");
    assert!((x[1] - (-1.0f64).exp()).abs() < 1e-9, "{x:?}");
}

#[test]
fn lands_exactly_on_the_call_length() {
    // x' = 1: the state is the elapsed time, so any drift would show.
    struct Clock;
    impl OdeSystem<1> for Clock {
        fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
            [1.0]
        }
    }
    let mut solver = Dopri5::new(1e-10, [1.0]);
    let mut x = [0.0];
    solver.advance(&Clock, &mut x, 0.3).unwrap();
    assert!((x[0] - 0.3).abs() <= 4.0 * f64::EPSILON, "{x:?}"); // roundoff of the sum only
    let mut y = [0.0];
    for _ in 0..1000 {
        solver.advance(&Clock, &mut y, 0.004).unwrap();
    }
    assert!((y[0] - 4.0).abs() <= 1e-12, "{y:?}");
}

#[test]
fn first_derivative_is_recomputed_each_call() {
    // x' = u with u changed between calls: FSAL across calls would use the stale u.
    struct Input(f64);
    impl OdeSystem<1> for Input {
        fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
            [self.0]
        }
    }
    let mut solver = Dopri5::new(1e-10, [1.0]);
    let mut x = [0.0];
    solver.advance(&Input(1.0), &mut x, 1.0).unwrap();
    solver.advance(&Input(-3.0), &mut x, 1.0).unwrap();
    assert!((x[0] + 2.0).abs() < 1e-14, "{x:?}");
}

#[test]
fn errors_leave_the_state_unchanged() {
    struct Blowup;
    impl OdeSystem<1> for Blowup {
        fn derivative(&self, x: &[f64; 1]) -> [f64; 1] {
            [x[0] * x[0]] // x = 1/(1 - t): infinite at t = 1
        }
    }
    let mut solver = Dopri5::new(1e-10, [1.0]);
    let mut x = [1.0];
    let result = solver.advance(&Blowup, &mut x, 2.0);
    assert!(
        matches!(
            result,
            Err(IntegrationError::StepSizeUnderflow | IntegrationError::NonFinite)
        ),
        "{result:?}"
    );
    assert_eq!(x, [1.0]);

    struct NotANumber;
    impl OdeSystem<1> for NotANumber {
        fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
            [f64::NAN]
        }
    }
    assert_eq!(
        solver.advance(&NotANumber, &mut x, 1.0),
        Err(IntegrationError::NonFinite)
    );
    let mut bad = [f64::INFINITY];
    assert_eq!(
        solver.advance(&Clock1, &mut bad, 1.0),
        Err(IntegrationError::NonFinite)
    );

    let mut limited = Dopri5::new(1e-12, [1.0, 1.0]);
    limited.max_steps_per_call = 10;
    let oscillator = Linear2 {
        a: [[0.0, 1.0], [-1.0, 0.0]],
    };
    let mut y = [1.0, 0.0];
    assert_eq!(
        limited.advance(&oscillator, &mut y, 100.0),
        Err(IntegrationError::TooManySteps)
    );
    assert_eq!(y, [1.0, 0.0]);
}

struct Clock1;
impl OdeSystem<1> for Clock1 {
    fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
        [1.0]
    }
}

#[test]
fn smooth_calls_take_few_steps_once_warmed_up() {
    let system = Linear2 {
        a: [[0.0, 1.0], [-1.0, 0.0]],
    };
    let mut solver = Dopri5::new(1e-10, [1.0, 1.0]);
    let mut x = [1.0, 0.0];
    solver.advance(&system, &mut x, 0.004).unwrap();
    solver.reset_stats();
    for _ in 0..1000 {
        solver.advance(&system, &mut x, 0.004).unwrap();
    }
    let stats = solver.stats();
    assert_eq!(stats.rejected_steps, 0);
    assert!(stats.accepted_steps <= 2000, "{stats:?}");
}
