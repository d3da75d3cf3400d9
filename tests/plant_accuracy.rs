//! Accuracy of the integrators (`Dopri5` and `Dopri5Ros4`, every check with both) on the
//! ball-screw plant against an independent reference: classic RK4 at a fixed 1 µs step with the
//! same zero-order-hold input (the torque is held over each call).
//! Run with `--nocapture` to see the measured errors and step statistics.

mod common;

use common::dopri5::Dopri5;
use common::{forced_plant_jacobian, rk4_advance, Integrator};
use frictionfmu::integrate::dopri5_ros4::Dopri5Ros4;
use frictionfmu::integrate::{OdeJacobian, OdeSystem, StepStats};
use frictionfmu::plant::{BallScrew, DrivenShaft};
use nalgebra::SMatrix;
use std::f64::consts::PI;

const TOLERANCE: f64 = 1e-10;
/// One call: the plant's declared communication step.
const CALL: f64 = frictionfmu::models::lugre_ball_screw::INFO.default_experiment.step_size;
const CALLS: usize = 5000; // 20 s
/// RK4 sub-steps per 4 ms call: 1 µs.
const REFERENCE_SUBSTEPS: usize = 4000;

struct Comparison {
    max_position_error: f64,
    max_abs_position: f64,
    max_abs_velocity: f64,
    stats: StepStats,
}

impl Comparison {
    fn relative_position_error(&self) -> f64 {
        self.max_position_error / self.max_abs_position
    }
}

/// Runs the plant in `CALLS` calls of 4 ms with the torque `law(t, sampled state)` held over each
/// call, then replays the same torque sequence through the RK4 reference.
fn compare<I: Integrator<3>>(
    plant: &BallScrew,
    law: impl Fn(f64, &[f64; 3]) -> f64,
    calls: usize,
    reference_substeps: usize,
) -> Comparison {
    let mut solver = I::make(TOLERANCE, plant.state_scale());
    let mut x = [0.0; 3];
    let mut torques = Vec::with_capacity(calls);
    let mut trajectory = Vec::with_capacity(calls);
    for n in 0..calls {
        let u = law(n as f64 * CALL, &x);
        torques.push(u);
        solver.step(
                &DrivenShaft {
                    plant,
                    applied_torque: u,
                },
                &mut x,
                CALL,
            )
            .unwrap();
        assert!(x.iter().all(|v| v.is_finite()));
        trajectory.push(x);
    }
    let mut reference = [0.0; 3];
    let mut comparison = Comparison {
        max_position_error: 0.0,
        max_abs_position: 0.0,
        max_abs_velocity: 0.0,
        stats: solver.work(),
    };
    for (u, x) in torques.iter().zip(&trajectory) {
        rk4_advance(
            &DrivenShaft {
                plant,
                applied_torque: *u,
            },
            &mut reference,
            CALL,
            reference_substeps,
        );
        comparison.max_position_error = comparison
            .max_position_error
            .max((x[0] - reference[0]).abs());
        comparison.max_abs_position = comparison.max_abs_position.max(reference[0].abs());
        comparison.max_abs_velocity = comparison.max_abs_velocity.max(reference[1].abs());
    }
    comparison
}

fn report<I: Integrator<3>>(name: &str, c: &Comparison) {
    let calls = CALLS as f64;
    println!(
        "{}, {name}: max|q - q_ref| = {:.2e} rad (relative {:.2e}), max|q| = {:.3}, max|qdot| = {:.3}; \
         accepted {}, rejected {}, evaluations {} ({:.1} per 4 ms call)",
        I::NAME,
        c.max_position_error,
        c.relative_position_error(),
        c.max_abs_position,
        c.max_abs_velocity,
        c.stats.accepted_steps,
        c.stats.rejected_steps,
        c.stats.evaluations,
        c.stats.evaluations as f64 / calls,
    );
}

fn sine(t: f64) -> f64 {
    0.15 * (2.0 * PI * 0.1 * t).sin()
}

fn sum_of_sines(t: f64) -> f64 {
    0.08 * (2.0 * PI * 0.05 * t).sin()
        + 0.06 * (2.0 * PI * 0.37 * t).sin()
        + 0.03 * (2.0 * PI * 1.3 * t).cos()
}

/// Triangle wave of amplitude 0.2 N.m and period 5 s.
fn triangle(t: f64) -> f64 {
    let phase = (t / 5.0).fract();
    0.2 * if phase < 0.25 {
        4.0 * phase
    } else if phase < 0.75 {
        2.0 - 4.0 * phase
    } else {
        4.0 * phase - 4.0
    }
}

