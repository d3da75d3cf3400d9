//! Tests of the controller as a whole: validation, the SMC law on the exact nominal model,
//! saturation and anti-windup, allocation-freedom, cost, and the paper's closed-loop claims
//! (docs/paper-notes.md "Defaults that work") with the plant of `crate::plant` integrated by RK4.

use super::controller::{ControlOutput, ControllerParams, FrictionController};
use super::laws::{nominal_torque, SlidingModeGains};
use super::reference::{paper_reference, ReferenceSample};
use super::sliding_surface::tracking_error;
use crate::plant::lugre::LuGreParams;
use crate::plant::BallScrew;

// ---------------------------------------------------------------------------------------------
// Allocation counter (this thread only), to check that a sample does not allocate.
mod alloc_counter {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static COUNT: Cell<u64> = const { Cell::new(0) };
    }
    pub struct Counting;
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }
    #[global_allocator]
    static GLOBAL: Counting = Counting;
    pub fn allocations() -> u64 {
        COUNT.with(|c| c.get())
    }
}

// ---------------------------------------------------------------------------------------------
// Plant simulation: RK4 on [q, qdot, z] with u held over each controller sample.

/// One RK4 step of length `h` for the plant under the constant torque `u`.
fn rk4(plant: &BallScrew, x: [f64; 3], u: f64, h: f64) -> [f64; 3] {
    let add = |a: &[f64; 3], b: &[f64; 3], c: f64| [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]];
    let k1 = plant.derivative(&x, u);
    let k2 = plant.derivative(&add(&x, &k1, h / 2.0), u);
    let k3 = plant.derivative(&add(&x, &k2, h / 2.0), u);
    let k4 = plant.derivative(&add(&x, &k3, h), u);
    core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Advances the plant over `duration` in RK4 steps of at most `max_step`, cut further so that
/// the bristle rate |v|/g stays below 0.5/h (the z equation gets stiff if the shaft runs away).
fn integrate_plant(plant: &BallScrew, mut x: [f64; 3], u: f64, duration: f64, max_step: f64) -> [f64; 3] {
    let mut remaining = duration;
    while remaining > 1e-15 {
        let stiff = plant.friction.f(x[1]).max(1e-12);
        let h = max_step.min(0.5 / stiff).min(remaining);
        x = rk4(plant, x, u, h);
        remaining -= h;
    }
    x
}

struct Run {
    time: Vec<f64>,
    outputs: Vec<ControlOutput>,
    z: Vec<f64>,
}

impl Run {
    fn rms_e(&self, from: f64, to: f64) -> f64 {
        let sel: Vec<f64> = self.select(from, to).map(|o| o.e * o.e).collect();
        (sel.iter().sum::<f64>() / sel.len() as f64).sqrt()
    }
    fn peak_e(&self, from: f64, to: f64) -> f64 {
        self.select(from, to).map(|o| o.e.abs()).fold(0.0, f64::max)
    }
    /// Largest |u_k - u_{k-1}| for t_k >= from.
    fn max_du(&self, from: f64) -> f64 {
        (1..self.outputs.len())
            .filter(|&k| self.time[k] >= from)
            .map(|k| (self.outputs[k].u - self.outputs[k - 1].u).abs())
            .fold(0.0, f64::max)
    }
    fn rms_u(&self, from: f64, to: f64) -> f64 {
        let sel: Vec<f64> = self.select(from, to).map(|o| o.u * o.u).collect();
        (sel.iter().sum::<f64>() / sel.len() as f64).sqrt()
    }
    fn max_z_error(&self, from: f64) -> f64 {
        (0..self.outputs.len())
            .filter(|&k| self.time[k] >= from)
            .map(|k| (self.z[k] - self.outputs[k].z_hat).abs())
            .fold(0.0, f64::max)
    }
    fn select(&self, from: f64, to: f64) -> impl Iterator<Item = &ControlOutput> + '_ {
        self.time
            .iter()
            .zip(&self.outputs)
            .filter(move |(t, _)| **t >= from && **t < to)
            .map(|(_, o)| o)
    }
}

