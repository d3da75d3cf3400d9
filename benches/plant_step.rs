//! Cost of one 4 ms LuGreBallScrew doStep through the exported FMI 2.0 functions,
//! and the number of heap allocations it makes (counted by a wrapping allocator).
//! Run: `cargo bench --bench plant_step`. Prints figures; asserts nothing about time.

use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::{c_char, CString};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use frictionfmu::fmi2::types::*;
use frictionfmu::model::Model;
use frictionfmu::models::lugre_ball_screw::Var;
use frictionfmu::models::LuGreBallScrew;

frictionfmu::export_fmi2!(LuGreBallScrew);
use fmi2_exports::*;

struct Counting;
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let name = CString::new("bench").unwrap();
    let guid = CString::new(LuGreBallScrew::GUID).unwrap();
    let callbacks = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let h = 0.004;
    let steps = 5000; // one 20 s period of the paper's experiment
    let mut samples = Vec::new();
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
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let start = Instant::now();
            for k in 0..steps {
                let t = k as f64 * h;
                // A torque profile through stick, slip and reversals (0.15 N.m peak).
                let u = [0.15 * (std::f64::consts::TAU * 0.1 * t).sin()];
                fmi2SetReal(c, u_vr.as_ptr(), 1, u.as_ptr());
                let status = fmi2DoStep(c, t, h, 1);
                assert_eq!(status, Fmi2Status::Ok);
                fmi2GetReal(c, out_vr.as_ptr(), 2, out.as_mut_ptr());
            }
            let elapsed = start.elapsed();
            allocations_per_step = (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / steps as f64;
            samples.push(elapsed.as_secs_f64() / steps as f64);
            std::hint::black_box(out);
            fmi2Terminate(c);
            fmi2FreeInstance(c);
        }
    }
    samples.sort_by(f64::total_cmp);
    let median = samples[samples.len() / 2];
    println!("plant_step: one 4 ms doStep (with setReal u and getReal q, qdot), default tolerance");
    println!("  median {:.3} us per step over {} rounds of {} steps (min {:.3} us, max {:.3} us)",
        median * 1e6, samples.len(), steps, samples[0] * 1e6, samples[samples.len() - 1] * 1e6);
    println!("  heap allocations per step: {allocations_per_step}");
}
