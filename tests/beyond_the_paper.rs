//! Modes 3-5 (beyond the paper) in the closed loop without FMI: the baselines SMC + DOB and
//! PID + feedforward, and SOB + the friction map learned over the desired velocity.

mod common;

use common::case;

use common::closed_loop::{simulate, Run};
use frictionfmu::control::{ControllerParams, FrictionController};
use frictionfmu::plant::BallScrew;

use common::closed_loop::NONE;

fn run(plant: &BallScrew, params: ControllerParams, duration: f64) -> Run {
    let mut ctrl = FrictionController::new(params).unwrap();
    simulate(plant, params.sample_period, duration, |s| {
        let out = ctrl.advance_sample(s.t, s.state[0], s.state[1], &NONE).unwrap();
        (out.u, out)
    })
}

fn mode(mode: i32) -> ControllerParams {
    ControllerParams { mode, ..ControllerParams::default() }
}

/// RMS e over the whole run and over 20-40 s, RMS u, max du after 1 s, per case and mode.
fn table() -> Vec<(u8, i32, [f64; 4])> {
    let mut rows = vec![];
    for c in [1, 2] {
        for m in 0..6 {
            let r = run(&case(c), mode(m), 40.0);
            rows.push((c, m, [r.rms_e(0.0), r.rms_e(20.0), r.rms_u(0.0), r.max_du(1.0)]));
        }
    }
    rows
}

#[test]
fn baselines_and_the_learned_map_against_the_paper_modes() {
    let rows = table();
    for (c, m, [rms, late, rms_u, du]) in &rows {
        println!("case {c} mode {m}: RMS e {rms:.3e}, 20-40 s {late:.3e}, RMS u {rms_u:.3}, max du {du:.2e}");
    }
    let get = |c: u8, m: i32| rows.iter().find(|r| r.0 == c && r.1 == m).unwrap().2;
    for c in [1, 2] {
        // The same control effort: RMS u within 2 % of SMC's in every mode.
        for m in 1..6 {
            assert!((get(c, m)[2] / get(c, 0)[2] - 1.0).abs() < 0.02, "case {c} mode {m}: RMS u {}", get(c, m)[2]);
        }
        // The baselines and the map never chatter (the map's tables switch at qdot_d = 0, where
        // both are near 0; tests/friction_map.rs).
        for m in [3, 4, 5] {
            assert!(get(c, m)[3] <= 0.05, "case {c} mode {m}: max du {}", get(c, m)[3]);
        }
        // Both baselines are far better than plain SMC, with no friction model.
        for m in [3, 4] {
            assert!(get(c, 0)[0] / get(c, m)[0] > 50.0, "case {c} mode {m}: {}", get(c, m)[0]);
        }
    }
    // Honest findings (README, "Beyond the paper"): the PID with feedforward, tuned for the same
    // derivative gain, beats SOB+RFNR in case 2, and the DOB is close to it.
    assert!(get(2, 4)[1] < 0.5 * get(2, 2)[1], "PID {} vs SOB+RFNR {}", get(2, 4)[1], get(2, 2)[1]);
    assert!(get(2, 3)[1] < 2.0 * get(2, 2)[1]);
    // The learned map: case 1 within 2x of SOB+RFNR; case 2 over 20-40 s more than 3x better
    // (tests/friction_map.rs has the targets of issue 11).
    assert!(get(1, 5)[0] <= 2.0 * get(1, 2)[0], "case 1: {} vs {}", get(1, 5)[0], get(1, 2)[0]);
    assert!(get(2, 5)[1] < get(2, 2)[1] / 3.0, "case 2: {} vs {}", get(2, 5)[1], get(2, 2)[1]);
}

#[test]
fn the_map_takes_over_from_u_hat() {
    // Over the second period the map carries most of the compensation U_hat carried alone.
    let r = run(&case(2), mode(5), 40.0);
    let u_hat: Vec<f64> = r.outputs.iter().map(|o| o.u_hat).collect();
    let map: Vec<f64> = r.outputs.iter().map(|o| o.t_map).collect();
    let (rms_u_hat, rms_map) = (r.rms(&u_hat, 20.0, 40.0), r.rms(&map, 20.0, 40.0));
    println!("RMS U_hat {rms_u_hat:.3e}, RMS map {rms_map:.3e}");
    assert!(rms_map > 10.0 * rms_u_hat);
    // The map is not a constant: it follows the friction curve (case 2 adds the nominal one).
    assert!(rms_map > 0.05);
}