/// Closed loop: controller sampled every `sample_period`, plant by RK4 at 0.1 ms substeps.
fn simulate(plant: &BallScrew, params: ControllerParams, duration: f64) -> Run {
    let mut ctrl = FrictionController::new(params).unwrap();
    let h = params.sample_period;
    let samples = (duration / h).round() as usize;
    let mut x = [0.0; 3];
    let mut run = Run { time: Vec::with_capacity(samples), outputs: Vec::with_capacity(samples), z: Vec::new() };
    for k in 0..samples {
        let t = k as f64 * h;
        let out = ctrl.advance_sample(t, x[0], x[1], &ReferenceSample::default()).unwrap();
        run.time.push(t);
        run.outputs.push(out);
        run.z.push(x[2]);
        x = integrate_plant(plant, x, out.u, h, 1e-4);
    }
    run
}

fn with_mode(mode: i32) -> ControllerParams {
    ControllerParams { mode, ..ControllerParams::default() }
}

// ---------------------------------------------------------------------------------------------

#[test]
fn defaults_are_the_interface_defaults() {
    let p = ControllerParams::default();
    assert_eq!((p.mode, p.reference, p.rfnn_seed), (2, 1, 0));
    assert_eq!(p.sample_period, 0.004);
    assert_eq!(p.nominal, BallScrew::paper());
    assert_eq!((p.c1, p.c2, p.beta, p.k1, p.eta, p.u_max), (2.0, 1.0, 60.0, 0.0, 2000.0, 3.0));
    assert_eq!((p.rfnn_e_scale, p.rfnn_edot_scale), (1e-3, 1e-2));
    assert_eq!((p.rfnn_lr_w, p.rfnn_lr_m, p.rfnn_lr_sigma, p.rfnn_lr_r), (1e4, 1.0, 1.0, 1.0));
    assert!(FrictionController::new(p).is_ok());
}

