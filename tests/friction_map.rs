//! Mode 5, SOB + the friction map learned over the desired velocity (issue 11 item 2), in the
//! closed loop without FMI (plant DOPRI5 at 1e-10, 4 ms, Gauss-Seidel order, ideal sensing):
//! the four targets as thresholds and ratios, and what the map learns.
//!
//! The mismatch the map is meant to represent (src/control/friction_map.rs) is the friction the
//! law's nominal compensation misses,
//! `M = T_f + sigma2*qdot - (sigma1_nom + sigma2_nom)*qdot - T_z_hat`,
//! with the plant's T_f (eq. 5) and sigma2 at the plant's true (qdot, z), and the observer's
//! `T_z_hat = Phi(qdot)*z_hat` that the law applies (eq. 20). With `T_map + U_hat = M` the
//! sliding dynamics are unforced. The model mismatch at the true state,
//! `T_f + sigma2*qdot - (nominal T_f + sigma2_nom*qdot)` (case 2: the nominal friction itself),
//! is checked as well: the two agree once the observer's z_hat is z.

mod common;

use common::case;

use std::time::Instant;

use common::closed_loop::{simulate, Run, NONE};
use frictionfmu::control::{ControllerParams, FrictionController};
use frictionfmu::plant::lugre::LuGreParams;
use frictionfmu::plant::BallScrew;

struct Traces {
    run: Run,
    /// M (N.m), see the module documentation.
    mismatch: Vec<f64>,
    /// The model mismatch at the true state (N.m).
    model_mismatch: Vec<f64>,
    /// theta, the map's scale of the nominal friction, after each sample.
    scale: Vec<f64>,
}

impl Traces {
    fn t_map(&self) -> Vec<f64> {
        self.run.outputs.iter().map(|o| o.t_map).collect()
    }
    /// RMS(T_map - reference)/RMS(reference) over [from, to).
    fn relative_map_error(&self, reference: &[f64], from: f64, to: f64) -> f64 {
        let diff: Vec<f64> = self.t_map().iter().zip(reference).map(|(a, b)| a - b).collect();
        self.run.rms(&diff, from, to) / self.run.rms(reference, from, to)
    }
    fn rms_e(&self, from: f64, to: f64) -> f64 {
        self.run.rms(&self.run.error, from, to)
    }
}

fn run(plant: &BallScrew, params: ControllerParams, duration: f64) -> Traces {
    let mut ctrl = FrictionController::new(params).unwrap();
    let nominal = params.nominal.friction;
    let sigma3 = nominal.damping + nominal.viscous;
    let (mut mismatch, mut model_mismatch, mut scale) = (vec![], vec![], vec![]);
    let run = simulate(plant, params.sample_period, duration, |s| {
        let (v, z) = (s.state[1], s.state[2]);
        let out = ctrl.advance_sample(s.t, s.state[0], v, &NONE).unwrap();
        let friction = plant.friction.friction_torque(v, z) + plant.friction.viscous * v;
        mismatch.push(friction - sigma3 * v - out.t_z_hat);
        model_mismatch.push(friction - nominal.friction_torque(v, z) - nominal.viscous * v);
        scale.push(ctrl.friction_map().scale());
        (out.u, out)
    });
    Traces { run, mismatch, model_mismatch, scale }
}

fn mode(mode: i32) -> ControllerParams {
    ControllerParams { mode, ..ControllerParams::default() }
}

#[test]
fn case_2_below_1e_6_rad_and_the_map_reproduces_the_mismatch() {
    let r = run(&case(2), mode(5), 40.0);
    let (all, late) = (r.rms_e(0.0, 40.0), r.rms_e(20.0, 40.0));
    let against_m = r.relative_map_error(&r.mismatch, 20.0, 40.0);
    let against_model = r.relative_map_error(&r.model_mismatch, 20.0, 40.0);
    let u_hat: Vec<f64> = r.run.outputs.iter().map(|o| o.u_hat).collect();
    println!(
        "case 2 mode 5: RMS e {all:.3e} (0-40 s), {late:.3e} (20-40 s); RMS(T_map - M)/RMS(M) {against_m:.4}, \
         against the model mismatch {against_model:.4}; RMS M {:.3e}, RMS U_hat {:.3e}; theta {:.5}; max du {:.2e}",
        r.run.rms(&r.mismatch, 20.0, 40.0),
        r.run.rms(&u_hat, 20.0, 40.0),
        r.scale.last().unwrap(),
        r.run.max_du(1.0)
    );
    // Target 1: RMS e over the second period <= 1e-6 rad.
    assert!(late <= 1e-6, "RMS e 20-40 s = {late:.3e}");
    // Target 2: the learned map reproduces the mismatch within 10 % RMS over 20-40 s.
    assert!(against_m <= 0.10, "RMS(T_map - M)/RMS(M) = {against_m:.4}");
    assert!(against_model <= 0.10, "against the model mismatch: {against_model:.4}");
    // What it learned is physical: the friction is doubled, so the scale of the nominal
    // friction is 1, and U_hat is left with a small fraction of the compensation.
    let theta = *r.scale.last().unwrap();
    assert!((theta - 1.0).abs() < 0.05, "theta = {theta}");
    assert!(r.run.rms(&u_hat, 20.0, 40.0) < 0.01 * r.run.rms(&r.t_map(), 20.0, 40.0));
    // No table switch steps u any more: the same smoothness as the other modes (4.4e-3 N.m).
    assert!(r.run.max_du(1.0) <= 0.01, "max du {:.3e}", r.run.max_du(1.0));
}