/// A sampled PD + feed-forward tracking the paper's reference (docs/paper-notes.md misprint 1): a
/// stand-in for the closed loop, through stick at the reversals.
fn tracking_controller(t: f64, x: &[f64; 3]) -> f64 {
    let w = 2.0 * PI * 0.05;
    let a = 2.0 * PI * 0.3;
    let envelope = 0.2 * (1.0 - (-a * t).exp());
    let envelope_rate = 0.2 * a * (-a * t).exp();
    let q_d = envelope * (w * t).sin();
    let qdot_d = envelope_rate * (w * t).sin() + envelope * w * (w * t).cos();
    let u = 40.0 * (q_d - x[0]) + 4.0 * (qdot_d - x[1]) + BallScrew::paper().friction.coulomb * (qdot_d / 0.005).tanh();
    u.clamp(-3.0, 3.0)
}

fn paper_profiles<I: Integrator<3>>(plant: &BallScrew, torque_factor: f64, case: &str) {
    type Profile = fn(f64) -> f64;
    let profiles: [(&str, Profile); 3] = [
        ("sine 0.15", sine),
        ("sum of sines", sum_of_sines),
        ("triangle 0.2", triangle),
    ];
    for (name, profile) in profiles {
        let c = compare::<I>(
            plant,
            |t, _| torque_factor * profile(t),
            CALLS,
            REFERENCE_SUBSTEPS,
        );
        report::<I>(&format!("{case}, {name} x{torque_factor}"), &c);
        assert!(c.max_abs_velocity > 0.05, "{name}: the profile must slip");
        assert!(
            c.max_position_error <= 1e-8,
            "{case} {name}: {:.3e}",
            c.max_position_error
        );
    }
}

#[test]
fn paper_case1_open_loop_profiles_within_1e_8_rad() {
    paper_profiles::<Dopri5<3>>(&BallScrew::paper(), 1.0, "case 1");
    paper_profiles::<Dopri5Ros4<3>>(&BallScrew::paper(), 1.0, "case 1");
}

#[test]
fn paper_case2_open_loop_profiles_within_1e_8_rad() {
    let plant = BallScrew {
        friction: BallScrew::paper().friction.doubled(),
        ..BallScrew::paper()
    };
    paper_profiles::<Dopri5<3>>(&plant, 2.0, "case 2");
    paper_profiles::<Dopri5Ros4<3>>(&plant, 2.0, "case 2");
}

#[test]
fn paper_closed_loop_like_tracking_within_1e_8_rad() {
    tracking_with::<Dopri5<3>>();
    tracking_with::<Dopri5Ros4<3>>();
}

fn tracking_with<I: Integrator<3>>() {
    let c = compare::<I>(
        &BallScrew::paper(),
        tracking_controller,
        CALLS,
        REFERENCE_SUBSTEPS,
    );
    report::<I>("case 1, sampled PD tracking the paper reference", &c);
    assert!(c.max_position_error <= 1e-8, "{:.3e}", c.max_position_error);
    // Cheap in smooth conditions: well under a dozen evaluations per call on average.
    assert!(
        (c.stats.evaluations as f64) < 12.0 * CALLS as f64,
        "{:?}",
        c.stats
    );
}

#[test]
fn paper_runaway_at_3_nm_is_finite_and_accurate() {
    // u = u_max held for 20 s: the shaft reaches ~57 rad/s, where |qdot|/g ~ 5.6e4 1/s.
    let old = runaway_with::<Dopri5<3>>();
    let new = runaway_with::<Dopri5Ros4<3>>();
    // DOPRI5 is held at its stability bound (~320 evaluations per call); the switch to the
    // L-stable ROS4 takes about one step per call.
    assert!(old.stats.evaluations > 200 * CALLS as u64, "{:?}", old.stats);
    assert!(new.stats.evaluations <= 30 * CALLS as u64, "{:?}", new.stats);
}

fn runaway_with<I: Integrator<3>>() -> Comparison {
    let c = compare::<I>(&BallScrew::paper(), |_, _| 3.0, CALLS, REFERENCE_SUBSTEPS);
    report::<I>("case 1, runaway u = 3", &c);
    assert!(c.max_abs_velocity > 50.0);
    assert!(
        c.relative_position_error() <= 1e-8,
        "{:.3e}",
        c.relative_position_error()
    );
    c
}

/// The RK4 reference itself: halving its step must change q by far less than the 1e-8 target.
#[test]
fn rk4_reference_is_converged() {
    let plant = BallScrew::paper();
    let run = |substeps: usize| {
        let mut x = [0.0; 3];
        for n in 0..CALLS {
            let u = sine(n as f64 * CALL);
            rk4_advance(
                &DrivenShaft {
                    plant: &plant,
                    applied_torque: u,
                },
                &mut x,
                CALL,
                substeps,
            );
        }
        x[0]
    };
    let difference = (run(REFERENCE_SUBSTEPS / 2) - run(REFERENCE_SUBSTEPS)).abs();
    println!("RK4 reference, sine profile: |q(2 us) - q(1 us)| = {difference:.2e} rad at 20 s");
    assert!(difference < 1e-10, "{difference:e}");
}