#[test]
fn validation_names_the_parameter() {
    let d = ControllerParams::default();
    let err = |p: ControllerParams| FrictionController::new(p).expect_err("should be rejected");
    assert_eq!(err(ControllerParams { beta: -1.0, ..d }), "beta = -1 must be > 0");
    assert_eq!(err(ControllerParams { c1: 0.0, ..d }), "c1 = 0 must be > 0");
    assert_eq!(err(ControllerParams { c2: -1.0, ..d }), "c2 = -1 must be >= 0");
    assert_eq!(err(ControllerParams { k1: -0.5, ..d }), "k1 = -0.5 must be >= 0");
    assert_eq!(err(ControllerParams { eta: -2.0, ..d }), "eta = -2 must be >= 0");
    assert_eq!(err(ControllerParams { u_max: 0.0, ..d }), "u_max = 0 must be > 0");
    assert_eq!(err(ControllerParams { sample_period: 0.0, ..d }), "sample_period = 0 must be > 0");
    assert_eq!(err(ControllerParams { rfnn_e_scale: 0.0, ..d }), "rfnn_e_scale = 0 must be > 0");
    assert_eq!(err(ControllerParams { rfnn_edot_scale: -1.0, ..d }), "rfnn_edot_scale = -1 must be > 0");
    assert_eq!(err(ControllerParams { rfnn_lr_w: -1.0, ..d }), "rfnn_lr_w = -1 must be >= 0");
    assert_eq!(err(ControllerParams { rfnn_lr_m: -1.0, ..d }), "rfnn_lr_m = -1 must be >= 0");
    assert_eq!(err(ControllerParams { rfnn_lr_sigma: -1.0, ..d }), "rfnn_lr_sigma = -1 must be >= 0");
    assert_eq!(err(ControllerParams { rfnn_lr_r: -1.0, ..d }), "rfnn_lr_r = -1 must be >= 0");
    assert_eq!(err(ControllerParams { beta: f64::NAN, ..d }), "beta = NaN is not finite");
    assert_eq!(err(ControllerParams { rfnn_lr_r: f64::INFINITY, ..d }), "rfnn_lr_r = inf is not finite");
    assert!(err(ControllerParams { mode: 6, ..d }).starts_with("mode = 6 must be"));
    assert_eq!(err(ControllerParams { dob_bandwidth: 0.0, ..d }), "dob_bandwidth = 0 must be > 0");
    let pid = ControllerParams::default().pid;
    assert_eq!(err(ControllerParams { pid: crate::control::pid::PidGains { ki: -1.0, ..pid }, ..d }), "pid_ki = -1 must be >= 0");
    let map = ControllerParams::default().map;
    assert_eq!(
        err(ControllerParams { map: crate::control::friction_map::FrictionMapConfig { velocity_range: -1.0, ..map }, ..d }),
        "map_velocity_range = -1 must be > 0"
    );
    assert_eq!(
        err(ControllerParams { map: crate::control::friction_map::FrictionMapConfig { rate: f64::NAN, ..map }, ..d }),
        "map_rate = NaN is not finite"
    );
    assert!(err(ControllerParams { reference: -1, ..d }).starts_with("reference = -1 must be"));
    let nominal = |j: f64, f: LuGreParams| BallScrew { inertia: j, friction: f };
    let lg = LuGreParams::paper();
    assert_eq!(err(ControllerParams { nominal: nominal(0.0, lg), ..d }), "J = 0 must be > 0");
    assert_eq!(
        err(ControllerParams { nominal: nominal(0.246, LuGreParams { stiffness: -1.0, ..lg }), ..d }),
        "sigma0 = -1 must be > 0"
    );
    assert!(err(ControllerParams { nominal: nominal(0.246, LuGreParams { damping: 0.0, ..lg }), ..d })
        .starts_with("sigma1 = 0 must be > 0"));
    assert_eq!(
        err(ControllerParams { nominal: nominal(0.246, LuGreParams { stiction: 0.05, ..lg }), ..d }),
        "T_s = 0.05 must be >= T_c = 0.088"
    );
    assert_eq!(
        err(ControllerParams { nominal: nominal(0.246, LuGreParams { stribeck_velocity: f64::NAN, ..lg }), ..d }),
        "qdot_s = NaN is not finite"
    );
    // Edge values that are allowed.
    assert!(FrictionController::new(ControllerParams { c2: 0.0, k1: 0.0, eta: 0.0, rfnn_lr_w: 0.0, ..d }).is_ok());
}

#[test]
fn control_does_not_change_state_and_advance_returns_the_same_output() {
    let mut ctrl = FrictionController::new(ControllerParams::default()).unwrap();
    let ext = ReferenceSample::default();
    let mut x = [0.0; 3];
    for k in 0..500 {
        let t = k as f64 * 0.004;
        let a = ctrl.control(t, x[0], x[1], &ext);
        let b = ctrl.control(t, x[0], x[1], &ext);
        assert_eq!(a, b);
        let c = ctrl.advance_sample(t, x[0], x[1], &ext).unwrap();
        assert_eq!(a, c, "advance_sample must return the output at the sample instant");
        x = integrate_plant(&BallScrew::paper(), x, c.u, 0.004, 1e-4);
    }
    // Direct feedthrough: u reacts to q at the same instant.
    let u0 = ctrl.control(2.0, x[0], x[1], &ext).u;
    let u1 = ctrl.control(2.0, x[0] + 1e-4, x[1], &ext).u;
    assert!(u1 < u0);
}

