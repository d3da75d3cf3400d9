//! Independent reference integrator for the tests: classic fixed-step RK4 (no step control,
//! nothing shared with `Dopri5`).
#![allow(dead_code)]

pub mod closed_loop;

use frictionfmu::integrator::OdeSystem;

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
