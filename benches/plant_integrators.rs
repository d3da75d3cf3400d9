//! Cost of one 4 ms plant step for each integrator, called directly (no FMI glue): the old
//! `Dopri5` and the switching `Dopri5Ros4`, on the bench's paper-like torque profile (0.15 N.m
//! sine at 0.1 Hz: stick, slip, reversals) and on the runaway (u = 3 N.m held from rest, up to
//! 57 rad/s, where the bristle equation is stiff). Prints the median time per step over rounds,
//! derivative and Jacobian evaluations per call, and heap allocations per step.
//! Run: `cargo bench --bench plant_integrators`. Asserts nothing about time.

mod common;

use std::hint::black_box;
use std::time::Instant;

use frictionfmu::integrate::dopri5_ros4::Dopri5Ros4;
use common::dopri5::Dopri5;
use frictionfmu::integrate::StepStats;
use frictionfmu::plant::{BallScrew, DrivenShaft};

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

/// One call: the plant's declared communication step.
const CALL: f64 = frictionfmu::models::lugre_ball_screw::INFO.default_experiment.step_size;
const CALLS: usize = 5000; // 20 s
const ROUNDS: usize = 9;

/// What one integrator must offer to be benchmarked here.
trait Integrator {
    const NAME: &'static str;
    fn make(plant: &BallScrew) -> Self;
    fn step(&mut self, shaft: &DrivenShaft, x: &mut [f64; 3]);
    fn stats(&self) -> StepStats;
    fn jacobians(&self) -> u64;
}

impl Integrator for Dopri5<3> {
    const NAME: &'static str = "Dopri5";
    fn make(plant: &BallScrew) -> Self {
        Dopri5::new(1e-10, plant.state_scale())
    }
    fn step(&mut self, shaft: &DrivenShaft, x: &mut [f64; 3]) {
        self.advance(shaft, x, CALL).unwrap();
    }
    fn stats(&self) -> StepStats {
        Dopri5::stats(self)
    }
    fn jacobians(&self) -> u64 {
        0
    }
}

impl Integrator for Dopri5Ros4<3> {
    const NAME: &'static str = "Dopri5Ros4";
    fn make(plant: &BallScrew) -> Self {
        Dopri5Ros4::new(1e-10, plant.state_scale())
    }
    fn step(&mut self, shaft: &DrivenShaft, x: &mut [f64; 3]) {
        self.advance(shaft, x, CALL).unwrap();
    }
    fn stats(&self) -> StepStats {
        Dopri5Ros4::stats(self)
    }
    fn jacobians(&self) -> u64 {
        self.jacobian_evaluations()
    }
}

fn run<I: Integrator>(scenario: &str, torque: fn(f64) -> f64) {
    let plant = BallScrew::paper();
    let mut per_step = Vec::with_capacity(ROUNDS);
    let mut last = (StepStats::default(), 0, 0);
    for _ in 0..ROUNDS {
        let mut integrator = I::make(&plant);
        let mut x = [0.0; 3];
        let before = common::allocations();
        let start = Instant::now();
        for k in 0..CALLS {
            let shaft = DrivenShaft { plant: &plant, applied_torque: torque(k as f64 * CALL) };
            integrator.step(&shaft, &mut x);
        }
        per_step.push(start.elapsed().as_secs_f64() / CALLS as f64);
        black_box(x);
        last = (integrator.stats(), integrator.jacobians(), common::allocations() - before);
    }
    per_step.sort_by(f64::total_cmp);
    let (stats, jacobians, allocations) = last;
    println!(
        "{scenario:8} {:11}: median {:8.1} ns per 4 ms step (min {:8.1}), {:6.2} evaluations + {:4.2} Jacobians per call, {} rejected of {} sub-steps, {} heap allocations",
        I::NAME,
        per_step[ROUNDS / 2] * 1e9,
        per_step[0] * 1e9,
        stats.evaluations as f64 / CALLS as f64,
        jacobians as f64 / CALLS as f64,
        stats.rejected_steps,
        stats.accepted_steps + stats.rejected_steps,
        allocations
    );
}

fn paper(t: f64) -> f64 {
    0.15 * (std::f64::consts::TAU * 0.1 * t).sin()
}

fn runaway(_t: f64) -> f64 {
    3.0
}

fn main() {
    println!("plant_integrators: 5000 calls of 4 ms (20 s), tolerance 1e-10, paper parameters, {ROUNDS} rounds");
    run::<Dopri5<3>>("paper", paper);
    run::<Dopri5Ros4<3>>("paper", paper);
    run::<Dopri5<3>>("runaway", runaway);
    run::<Dopri5Ros4<3>>("runaway", runaway);
}