#[test]
fn non_finite_state_is_reported_and_state_kept() {
    let mut ctrl = FrictionController::new(ControllerParams::default()).unwrap();
    let before = format!("{:?}", ctrl);
    let err = ctrl.advance_sample(0.0, f64::NAN, 0.0, &ReferenceSample::default()).unwrap_err();
    // A NaN measurement makes the law itself NaN: the error names the law, not a state.
    assert!(err.contains("control law gave u = NaN"), "{err}");
    assert_eq!(format!("{:?}", ctrl), before);
    let err = ctrl.advance_sample(0.0, 0.0, f64::INFINITY, &ReferenceSample::default()).unwrap_err();
    assert!(err.contains("not finite") || err.contains("gave u = NaN"), "{err}");
    // Finite but huge measurements keep the law finite (saturated) and overflow a state.
    let err = ctrl.advance_sample(0.0, 1e300, 1e300, &ReferenceSample::default()).unwrap_err();
    assert!(err.contains("became non-finite"), "{err}");
    assert_eq!(format!("{:?}", ctrl), before);
}

/// A sample that overflows a state leaves the controller as it was in every mode and with
/// every velocity source, once the estimators have moved (the map and the velocity source
/// advance in place and are put back).
#[test]
fn a_failed_sample_leaves_every_mode_as_it_was() {
    let ext = ReferenceSample::default();
    for velocity_source in 0..=2 {
        for mode in 0..=5 {
            let params = ControllerParams { mode, velocity_source, ..Default::default() };
            let mut ctrl = FrictionController::new(params).unwrap();
            for k in 0..50 {
                ctrl.advance_sample(k as f64 * 0.004, 1e-4 * k as f64, 1e-3, &ext).unwrap();
            }
            // Phi*s grows as qdot^2 and overflows the observer's w, at the first sample of a
            // jump of q (the velocity observer's estimate lags it by one).
            let err = (50..53)
                .find_map(|k| {
                    let before = format!("{ctrl:?}");
                    let err = ctrl.advance_sample(k as f64 * 0.004, 1e151, 1e200, &ext).err()?;
                    assert_eq!(format!("{ctrl:?}"), before, "mode {mode}, velocity_source {velocity_source}");
                    Some(err)
                })
                .expect("a state overflows");
            assert!(err.contains("became non-finite"), "mode {mode}, velocity_source {velocity_source}: {err}");
        }
    }
}

/// Eq. 13: with the exact nominal model and the true friction torque fed to eq. 11, the loop
/// obeys `J*sdot = -beta*s`, so `s(t) = s(0)*exp(-beta*t/J)`. Continuous time (law inside RK4).
#[test]
fn smc_on_the_exact_nominal_model_drives_s_to_zero() {
    let plant = BallScrew::paper();
    let gains = SlidingModeGains { c1: 2.0, c2: 1.0, beta: 60.0 };
    let nf = plant.friction;
    // State [q, qdot, z, integral of e]; initial error 0.01 rad.
    let law_and_rate = |t: f64, x: &[f64; 4]| -> ([f64; 4], f64) {
        let r = paper_reference(t);
        let err = tracking_error(&r, x[0], x[1]);
        let s = err.velocity + gains.c1 * err.position + gains.c2 * x[3];
        // Eq. 11 with the true T_z = Phi(qdot)*z.
        let u = nominal_torque(&plant, &gains, &r, &err, x[1], s) + nf.phi(x[1]) * x[2];
        let d = plant.derivative(&[x[0], x[1], x[2]], u);
        ([d[0], d[1], d[2], err.position], s)
    };
    let h = 1e-5;
    let mut x = [0.01, 0.0, 0.0, 0.0];
    let s0 = law_and_rate(0.0, &x).1;
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    while t < 2.0 {
        let add = |a: &[f64; 4], b: &[f64; 4], c: f64| -> [f64; 4] { core::array::from_fn(|i| a[i] + c * b[i]) };
        let k1 = law_and_rate(t, &x).0;
        let k2 = law_and_rate(t + h / 2.0, &add(&x, &k1, h / 2.0)).0;
        let k3 = law_and_rate(t + h / 2.0, &add(&x, &k2, h / 2.0)).0;
        let k4 = law_and_rate(t + h, &add(&x, &k3, h)).0;
        x = core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        t += h;
        let s = law_and_rate(t, &x).1;
        worst = worst.max((s - s0 * (-gains.beta * t / plant.inertia).exp()).abs());
    }
    let s_end = law_and_rate(t, &x).1;
    assert!(s0.abs() > 0.01);
    assert!(s_end.abs() < 1e-9 * s0.abs(), "s(2) = {s_end}");
    assert!(worst < 1e-8 * s0.abs(), "s deviates from s0*exp(-beta t/J) by {worst}");
}

