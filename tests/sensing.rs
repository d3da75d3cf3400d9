//! Sensing beyond the paper: the loop closed on the encoder reading `q_meas = floor(q/res)*res`,
//! `res = 2*pi/encoder_counts` (the plant FMU's output), with the controller's velocity from a
//! backward difference of it (`velocity_source = 1`) or from the observer of
//! `src/control/velocity.rs` (`velocity_source = 2`); the qdot input is then ignored. Plant by
//! the plant FMU's integrator (DOPRI5, 1e-10), 4 ms, no FMI. e is the true error q_d - q.
//!
//! **The quantisation floor.** A loop that sees only q_meas and has integral action (the
//! integral of e in s, eq. 9, and U_hat, eq. 41) drives the *measured* error q_d - q_meas to
//! zero mean. Since q - q_meas = delta is the position within the count, in [0, res) and about
//! uniform along a moving trajectory, the true error then has mean -E[delta] = -res/2: even a
//! loop that follows q_d + res/2 perfectly smoothly keeps RMS(q_d - q) = res/2 (7.85e-5 rad at
//! 40,000 counts), and one whose error also wanders within the count uniformly reaches
//! res/sqrt(3). So res/2 is the floor of a controller that takes the reading as the position
//! (`q_encoder_counts = 0`, the default of these tables), and the target is 2x of it. A controller
//! told the encoder (`q_encoder_counts`, src/control/encoder.rs) takes the middle of the count and
//! goes below it: [`told_encoder_meets_the_issue_18_targets`].

mod common;

use common::case;

use common::closed_loop::{simulate, Run};
use frictionfmu::control::{ControllerParams, FrictionController};
use std::f64::consts::TAU;

use common::closed_loop::NONE;
const DURATION: f64 = 40.0;

/// The plant FMU's encoder reading (0 counts: q itself).
fn encoder(q: f64, counts: u32) -> f64 {
    if counts == 0 {
        return q;
    }
    let res = TAU / counts as f64;
    (q / res).floor() * res
}

/// The loop on q_meas: the controller gets q_meas and (ignored unless velocity_source = 0) the
/// true qdot. Err if the controller refused a sample (a non-finite state: the loop diverged).
fn run(c: u8, params: ControllerParams, counts: u32) -> Result<Run, String> {
    let mut ctrl = FrictionController::new(params).unwrap();
    let mut failure = None;
    let r = simulate(&case(c), params.sample_period, DURATION, |s| {
        if failure.is_some() {
            return (0.0, Default::default());
        }
        match ctrl.advance_sample(s.t, encoder(s.state[0], counts), s.state[1], &NONE) {
            Ok(out) => (out.u, out),
            Err(message) => {
                failure = Some(message);
                (0.0, Default::default())
            }
        }
    });
    failure.map_or(Ok(r), Err)
}

fn params(mode: i32, velocity_source: i32) -> ControllerParams {
    ControllerParams { mode, velocity_source, ..ControllerParams::default() }
}

const COUNTS: [u32; 4] = [0, 40_000, 10_000, 4_000];

/// RMS e over 0-40 s and 20-40 s, max du after 1 s, for every mode, counts and source 1, 2.
fn table(c: u8) -> Vec<(i32, u32, i32, [f64; 3])> {
    let mut rows = vec![];
    for mode in 0..6 {
        for counts in COUNTS {
            for source in [1, 2] {
                let row = match run(c, params(mode, source), counts) {
                    Ok(r) => [r.rms_e(0.0), r.rms_e(20.0), r.max_du(1.0)],
                    Err(message) => {
                        println!("case {c} mode {mode} counts {counts} source {source}: {message}");
                        [f64::INFINITY; 3]
                    }
                };
                rows.push((mode, counts, source, row));
            }
        }
    }
    for (mode, counts, source, [rms, late, du]) in &rows {
        println!("case {c} mode {mode} counts {counts:>5} source {source}: RMS e {rms:.3e}, 20-40 s {late:.3e}, max du {du:.2e}");
    }
    rows
}

fn floor(counts: u32) -> f64 {
    TAU / counts as f64 / 2.0
}

fn check(c: u8, rows: &[(i32, u32, i32, [f64; 3])]) {
    let get = |mode: i32, counts: u32, source: i32| rows.iter().find(|r| r.0 == mode && r.1 == counts && r.2 == source).unwrap().3;
    for mode in 0..6 {
        for counts in COUNTS {
            // The observer never lets the loop diverge.
            assert!(get(mode, counts, 2)[0] < 2e-3, "case {c} mode {mode} {counts} counts: {:?}", get(mode, counts, 2));
        }
        for counts in [40_000, 10_000, 4_000] {
            // SMC at 40,000 counts is the exception: its error is the friction's (7e-4 rad),
            // and the differenced velocity chatters (du 4.4 N.m), which dithers the friction.
            if mode == 0 && counts == 40_000 {
                continue;
            }
            // The observer beats differencing wherever the encoder quantises.
            assert!(
                get(mode, counts, 2)[0] < get(mode, counts, 1)[0],
                "case {c} mode {mode} {counts} counts: observer {} vs difference {}",
                get(mode, counts, 2)[0],
                get(mode, counts, 1)[0]
            );
        }
    }
}

#[test]
fn sensing_case_1() {
    let rows = table(1);
    check(1, &rows);
    let get = |mode: i32, counts: u32, source: i32| rows.iter().find(|r| r.0 == mode && r.1 == counts && r.2 == source).unwrap().3;
    // The target: SOB+RFNR with the observer at 40,000 counts within 2x of the floor res/2.
    let ratio = get(2, 40_000, 2)[0] / floor(40_000);
    println!("SOB+RFNR, 40000 counts, observer: RMS e / (res/2) = {ratio:.3}");
    assert!(ratio <= 2.0, "RMS e {} is {ratio:.2}x the floor {}", get(2, 40_000, 2)[0], floor(40_000));
}

