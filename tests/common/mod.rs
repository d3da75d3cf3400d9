//! Shared by the integration tests: the independent reference integrator, classic fixed-step
//! RK4 (no step control, nothing shared with `Dopri5`); the test-only [`dopri5::Dopri5`]; the
//! closed loop without FMI ([`closed_loop`]).
#![allow(dead_code)]

pub mod closed_loop;
pub mod dopri5;

use frictionfmu::integrate::OdeSystem;

/// One classic RK4 step of length `h`.
pub fn rk4_step<const N: usize, S: OdeSystem<N>>(system: &S, x: &mut [f64; N], h: f64) {
    let offset = |k: &[f64; N], a: f64| {
        let mut y = *x;
        for i in 0..N {
            y[i] += a * h * k[i];
        }
        y
    };
    let k1 = system.derivative(x);
    let k2 = system.derivative(&offset(&k1, 0.5));
    let k3 = system.derivative(&offset(&k2, 0.5));
    let k4 = system.derivative(&offset(&k3, 1.0));
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Advance by `h` in `substeps` equal RK4 steps.
pub fn rk4_advance<const N: usize, S: OdeSystem<N>>(
    system: &S,
    x: &mut [f64; N],
    h: f64,
    substeps: usize,
) {
    let dt = h / substeps as f64;
    for _ in 0..substeps {
        rk4_step(system, x, dt);
    }
}

use frictionfmu::integrate::dopri5_ros4::Dopri5Ros4;
use dopri5::Dopri5;
use frictionfmu::integrate::{IntegrationError, OdeJacobian, StepStats};
use frictionfmu::plant::BallScrew;

/// The plant of case `n` of the study (1 or 2), as the library declares it.
pub fn case(n: u8) -> BallScrew {
    frictionfmu::plant::cases::plant(n)
}
use nalgebra::SMatrix;

/// The integrators under test, behind one interface so that each check runs with both.
pub trait Integrator<const N: usize> {
    const NAME: &'static str;
    fn make(tolerance: f64, scale: [f64; N]) -> Self;
    fn step<S: OdeJacobian<N>>(&mut self, system: &S, x: &mut [f64; N], h: f64) -> Result<(), IntegrationError>;
    fn work(&self) -> StepStats;
}

impl<const N: usize> Integrator<N> for Dopri5<N> {
    const NAME: &'static str = "Dopri5";
    fn make(tolerance: f64, scale: [f64; N]) -> Self {
        Dopri5::new(tolerance, scale)
    }
    fn step<S: OdeJacobian<N>>(&mut self, system: &S, x: &mut [f64; N], h: f64) -> Result<(), IntegrationError> {
        self.advance(system, x, h)
    }
    fn work(&self) -> StepStats {
        self.stats()
    }
}

impl<const N: usize> Integrator<N> for Dopri5Ros4<N> {
    const NAME: &'static str = "Dopri5Ros4";
    fn make(tolerance: f64, scale: [f64; N]) -> Self {
        Dopri5Ros4::new(tolerance, scale)
    }
    fn step<S: OdeJacobian<N>>(&mut self, system: &S, x: &mut [f64; N], h: f64) -> Result<(), IntegrationError> {
        self.advance(system, x, h)
    }
    fn work(&self) -> StepStats {
        self.stats()
    }
}

/// Jacobian of [x, v, z, w]' = [plant.derivative([x, v, z], F), w'] where the applied force F
/// depends on the state with gradient `force_gradient` and w' does not depend on the state.
pub fn forced_plant_jacobian(plant: &BallScrew, x: &[f64; 4], force: f64, force_gradient: [f64; 4]) -> SMatrix<f64, 4, 4> {
    let (block, input) = plant.jacobian(&[x[0], x[1], x[2]], force);
    let mut jacobian = SMatrix::<f64, 4, 4>::zeros();
    for i in 0..3 {
        for j in 0..4 {
            let plant_part = if j < 3 { block[(i, j)] } else { 0.0 };
            jacobian[(i, j)] = plant_part + input[i] * force_gradient[j];
        }
    }
    jacobian
}