#[test]
fn case_2_stationary_over_200_s() {
    let started = Instant::now();
    let r = run(&case(2), mode(5), 200.0);
    let elapsed = started.elapsed();
    let (reference, last) = (r.rms_e(20.0, 40.0), r.rms_e(180.0, 200.0));
    let ratio = last / reference;
    let periods: Vec<String> = (1..10).map(|k| format!("{:.3e}", r.rms_e(20.0 * k as f64, 20.0 * (k + 1) as f64))).collect();
    println!(
        "case 2 mode 5, 200 s in {elapsed:?}: RMS e per period from 20 s {periods:?}; last / 20-40 s = {ratio:.3}; \
         theta {:.5} at 40 s, {:.5} at 200 s",
        r.scale[9_999],
        r.scale.last().unwrap()
    );
    // Target 3: the last 20 s within 1.5x of the 20-40 s figure, either way (no drift, and no
    // slow learning still going on after the first period).
    assert!(ratio <= 1.5 && ratio >= 1.0 / 1.5, "last 20 s {last:.3e} vs 20-40 s {reference:.3e}");
    assert!((r.scale.last().unwrap() - r.scale[9_999]).abs() < 0.01);
    assert!(r.relative_map_error(&r.mismatch, 180.0, 200.0) <= 0.10);
}

#[test]
fn case_1_no_worse_than_2x_sob_rfnr() {
    let map = run(&case(1), mode(5), 40.0);
    let rfnr = run(&case(1), mode(2), 40.0);
    let (a, b) = (map.rms_e(0.0, 40.0), rfnr.rms_e(0.0, 40.0));
    println!(
        "case 1: SOB+map {a:.3e}, SOB+RFNR {b:.3e} (ratio {:.3}); 20-40 s {:.3e} vs {:.3e}; theta {:.2e}",
        a / b,
        map.rms_e(20.0, 40.0),
        rfnr.rms_e(20.0, 40.0),
        map.scale.last().unwrap()
    );
    // Target 4, over the whole run and over the second period.
    assert!(a <= 2.0 * b, "case 1: {a:.3e} vs SOB+RFNR {b:.3e}");
    assert!(map.rms_e(20.0, 40.0) <= 2.0 * rfnr.rms_e(20.0, 40.0));
    // With the nominal model right there is nothing to scale.
    assert!(map.scale.last().unwrap().abs() < 0.01);
}

#[test]
fn mismatches_that_are_not_a_scale() {
    // The table learns what theta*T_nom cannot: other friction curves than a scaled nominal one.
    // In each the map is no worse than SOB+RFNR over 20-40 s, and it does not drift.
    let d = LuGreParams::paper();
    let plants = [
        ("T_c x1.5", LuGreParams { coulomb: 1.5 * d.coulomb, stiction: 1.5 * d.coulomb + (d.stiction - d.coulomb), ..d }),
        ("qdot_s x2", LuGreParams { stribeck_velocity: 2.0 * d.stribeck_velocity, ..d }),
        ("sigma0 x2", LuGreParams { stiffness: 2.0 * d.stiffness, ..d }),
        ("all x0.5", LuGreParams {
            stiffness: 0.5 * d.stiffness,
            damping: 0.5 * d.damping,
            viscous: 0.5 * d.viscous,
            coulomb: 0.5 * d.coulomb,
            stiction: 0.5 * d.stiction,
            ..d
        }),
    ];
    for (name, friction) in plants {
        let plant = BallScrew { friction, ..BallScrew::paper() };
        let map = run(&plant, mode(5), 100.0);
        let rfnr = run(&plant, mode(2), 40.0);
        let (late, last, paper) = (map.rms_e(20.0, 40.0), map.rms_e(80.0, 100.0), rfnr.rms_e(20.0, 40.0));
        println!("{name}: SOB+map {late:.3e} (20-40 s), {last:.3e} (80-100 s), theta {:.3}; SOB+RFNR {paper:.3e}", map.scale.last().unwrap());
        assert!(late <= paper, "{name}: {late:.3e} vs SOB+RFNR {paper:.3e}");
        assert!(last <= 1.5 * late, "{name}: {last:.3e} after {late:.3e}");
    }
}