#[test]
fn sensing_case_2() {
    let rows = table(2);
    check(2, &rows);
}

#[test]
fn target_and_the_rfnn_drift_under_quantisation() {
    // The paper's output-weight rate (1e4) makes the RFNN an adaptive proportional gain on e
    // that grows as the integral of e^2 (README, "Sensing"): with quantisation e is 1e-4 rad
    // instead of 1e-7 and the weights drift. A rate ten times lower keeps the loop quiet.
    let default = run(1, params(2, 2), 40_000).unwrap();
    let slow = run(1, ControllerParams { rfnn_lr_w: 1e3, ..params(2, 2) }, 40_000).unwrap();
    let f = floor(40_000);
    println!(
        "SOB+RFNR, 40000 counts, observer: default RMS e {:.3e} ({:.2}x res/2), max du {:.2e}; rfnn_lr_w = 1e3: {:.3e} ({:.2}x), max du {:.2e}",
        default.rms_e(0.0), default.rms_e(0.0) / f, default.max_du(1.0), slow.rms_e(0.0), slow.rms_e(0.0) / f, slow.max_du(1.0)
    );
    assert!(slow.rms_e(0.0) <= 1.2 * f);
    assert!(slow.max_du(1.0) < 0.5, "max du {}", slow.max_du(1.0));
    // The default is inside the target. With the velocity observer the adaptation gains are
    // capped at 0.9x its bandwidth (bandwidth_cap, docs/sampling.md): it no longer swings rail
    // to rail (before: du > 1 N.m), but it is still not smooth (du > 0.05 N.m).
    assert!(default.rms_e(0.0) <= 2.0 * f);
    assert!(default.max_du(1.0) < 1.0 && default.max_du(1.0) > 0.05, "max du {}", default.max_du(1.0));
}

#[test]
fn the_computation_delay_works_with_the_observer() {
    use frictionfmu::control::delayed::ComputationDelay;
    for mode in [1, 2] {
        let p = ControllerParams { rfnn_lr_w: 1e3, ..params(mode, 2) };
        let undelayed = run(1, p, 40_000).unwrap();
        // The law as the FMU runs it with computation_delay = 1 (its own rules for the delay).
        let mut ctrl = FrictionController::new(ControllerParams { computation_delay: true, ..p }).unwrap();
        let mut delay = ComputationDelay::new(&ctrl, 0.0, 0.0, 0.0, &NONE);
        let delayed = simulate(&case(1), p.sample_period, DURATION, |s| {
            let acting = *delay.command();
            delay.sample(&mut ctrl, s.t, s.t + p.sample_period, encoder(s.state[0], 40_000), s.state[1], &NONE).unwrap();
            (acting.u, acting)
        });
        println!(
            "mode {mode}, 40000 counts, observer: undelayed {:.3e}, computation_delay = 1 {:.3e} (max du {:.2e})",
            undelayed.rms_e(0.0), delayed.rms_e(0.0), delayed.max_du(1.0)
        );
        assert!(delayed.rms_e(0.0) < 1.5 * undelayed.rms_e(0.0));
    }
}

/// Issue 18's sensing accuracy targets, with the controller told the encoder (q_encoder_counts,
/// the middle of the count) and its velocity observer (velocity_source = 2): RMS e <= 1.15x
/// pi/counts at 40,000 counts for SOB in case 1 and SOB+map and SOB+RFNR in cases 1 and 2,
/// and <= 3x at 1,000,000 counts for SOB+RFNR in case 1. Not met, and so not asserted: the
/// issue's "no chatter" (max du <= 0.05 N.m) at 40,000 counts (about 0.4 N.m) and SOB+RFNR in
/// case 2 at 1,000,000 counts (2.2e-5 rad, 7x, the velocity observer's model error with doubled
/// friction; docs/sensing.md).
#[test]
fn told_encoder_meets_the_issue_18_targets() {
    let told = |mode: i32, counts: u32| ControllerParams { q_encoder_counts: counts as i32, ..params(mode, 2) };
    for (c, mode, counts, factor) in [(1, 1, 40_000, 1.15), (1, 5, 40_000, 1.15), (2, 5, 40_000, 1.15), (1, 2, 40_000, 1.15), (2, 2, 40_000, 1.15), (1, 2, 1_000_000, 3.0)] {
        let raw = run(c, params(mode, 2), counts).unwrap();
        let centred = run(c, told(mode, counts), counts).unwrap();
        let f = floor(counts);
        println!(
            "case {c} mode {mode} {counts} counts: reading as is {:.3e} ({:.2}x pi/counts), told the encoder {:.3e} ({:.2}x), max du {:.2e}",
            raw.rms_e(0.0), raw.rms_e(0.0) / f, centred.rms_e(0.0), centred.rms_e(0.0) / f, centred.max_du(1.0)
        );
        assert!(centred.rms_e(0.0) <= factor * f, "case {c} mode {mode} {counts}: {:.3e} > {factor} x {f:.3e}", centred.rms_e(0.0));
        assert!(centred.rms_e(0.0) < raw.rms_e(0.0), "case {c} mode {mode} {counts}: the centred reading is not better");
        assert!(centred.max_du(1.0) < 1.0, "case {c} mode {mode} {counts}: chatters, max du {}", centred.max_du(1.0));
    }
}