/// The stiff Canudas de Wit et al. (1995) set, m = 1 kg, driven by F(t) = 1.7*sin(pi*t): stick
/// around each zero crossing, slip in between. Time is a state, so one reference serves every
/// call size.
struct CanudasMass {
    plant: BallScrew,
}

impl OdeSystem<4> for CanudasMass {
    fn derivative(&self, x: &[f64; 4]) -> [f64; 4] {
        let force = 1.7 * (PI * x[3]).sin();
        let [v, a, zdot] = self.plant.derivative(&[x[0], x[1], x[2]], force);
        [v, a, zdot, 1.0]
    }
}

impl OdeJacobian<4> for CanudasMass {
    fn jacobian(&self, x: &[f64; 4]) -> SMatrix<f64, 4, 4> {
        let force = 1.7 * (PI * x[3]).sin();
        forced_plant_jacobian(&self.plant, x, force, [0.0, 0.0, 0.0, 1.7 * PI * (PI * x[3]).cos()])
    }
}

pub fn canudas_de_wit() -> BallScrew {
    use frictionfmu::plant::lugre::LuGreParams;
    BallScrew {
        inertia: 1.0,
        friction: LuGreParams {
            stiffness: 1e5,
            damping: 1e5f64.sqrt(),
            viscous: 0.4,
            coulomb: 1.0,
            stiction: 1.5,
            stribeck_velocity: 0.001,
            stribeck_exponent: 2.0,
        },
    }
}

#[test]
fn canudas_de_wit_set_is_stable_and_accurate_at_every_call_size() {
    canudas_with::<Dopri5<4>>();
    canudas_with::<Dopri5Ros4<4>>();
}

fn canudas_with<I: Integrator<4>>() {
    let system = CanudasMass {
        plant: canudas_de_wit(),
    };
    let sample = 0.1;
    let samples = 40; // 4 s
    let mut reference = Vec::with_capacity(samples);
    let mut x = [0.0; 4];
    for _ in 0..samples {
        rk4_advance(&system, &mut x, sample, 100_000); // 1 µs
        reference.push(x);
    }
    let max_abs_position = reference.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    let max_abs_velocity = reference.iter().map(|x| x[1].abs()).fold(0.0, f64::max);
    assert!(max_abs_velocity > 0.1, "must slip: {max_abs_velocity}");

    let [q_scale, v_scale, z_scale] = system.plant.state_scale();
    let scale = [q_scale, v_scale, z_scale, 1.0];
    for call in [1e-4, 1e-3, 4e-3, 2e-2, 5e-2] {
        let calls_per_sample = (sample / call).round() as usize;
        let mut solver = I::make(TOLERANCE, scale);
        let mut x = [0.0; 4];
        let mut max_error: f64 = 0.0;
        for reference_x in &reference {
            for _ in 0..calls_per_sample {
                solver.step(&system, &mut x, call).unwrap();
            }
            max_error = max_error.max((x[0] - reference_x[0]).abs());
        }
        let stats = solver.work();
        let relative = max_error / max_abs_position;
        println!(
            "{}: Canudas de Wit set, call {call:e} s: max|q - q_ref|/max|q| = {relative:.2e} \
             (max|q| = {max_abs_position:.3} m, max|v| = {max_abs_velocity:.3} m/s); \
             accepted {}, rejected {}, evaluations {}",
            I::NAME,
            stats.accepted_steps, stats.rejected_steps, stats.evaluations
        );
        assert!(relative < 1e-6, "call {call}: {relative:e}");
    }
}

/// The FMU accepts tolerances up to 1e-3. In the runaway the step is limited by the stability of
/// the stiff z equation, not by accuracy, so even a loose tolerance must stay stable and close.
#[test]
fn paper_runaway_stays_stable_at_loose_tolerances() {
    loose_runaway_with::<Dopri5<3>>();
    loose_runaway_with::<Dopri5Ros4<3>>();
}

fn loose_runaway_with<I: Integrator<3>>() {
    let plant = BallScrew::paper();
    let shaft = DrivenShaft { plant: &plant, applied_torque: 3.0 };
    let mut reference = [0.0; 3];
    for _ in 0..CALLS {
        rk4_advance(&shaft, &mut reference, CALL, 400); // 10 us
    }
    for tolerance in [1e-3, 1e-6] {
        let mut solver = I::make(tolerance, plant.state_scale());
        let mut x = [0.0; 3];
        for _ in 0..CALLS {
            solver.step(&shaft, &mut x, CALL).unwrap();
        }
        let relative = |i: usize| ((x[i] - reference[i]) / reference[i]).abs();
        println!(
            "{}: runaway at tolerance {tolerance:e}: relative errors q {:.1e}, qdot {:.1e}, z {:.1e}; {:?}",
            I::NAME,
            relative(0),
            relative(1),
            relative(2),
            solver.work()
        );
        assert!(relative(0) < 1e-3 * tolerance && relative(1) < 1e-2 * tolerance);
        assert!(relative(2) < 0.1 * tolerance);
    }
}
