//! Cost of one FrictionController sample in SOB+RFNR mode (RFNN learning included)
//! through the exported FMI 2.0 functions: set q, qdot; get u; doStep(4 ms).
//! The measurements replayed are those of a closed loop with the plant model, so
//! the RFNN learns as it would in use. Run: `cargo bench --bench controller_step`.

mod common;

use std::ffi::{c_char, CString};
use std::time::Instant;

use frictionfmu::control::controller::{ControllerParams, FrictionController as Controller};
use frictionfmu::control::reference::ReferenceSample;
use frictionfmu::fmi2::types::*;
use frictionfmu::model::Model;
use frictionfmu::models::friction_controller::Var;
use frictionfmu::models::FrictionController;
use frictionfmu::plant::{BallScrew, DrivenShaft};

frictionfmu::export_fmi2!(FrictionController);
use common::dopri5::Dopri5;
use fmi2_exports::*;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

/// (q, qdot) at each sample of the default SOB+RFNR closed loop, case 1.
fn recorded_measurements(steps: usize, h: f64) -> Vec<[f64; 2]> {
    let plant = BallScrew::paper();
    let mut controller = Controller::new(ControllerParams::default()).unwrap();
    let mut integrator = Dopri5::new(1e-10, plant.state_scale());
    let mut x = [0.0; 3];
    let none = ReferenceSample { position: 0.0, velocity: 0.0, acceleration: 0.0 };
    (0..steps)
        .map(|k| {
            let measured = [x[0], x[1]];
            let out = controller.advance_sample(k as f64 * h, x[0], x[1], &none).unwrap();
            integrator.advance(&DrivenShaft { plant: &plant, applied_torque: out.u }, &mut x, h).unwrap();
            measured
        })
        .collect()
}

fn main() {
    let name = CString::new("bench").unwrap();
    let guid = CString::new(FrictionController::GUID).unwrap();
    let callbacks = Fmi2CallbackFunctions::silent();
    let h = frictionfmu::models::friction_controller::INFO.default_experiment.step_size;
    let steps = 5000;
    let measurements = recorded_measurements(steps, h);
    let mut per_step = Vec::new();
    let mut allocations_per_step = 0.0;
    for _round in 0..7 {
        unsafe {
            let c = fmi2Instantiate(name.as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), std::ptr::null::<c_char>(), &callbacks, 0, 0);
            assert!(!c.is_null());
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(c);
            fmi2ExitInitializationMode(c);
            let in_vr = [Var::q as u32, Var::qdot as u32];
            let u_vr = [Var::u as u32];
            let mut u = [0.0];
            let before = common::allocations();
            let start = Instant::now();
            for (k, measured) in measurements.iter().enumerate() {
                fmi2SetReal(c, in_vr.as_ptr(), 2, measured.as_ptr());
                fmi2GetReal(c, u_vr.as_ptr(), 1, u.as_mut_ptr());
                assert_eq!(fmi2DoStep(c, k as f64 * h, h, 1), Fmi2Status::Ok);
            }
            per_step.push(start.elapsed().as_secs_f64() / steps as f64);
            allocations_per_step = (common::allocations() - before) as f64 / steps as f64;
            std::hint::black_box(u);
            fmi2Terminate(c);
            fmi2FreeInstance(c);
        }
    }
    common::report(
        "controller_step: one SOB+RFNR sample (setReal q, qdot; getReal u; doStep 4 ms), RFNN learning included",
        per_step,
        steps,
        allocations_per_step,
    );
}
