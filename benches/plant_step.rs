//! Cost of one 4 ms LuGreBallScrew doStep through the exported FMI 2.0 functions, on a
//! paper-like torque profile and on the runaway, and the number of heap allocations it makes
//! (counted by a wrapping allocator). `benches/plant_integrators.rs` times the integrators alone.
//! Run: `cargo bench --bench plant_step`. Prints figures; asserts nothing about time.

mod common;

use std::ffi::{c_char, CString};
use std::time::Instant;

use frictionfmu::fmi2::types::*;
use frictionfmu::model::Model;
use frictionfmu::models::lugre_ball_screw::Var;
use frictionfmu::models::LuGreBallScrew;

frictionfmu::export_fmi2!(LuGreBallScrew);
use fmi2_exports::*;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

fn main() {
    // The bench's paper-like profile (0.15 N.m sine: stick, slip, reversals) and the runaway
    // (u = 3 N.m held from rest; the bristle equation is stiff above ~1 rad/s).
    bench("0.15 N.m sine at 0.1 Hz", |t| 0.15 * (std::f64::consts::TAU * 0.1 * t).sin());
    bench("runaway, u = 3 N.m held", |_| 3.0);
}

fn bench(profile: &str, torque: fn(f64) -> f64) {
    let name = CString::new("bench").unwrap();
    let guid = CString::new(LuGreBallScrew::GUID).unwrap();
    let callbacks = Fmi2CallbackFunctions::silent();
    let h = frictionfmu::models::lugre_ball_screw::INFO.default_experiment.step_size;
    let steps = 5000; // one 20 s period of the paper's experiment
    let mut per_step = Vec::new();
    let mut allocations_per_step = 0.0;
    for _round in 0..7 {
        unsafe {
            let c = fmi2Instantiate(name.as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), std::ptr::null::<c_char>(), &callbacks, 0, 0);
            assert!(!c.is_null());
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(c);
            fmi2ExitInitializationMode(c);
            let u_vr = [Var::u as u32];
            let out_vr = [Var::q as u32, Var::qdot as u32];
            let mut out = [0.0; 2];
            let before = common::allocations();
            let start = Instant::now();
            for k in 0..steps {
                let t = k as f64 * h;
                let u = [torque(t)];
                fmi2SetReal(c, u_vr.as_ptr(), 1, u.as_ptr());
                assert_eq!(fmi2DoStep(c, t, h, 1), Fmi2Status::Ok);
                fmi2GetReal(c, out_vr.as_ptr(), 2, out.as_mut_ptr());
            }
            per_step.push(start.elapsed().as_secs_f64() / steps as f64);
            allocations_per_step = (common::allocations() - before) as f64 / steps as f64;
            std::hint::black_box(out);
            fmi2Terminate(c);
            fmi2FreeInstance(c);
        }
    }
    common::report(
        &format!("plant_step, {profile}: one 4 ms doStep (with setReal u and getReal q, qdot), default tolerance 1e-10"),
        per_step,
        steps,
        allocations_per_step,
    );
}
