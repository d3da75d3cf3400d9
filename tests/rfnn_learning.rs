//! The paper's RFNN where it does learn (beyond the paper, README "Beyond the paper").
//!
//! At the defaults the RFNN's inputs are normalised by 1e-3 rad and 1e-2 rad/s while the loop
//! keeps e near 1e-5 rad: every input sits near the middle membership, the centres, widths and
//! recurrent weights (learning rates 1/s) barely move, and the network is an adaptive bias, an
//! integral of e. Here it is given what its learning law needs: case 2 with eta = 0 (no U_hat,
//! so the error stays at SOB's 4.5e-4 rad unless the RFNN removes it), inputs normalised to the
//! errors actually reached (3e-4 rad, 3e-3 rad/s), premise learning rates of 1e4/s and a slow
//! output layer (1e2/s). Then the memberships move by a sizeable fraction of their spacing and the
//! loop improves period after period, while the same run with the premises frozen does not.
//! Plant by the plant FMU's integrator (DOPRI5, 1e-10), 4 ms, ideal sensing, 60 s = 3 periods.

mod common;

use common::case;

use common::closed_loop::{simulate, Run};
use frictionfmu::control::rfnn::Rfnn;
use frictionfmu::control::{ControllerParams, FrictionController};

use common::closed_loop::NONE;
const DURATION: f64 = 60.0;

/// The learning setting of the module documentation.
pub fn learning() -> ControllerParams {
    ControllerParams {
        eta: 0.0,
        rfnn_e_scale: 3e-4,
        rfnn_edot_scale: 3e-3,
        rfnn_lr_w: 1e2,
        rfnn_lr_m: 1e4,
        rfnn_lr_sigma: 1e4,
        rfnn_lr_r: 1e4,
        ..ControllerParams::default()
    }
}

/// The run and the network before and after it.
fn run(params: ControllerParams) -> (Run, Rfnn, Rfnn) {
    let mut ctrl = FrictionController::new(params).unwrap();
    let initial = *ctrl.rfnn();
    let r = simulate(&case(2), params.sample_period, DURATION, |s| {
        let out = ctrl.advance_sample(s.t, s.state[0], s.state[1], &NONE).unwrap();
        (out.u, out)
    });
    (r, initial, *ctrl.rfnn())
}

fn largest_change<'a>(a: impl Iterator<Item = &'a f64>, b: impl Iterator<Item = &'a f64>) -> f64 {
    a.zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn the_rfnn_learns_at_large_errors_and_its_premises_carry_the_gain() {
    let (r, before, after) = run(learning());
    let frozen = run(ControllerParams { rfnn_lr_m: 0.0, rfnn_lr_sigma: 0.0, rfnn_lr_r: 0.0, ..learning() }).0;
    let dm = largest_change(before.centres.iter().flatten(), after.centres.iter().flatten());
    let ds = largest_change(before.widths.iter().flatten(), after.widths.iter().flatten());
    let dr = largest_change(before.recurrent_weights.iter(), after.recurrent_weights.iter());
    let period = |run: &Run, k: f64| run.rms(&run.error, 20.0 * k, 20.0 * (k + 1.0));
    println!("centres {:?} -> {:?}", before.centres, after.centres);
    println!("widths -> {:?}", after.widths);
    println!("recurrent {:?} -> {:?}; output weights {:?}", before.recurrent_weights, after.recurrent_weights, after.output_weights);
    println!(
        "largest change: centre {dm:.3}, width {ds:.3}, recurrent {dr:.3} (normalised units; centres 0.5 apart, widths 0.5)"
    );
    println!(
        "RMS e per period: learning {:.3e} {:.3e} {:.3e}; premises frozen {:.3e} {:.3e} {:.3e}; max du {:.2e}",
        period(&r, 0.0), period(&r, 1.0), period(&r, 2.0),
        period(&frozen, 0.0), period(&frozen, 1.0), period(&frozen, 2.0), r.max_du(1.0)
    );
    // The premises move by a sizeable fraction of the spacing of the memberships.
    assert!(dm > 0.2 && ds > 0.1 && dr > 0.1, "dm {dm}, ds {ds}, dr {dr}");
    // The loop improves over the run: the last period several times better than the first...
    assert!(period(&r, 2.0) < period(&r, 0.0) / 3.0);
    // ... because of the premise learning: frozen premises stay near SOB's error.
    assert!(period(&r, 2.0) < period(&frozen, 2.0) / 3.0);
    // Without chattering.
    assert!(r.max_du(1.0) < 0.05);
}