/// The sampled SMC of the controller on a frictionless nominal plant `J*qddot + sigma3*qdot = u`
/// (the friction term of eq. 11 is then exactly zero, which mode 0 omits): s -> 0.
#[test]
fn sampled_smc_on_the_frictionless_nominal_plant_drives_s_to_zero() {
    let params = ControllerParams { mode: 0, ..ControllerParams::default() };
    let mut ctrl = FrictionController::new(params).unwrap();
    let sigma3 = params.nominal.friction.damping + params.nominal.friction.viscous;
    let j = params.nominal.inertia;
    let (mut q, mut v) = (0.01, 0.0);
    let mut s_late: f64 = 0.0;
    let mut s_first = 0.0;
    for k in 0..5000 {
        let t = k as f64 * 0.004;
        let out = ctrl.advance_sample(t, q, v, &ReferenceSample::default()).unwrap();
        if k == 0 {
            s_first = out.s;
        }
        if t > 1.0 {
            s_late = s_late.max(out.s.abs());
        }
        // Exact solution of the linear plant over the sample with u held.
        let a = sigma3 / j;
        let v_inf = out.u / sigma3;
        let decay = (-a * 0.004).exp();
        q += v_inf * 0.004 + (v - v_inf) * (1.0 - decay) / a;
        v = v_inf + (v - v_inf) * decay;
    }
    assert!(s_first.abs() > 1e-2);
    // Residue of sampling the reference acceleration (qddot_d changes by ~1e-4 rad/s^2 per sample).
    assert!(s_late < 1e-5, "max |s| after 1 s = {s_late}");
}

#[test]
fn saturation_and_anti_windup_in_the_controller() {
  for mode in 0..3 {
    // External reference at 1 rad, shaft at rest at 0: the law is far beyond u_max.
    let params = ControllerParams { reference: 0, mode, ..ControllerParams::default() };
    let mut ctrl = FrictionController::new(params).unwrap();
    let target = ReferenceSample { position: 1.0, velocity: 0.0, acceleration: 0.0 };
    let mut x = [0.0; 3];
    let mut saturated_samples = 0;
    let mut overshoot: f64 = 0.0;
    for k in 0..5000 {
        let t = k as f64 * 0.004;
        let before = (ctrl.error_integral(), ctrl.control(t, x[0], x[1], &target));
        let out = ctrl.advance_sample(t, x[0], x[1], &target).unwrap();
        assert!(out.u.abs() <= params.u_max);
        if out.u_unsaturated.abs() > params.u_max {
            assert_eq!(out.u, params.u_max * out.u_unsaturated.signum());
            saturated_samples += 1;
            if out.e * out.u_unsaturated > 0.0 {
                assert_eq!(ctrl.error_integral(), before.0, "integral moved while saturated at t = {t}");
            }
            if out.s * out.u_unsaturated > 0.0 {
                assert_eq!(ctrl.control(t, x[0], x[1], &target).u_hat, before.1.u_hat);
            }
        }
        overshoot = overshoot.max(x[0] - 1.0);
        x = integrate_plant(&BallScrew::paper(), x, out.u, 0.004, 1e-4);
    }
    println!("step of 1 rad, mode {mode}: {saturated_samples} saturated samples, overshoot {overshoot:.3e}, final error {:.3e}", 1.0 - x[0]);
    assert!(saturated_samples > 10, "the test should saturate ({saturated_samples})");
    // On s = 0 the error obeys e'' + c1 e' + c2 e = 0 with I = 0 at arrival if nothing wound up;
    // for c1 = 2, c2 = 1 and e(0) = e1, e'(0) = -2 e1 that is e = e1 (1 - t) exp(-t), whose
    // undershoot is e1*exp(-2) = 0.135 e1 <= 0.135 rad. A wound-up integral would add to it.
    assert!(overshoot < 0.14, "overshoot {overshoot} rad");
    assert!((x[0] - 1.0).abs() < 1e-4, "final error {}", 1.0 - x[0]);
  }
}

