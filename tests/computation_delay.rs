//! The controller with a one-sample computation delay (computation_delay = 1), in a closed loop
//! with the plant integrated by the plant FMU's own integrator (DOPRI5, tolerance 1e-10), no FMI:
//! the targets of the delay against the undelayed loop, the delayed loop without prediction and
//! the delayed loop with the model-based prediction (both chatter).

mod common;

use common::case;

use common::closed_loop::{simulate as run_loop, Run};
use frictionfmu::control::delayed::ComputationDelay;
use frictionfmu::control::prediction::ShaftPredictor;
use frictionfmu::control::{ControllerParams, FrictionController};
use frictionfmu::plant::BallScrew;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Loop {
    /// u_k from the measurement of t_k (a Gauss-Seidel master, computation_delay = 0).
    Undelayed,
    /// u_k from the measurement of t_k-1, evaluated as if it were current (a Jacobi master with
    /// computation_delay = 0).
    DelayedUncompensated,
    /// computation_delay = 1.
    Predicted,
}

use common::closed_loop::NONE;

fn simulate(plant: &BallScrew, params: ControllerParams, duration: f64, kind: Loop) -> Run {
    let h = params.sample_period;
    // The predicted loop is the law as the FMU runs it with computation_delay = 1.
    let mut ctrl = FrictionController::new(ControllerParams { computation_delay: kind == Loop::Predicted, ..params }).unwrap();
    let mut delay = ComputationDelay::new(&ctrl, 0.0, 0.0, 0.0, &NONE);
    run_loop(plant, h, duration, |s| {
        let out = match kind {
            Loop::Undelayed => ctrl.advance_sample(s.t, s.state[0], s.state[1], &NONE).unwrap(),
            Loop::DelayedUncompensated => ctrl.advance_sample(s.t, s.previous[0], s.previous[1], &NONE).unwrap(),
            Loop::Predicted => {
                let acting = *delay.command();
                delay.sample(&mut ctrl, s.t, s.t + h, s.state[0], s.state[1], &NONE).unwrap();
                acting
            }
        };
        (out.u, out)
    })
}

/// The delayed loop whose predictor uses the model's estimate `T_z_hat + T_d_hat + U_hat` as
/// the disturbance (a predictor with no memory of measured disturbances).
fn simulate_model_predicted(plant: &BallScrew, params: ControllerParams, duration: f64) -> Run {
    let h = params.sample_period;
    let mut ctrl = FrictionController::new(params).unwrap();
    let mut acting = ctrl.control(0.0, 0.0, 0.0, &NONE);
    run_loop(plant, h, duration, |s| {
        let [q, v, _] = s.state;
        let measured = ctrl.evaluate(s.t, q, v, &NONE);
        let at_measurement = ctrl.commit(s.t, &measured, acting.u, acting.u_unsaturated).unwrap();
        let model = at_measurement.t_z_hat + at_measurement.t_d_hat + at_measurement.u_hat;
        let predicted = ShaftPredictor::new(&params.nominal, h).predict(q, v, acting.u, model);
        let applied = acting;
        acting = ctrl.control(s.t + h, predicted.position, predicted.velocity, &NONE);
        (applied.u, applied)
    })
}

fn params(mode: i32) -> ControllerParams {
    ControllerParams { mode, ..ControllerParams::default() }
}

#[test]
fn delay_targets_hold_in_both_cases() {
    let duration = 40.0;
    let smc = simulate(&case(1), params(0), duration, Loop::Predicted);
    let mut table = vec![];
    for c in [1, 2] {
        for mode in [0, 1, 2] {
            let run = simulate(&case(c), params(mode), duration, Loop::Predicted);
            let undelayed = simulate(&case(c), params(mode), duration, Loop::Undelayed);
            table.push((c, mode, run.rms_e(0.0), undelayed.rms_e(0.0), run.max_du(1.0)));
            // No chattering in any mode: at most 0.05 N.m per sample after 1 s.
            assert!(run.max_du(1.0) <= 0.05, "case {c} mode {mode}: max du = {}", run.max_du(1.0));
        }
    }
    for row in &table {
        println!("case {} mode {}: RMS e delayed {:.3e}, undelayed {:.3e}, max du {:.2e}", row.0, row.1, row.2, row.3, row.4);
    }
    let rms = |c: u8, mode: i32| table.iter().find(|r| r.0 == c && r.1 == mode).unwrap().2;
    // Case 1: SOB and SOB+RFNR <= 2e-5 rad and >= 35x better than SMC.
    for mode in [1, 2] {
        assert!(rms(1, mode) <= 2e-5, "case 1 mode {mode}: {}", rms(1, mode));
        assert!(smc.rms_e(0.0) / rms(1, mode) >= 35.0, "case 1 mode {mode}: ratio {}", smc.rms_e(0.0) / rms(1, mode));
    }
    // Case 2: SOB+RFNR <= 2e-5 rad and >= 10x better than SOB.
    assert!(rms(2, 2) <= 2e-5, "case 2 SOB+RFNR: {}", rms(2, 2));
    assert!(rms(2, 1) / rms(2, 2) >= 10.0, "case 2 SOB/SOB+RFNR = {}", rms(2, 1) / rms(2, 2));
    // The prediction brings back the undelayed figures (within 3x: they are sampling residue).
    for row in &table {
        assert!(row.2 <= 3.0 * row.3 + 1e-7, "case {} mode {}: {} vs undelayed {}", row.0, row.1, row.2, row.3);
    }
}

