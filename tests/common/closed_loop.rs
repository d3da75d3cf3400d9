#![allow(dead_code)]
//! The closed loop of the integration tests without FMI: the plant integrated by the tests' plain
//! DOPRI5 ([`Dopri5`], tests/common/dopri5.rs, at tolerance 1e-10; not the FMU's Dopri5Ros4,
//! which switches to ROS4 where the bristles are stiff) under a torque held over each sample, and
//! a controller given as a closure that returns the torque for the sample.

use frictionfmu::control::{paper_reference, ControlOutput, ReferenceSample};

/// No external reference: the controllers of these tests follow the paper profile.
pub const NONE: ReferenceSample = ReferenceSample { position: 0.0, velocity: 0.0, acceleration: 0.0 };
use super::dopri5::Dopri5;
use frictionfmu::plant::BallScrew;

/// What the controller sees at sample k: the time and the plant state now and one sample ago.
pub struct Sample {
    pub t: f64,
    pub state: [f64; 3],
    pub previous: [f64; 3],
}

/// Traces at the samples: true error `q_d - q`, applied torque, the controller's outputs.
#[derive(Default)]
pub struct Run {
    pub time: Vec<f64>,
    pub error: Vec<f64>,
    pub torque: Vec<f64>,
    pub outputs: Vec<ControlOutput>,
}

impl Run {
    fn selected<'a>(&'a self, x: &'a [f64], from: f64, to: f64) -> impl Iterator<Item = f64> + 'a {
        self.time.iter().zip(x).filter(move |(t, _)| **t >= from && **t < to).map(|(_, v)| *v)
    }
    pub fn rms(&self, x: &[f64], from: f64, to: f64) -> f64 {
        let v: Vec<f64> = self.selected(x, from, to).collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    }
    pub fn rms_e(&self, from: f64) -> f64 {
        self.rms(&self.error, from, f64::INFINITY)
    }
    pub fn rms_u(&self, from: f64) -> f64 {
        self.rms(&self.torque, from, f64::INFINITY)
    }
    /// Largest |u_k - u_k-1| for t_k >= from.
    pub fn max_du(&self, from: f64) -> f64 {
        (1..self.torque.len())
            .filter(|&k| self.time[k] >= from)
            .map(|k| (self.torque[k] - self.torque[k - 1]).abs())
            .fold(0.0, f64::max)
    }
}

/// Runs `duration` s at `sample_period` from rest; `control` returns the torque applied on
/// `[t_k, t_k+1)` and the outputs to record.
pub fn simulate(
    plant: &BallScrew,
    sample_period: f64,
    duration: f64,
    mut control: impl FnMut(&Sample) -> (f64, ControlOutput),
) -> Run {
    let mut integrator = Dopri5::new(1e-10, plant.state_scale());
    let (mut x, mut previous) = ([0.0; 3], [0.0; 3]);
    let mut run = Run::default();
    for k in 0..(duration / sample_period).round() as usize {
        let t = k as f64 * sample_period;
        let (u, out) = control(&Sample { t, state: x, previous });
        run.time.push(t);
        run.error.push(paper_reference(t).position - x[0]);
        run.torque.push(u);
        run.outputs.push(out);
        previous = x;
        integrator.advance(&frictionfmu::plant::DrivenShaft { plant, applied_torque: u }, &mut x, sample_period).unwrap();
    }
    run
}