#[test]
fn a_sample_allocates_nothing_and_is_cheap() {
    let mut ctrl = FrictionController::new(ControllerParams::default()).unwrap();
    let ext = ReferenceSample::default();
    let n = 200_000;
    let start_allocs = alloc_counter::allocations();
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        let t = (k % 5000) as f64 * 0.004;
        let r = paper_reference(t);
        // Measurements near the reference, so the RFNN and estimators stay in their range.
        let q = r.position - 1e-6 * (k as f64 * 0.01).sin();
        let out = ctrl.advance_sample(t, q, r.velocity, &ext).unwrap();
        acc += out.u;
    }
    let per_sample = start.elapsed().as_secs_f64() / n as f64;
    assert_eq!(alloc_counter::allocations(), start_allocs, "advance_sample allocated");
    assert!(acc.is_finite());
    println!("advance_sample: {:.1} ns per sample", per_sample * 1e9);
    // Loose bound (debug builds, loaded CI machines); the target is well under 0.3 us optimised.
    assert!(per_sample < 5e-6, "{per_sample} s per sample");
}

// ---------------------------------------------------------------------------------------------
// The paper's claims at the defaults (docs/paper-notes.md "Defaults that work").

#[test]
fn closed_loop_paper_claims() {
    let case1 = BallScrew::paper();
    let case2 = BallScrew { inertia: 0.246, friction: LuGreParams::paper().doubled() };
    let names = ["SMC", "SOB", "SOB+RFNR"];
    let mut table = Vec::new();
    let duration = 40.0;
    for (case, plant) in [(1, &case1), (2, &case2)] {
        for mode in 0..3 {
            let run = simulate(plant, with_mode(mode), duration);
            table.push((case, mode, run));
        }
    }
    println!("case mode       RMS e(0-20)  peak e(0-20) RMS e(20-40) peak e(20-40) max|du|(>1s) RMS u   max|z-z_hat|(>1s)");
    for (case, mode, run) in &table {
        println!(
            "{case}    {:<9} {:11.3e}  {:11.3e}  {:11.3e}  {:11.3e}  {:11.3e}  {:.4}  {:.3e}",
            names[*mode as usize],
            run.rms_e(0.0, 20.0),
            run.peak_e(0.0, 20.0),
            run.rms_e(20.0, 40.0),
            run.peak_e(20.0, 40.0),
            run.max_du(1.0),
            run.rms_u(0.0, 40.0),
            run.max_z_error(1.0),
        );
    }
    let get = |case: i32, mode: i32| &table.iter().find(|(c, m, _)| *c == case && *m == mode).unwrap().2;
    // Case 1: SMC leaves a visible error, both observer-based laws are > 100x better.
    let (smc, sob, rfnr) = (get(1, 0), get(1, 1), get(1, 2));
    assert!(smc.peak_e(0.0, 20.0) > 3e-4, "SMC case 1 peak {}", smc.peak_e(0.0, 20.0));
    assert!(smc.rms_e(0.0, 20.0) > 100.0 * sob.rms_e(0.0, 20.0));
    assert!(smc.rms_e(0.0, 20.0) > 100.0 * rfnr.rms_e(0.0, 20.0));
    // z_hat tracks z closely in case 1 (z itself is up to ~1.3e-3 rad).
    assert!(sob.max_z_error(1.0) < 1e-5, "SOB z error {}", sob.max_z_error(1.0));
    // Case 2: SOB+RFNR > 10x better than SOB in RMS and > 5x in peak, similar effort.
    let (sob2, rfnr2) = (get(2, 1), get(2, 2));
    for (from, to) in [(0.0, 20.0), (20.0, 40.0)] {
        let rms_ratio = sob2.rms_e(from, to) / rfnr2.rms_e(from, to);
        let peak_ratio = sob2.peak_e(from, to) / rfnr2.peak_e(from, to);
        println!("case 2, {from}-{to} s: SOB/SOB+RFNR RMS ratio {rms_ratio:.1}, peak ratio {peak_ratio:.1}");
        assert!(rms_ratio > 10.0, "RMS ratio {rms_ratio} over {from}-{to} s");
        assert!(peak_ratio > 5.0, "peak ratio {peak_ratio} over {from}-{to} s");
    }
    let effort = sob2.rms_u(0.0, 40.0) / rfnr2.rms_u(0.0, 40.0);
    assert!((effort - 1.0).abs() < 0.05, "RMS u ratio {effort}");
    // No chattering at the defaults, in every mode and case.
    for (case, mode, run) in &table {
        assert!(run.max_du(1.0) < 0.05, "case {case} {}: max |du| {}", names[*mode as usize], run.max_du(1.0));
    }
}