#[test]
fn without_prediction_or_with_the_model_prediction_the_observer_modes_chatter() {
    // Uncompensated (a Jacobi master with computation_delay = 0): both observer modes chatter.
    for mode in [1, 2] {
        let run = simulate(&case(1), params(mode), 10.0, Loop::DelayedUncompensated);
        println!("mode {mode}: uncompensated max du {:.2} N.m", run.max_du(1.0));
        assert!(run.max_du(1.0) > 1.0, "mode {mode}: {}", run.max_du(1.0));
    }
    // Predicting with the model's friction estimate instead of the measured disturbance: SOB
    // survives case 1 at beta = 60 (6.6e-7 rad, narrower beta window), but SOB+RFNR chatters in
    // case 1 and both do in case 2; the measured disturbance keeps every one smooth.
    for (c, mode, chatters) in [(1, 1, false), (1, 2, true), (2, 1, true), (2, 2, true)] {
        let model = simulate_model_predicted(&case(c), params(mode), 40.0);
        let measured = simulate(&case(c), params(mode), 40.0, Loop::Predicted);
        println!(
            "case {c} mode {mode}: model-predicted RMS e {:.2e}, max du {:.2e}; measured-d RMS e {:.2e}, max du {:.2e}",
            model.rms_e(0.0),
            model.max_du(1.0),
            measured.rms_e(0.0),
            measured.max_du(1.0)
        );
        assert_eq!(model.max_du(1.0) > 0.5, chatters, "case {c} mode {mode}: {}", model.max_du(1.0));
        assert!(measured.max_du(1.0) < 0.05);
    }
}

/// The widest interval of beta values (from `betas`) with no chattering, at `sample_period`.
fn beta_window(mode: i32, sample_period: f64, kind: Loop, betas: &[f64]) -> Option<(f64, f64)> {
    let smooth: Vec<bool> = betas
        .iter()
        .map(|&beta| {
            let p = ControllerParams { mode, beta, sample_period, ..ControllerParams::default() };
            simulate(&case(1), p, 20.0, kind).max_du(1.0) < 0.05
        })
        .collect();
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for (i, &ok) in smooth.iter().chain(std::iter::once(&false)).enumerate() {
        match (ok, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| i - s > b - a + 1) {
                    best = Some((s, i - 1));
                }
                start = None;
            }
            _ => {}
        }
    }
    best.map(|(a, b)| (betas[a], betas[b]))
}

#[test]
fn beta_window_at_the_declared_sample_period_is_that_of_the_undelayed_loop() {
    // The declared sample period (the paper's 4 ms).
    let h = ControllerParams::default().sample_period;
    let betas = [20.0, 25.0, 30.0, 35.0, 60.0, 120.0, 130.0];
    for mode in [1, 2] {
        let delayed = beta_window(mode, h, Loop::Predicted, &betas);
        let undelayed = beta_window(mode, h, Loop::Undelayed, &betas);
        println!("mode {mode}, {} ms: delayed {delayed:?}, undelayed {undelayed:?}", h * 1e3);
        let (low, high) = delayed.expect("a window");
        assert!(low <= 35.0 && high >= 120.0, "mode {mode}: {delayed:?}");
    }
}

/// Prints the beta window with and without the delay at 2, 4 and 8 ms (README figures):
/// `cargo test --release --test computation_delay -- --ignored --nocapture`.
#[test]
#[ignore]
fn beta_windows() {
    let betas: Vec<f64> = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 200.0, 250.0]
        .to_vec();
    for sample_period in [0.002, 0.004, 0.008] {
        for mode in [1, 2] {
            println!(
                "{} ms, mode {mode}: undelayed {:?}, delayed {:?}",
                sample_period * 1e3,
                beta_window(mode, sample_period, Loop::Undelayed, &betas),
                beta_window(mode, sample_period, Loop::Predicted, &betas)
            );
        }
    }
}

#[test]
fn a_first_interval_without_the_command_does_not_upset_the_delayed_loop() {
    // An SSP engine (fmpy's) feeds the plant u = 0 on [t_0, t_1) instead of the first command.
    let params = ControllerParams::default();
    let h = params.sample_period;
    let mut ctrl = FrictionController::new(params).unwrap();
    let mut delay = ComputationDelay::new(&ctrl, 0.0, 0.0, 0.0, &NONE);
    let run = run_loop(&case(1), h, 20.0, |s| {
        let acting = *delay.command();
        delay.sample(&mut ctrl, s.t, s.t + h, s.state[0], s.state[1], &NONE).unwrap();
        (if s.t == 0.0 { 0.0 } else { acting.u }, acting)
    });
    println!("first interval at u = 0: RMS e {:.3e}, max du after 1 s {:.2e}, u {:?}", run.rms_e(0.0), run.max_du(1.0), &run.torque[..8]);
    assert!(run.max_du(1.0) < 0.05);
}