#[test]
fn low_beta_chatters() {
    // Outside the beta window (docs/paper-notes.md pitfalls: about [35, 120] at 4 ms) the observer's
    // positive feedback through Phi < 0 makes the loop chatter; the du metric must see it.
    for mode in [1, 2] {
        let run = simulate(&BallScrew::paper(), ControllerParams { beta: 10.0, ..with_mode(mode) }, 20.0);
        let du = run.max_du(1.0);
        println!("beta = 10, mode {mode}: max |du| = {du:.3} N.m, peak e = {:.3e}", run.peak_e(0.0, 20.0));
        assert!(du > 0.05, "beta = 10 in mode {mode} should chatter, max |du| = {du}");
    }
}

/// Exploration, not a claim: `cargo test --lib variants -- --ignored --nocapture`.
#[test]
#[ignore]
fn variants() {
    use super::rfnn::LearningSignal;
    let case2 = BallScrew { inertia: 0.246, friction: LuGreParams::paper().doubled() };
    let d = ControllerParams::default();
    let variants: [(&str, ControllerParams); 6] = [
        ("defaults", d),
        ("k1 = 0.5", ControllerParams { k1: 0.5, ..d }),
        ("delta = s", ControllerParams { rfnn_learning_signal: LearningSignal::SlidingVariable, ..d }),
        ("eta = 0 (RFNN only)", ControllerParams { eta: 0.0, ..d }),
        ("lr = 0 (U_hat only)", ControllerParams { rfnn_lr_w: 0.0, rfnn_lr_m: 0.0, rfnn_lr_sigma: 0.0, rfnn_lr_r: 0.0, ..d }),
        ("Ts = 2 ms", ControllerParams { sample_period: 0.002, ..d }),
    ];
    for (name, p) in variants {
        for (case, plant) in [(1, BallScrew::paper()), (2, case2)] {
            let run = simulate(&plant, p, 40.0);
            println!(
                "{name:<22} case {case}: RMS e {:.3e}  peak e {:.3e}  max|du| {:.3e}",
                run.rms_e(0.0, 40.0), run.peak_e(0.0, 40.0), run.max_du(1.0)
            );
        }
    }
}

#[test]
fn retune_changes_gains_keeps_states_and_refuses_the_rest() {
    let plant = BallScrew::paper();
    let params = with_mode(2);
    let mut ctrl = FrictionController::new(params).unwrap();
    let mut x = [0.0; 3];
    for k in 0..500 {
        let out = ctrl.advance_sample(k as f64 * 0.004, x[0], x[1], &ReferenceSample::default()).unwrap();
        x = integrate_plant(&plant, x, out.u, 0.004, 1e-4);
    }
    let t = 2.0;
    let before = ctrl.control(t, x[0], x[1], &ReferenceSample::default());
    let integral = ctrl.error_integral();
    // Doubling beta adds its effective increase times s (capped at J/h: 61.5 at 4 ms), and
    // nothing else changes.
    let tuned = ControllerParams { beta: 2.0 * params.beta, ..params };
    let added = tuned.effective_gains().beta - params.effective_gains().beta;
    assert!((added - (0.246 / 0.004 - 60.0)).abs() < 1e-12, "{added}");
    ctrl.retune(tuned).unwrap();
    assert_eq!(ctrl.error_integral(), integral);
    let after = ctrl.control(t, x[0], x[1], &ReferenceSample::default());
    assert_eq!(after.s, before.s);
    assert_eq!(after.z_hat, before.z_hat);
    assert!((after.u_unsaturated - before.u_unsaturated - added * before.s).abs() < 1e-12);
    // A parameter that is not tunable, or an invalid value: refused, controller unchanged.
    let snapshot = *ctrl.params();
    assert!(ctrl.retune(ControllerParams { sample_period: 0.002, ..tuned }).unwrap_err().contains("only c1"));
    assert!(ctrl.retune(ControllerParams { mode: 1, ..tuned }).is_err());
    assert!(ctrl.retune(ControllerParams { u_max: 0.0, ..tuned }).unwrap_err().starts_with("u_max = 0"));
    assert_eq!(*ctrl.params(), snapshot);
    // Every tunable gain reaches the part that uses it.
    let all = ControllerParams {
        c1: 3.0, c2: 2.0, beta: 50.0, k1: 0.5, eta: 100.0, u_max: 2.0,
        rfnn_lr_w: 1.0, rfnn_lr_m: 0.5, rfnn_lr_sigma: 0.25, rfnn_lr_r: 0.125, ..params
    };
    let z_hat_before = ctrl.control(t, x[0], x[1], &ReferenceSample::default()).z_hat;
    ctrl.retune(all).unwrap();
    let out = ctrl.control(t, x[0], x[1], &ReferenceSample::default());
    // c1, c2 in s (eq. 9); k1 in z_hat (eq. 37, s changed too); u_max in the saturation.
    assert!((out.s - (out.edot + 3.0 * out.e + 2.0 * ctrl.error_integral())).abs() < 1e-15);
    let expected_z_hat = z_hat_before + 4.7f64.recip() * 0.246 * (out.s - after.s) + 0.5 * out.e;
    assert!((out.z_hat - expected_z_hat).abs() < 1e-12, "{} vs {expected_z_hat}", out.z_hat);
    assert!(out.u.abs() <= 2.0);
    // eta in eq. 41: one sample moves U_hat by h*eta*s (unless saturated).
    let committed = ctrl.advance_sample(t, x[0], x[1], &ReferenceSample::default()).unwrap();
    let next = ctrl.control(t + 0.004, x[0], x[1], &ReferenceSample::default());
    if committed.u_unsaturated.abs() <= 2.0 {
        assert!((next.u_hat - committed.u_hat - 0.004 * 100.0 * committed.s).abs() < 1e-12);
    }
}

#[test]
fn phi_is_taken_at_the_reference_velocity_only_with_the_observer_and_the_delay() {
    let nominal = BallScrew::paper();
    let t = 3.0;
    let qdot_d = paper_reference(t).velocity;
    for (velocity_source, computation_delay, at_reference) in [(2, true, true), (2, false, false), (0, true, false), (0, false, false)] {
        let params = ControllerParams { velocity_source, computation_delay, ..with_mode(1) };
        let ctrl = FrictionController::new(params).unwrap();
        // At rest at t = 3 s: the law's velocity is 0 (the qdot input, or the observer before
        // its first sample), the reference's is not.
        let out = ctrl.control(t, 0.0, 0.0, &ReferenceSample::default());
        let expected = nominal.friction.phi(if at_reference { qdot_d } else { 0.0 });
        assert_eq!(out.phi, expected, "velocity_source {velocity_source}, delay {computation_delay}");
        assert_ne!(nominal.friction.phi(qdot_d), nominal.friction.phi(0.0));
    }
}
