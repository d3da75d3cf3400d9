//! The classic LuGre behaviours of Canudas de Wit, Olsson, Åström & Lischinsky, IEEE TAC 40(3),
//! 1995 (docs/paper-notes.md, "Classic LuGre checks"), with their parameter set: a 1 kg mass,
//! sigma0 = 1e5 N/m, sigma1 = sqrt(1e5) N.s/m, sigma2 = 0.4 N.s/m, F_c = 1 N, F_s = 1.5 N,
//! v_s = 1 mm/s. Each behaviour is compared with an analytic formula, or with the independent
//! RK4 reference of `common`, never with the integrator itself. Every check runs with both
//! integrators, `Dopri5` and `Dopri5Ros4`.

mod common;

use common::dopri5::Dopri5;
use common::{forced_plant_jacobian, Integrator};
use frictionfmu::integrate::dopri5_ros4::Dopri5Ros4;
use frictionfmu::integrate::{OdeJacobian, OdeSystem};
use frictionfmu::plant::lugre::LuGreParams;
use frictionfmu::plant::BallScrew;
use nalgebra::SMatrix;

const F_C: f64 = 1.0;
const F_S: f64 = 1.5;
const V_S: f64 = 0.001;
const SIGMA0: f64 = 1e5;
const SIGMA2: f64 = 0.4;

fn canudas_de_wit() -> BallScrew {
    BallScrew {
        inertia: 1.0,
        friction: LuGreParams {
            stiffness: SIGMA0,
            damping: SIGMA0.sqrt(),
            viscous: SIGMA2,
            coulomb: F_C,
            stiction: F_S,
            stribeck_velocity: V_S,
            stribeck_exponent: 2.0,
        },
    }
}

/// State scale of the mass plus one extra state (time or spring end) of scale 1.
fn scale4(plant: &BallScrew) -> [f64; 4] {
    let [q, v, z] = plant.state_scale();
    [q, v, z, 1.0]
}

/// Steady-state friction of Canudas de Wit et al. (1995), written out independently of
/// `LuGreParams::steady_state_torque`.
fn steady_state_friction(v: f64) -> f64 {
    v.signum() * (F_C + (F_S - F_C) * (-(v / V_S).powi(2)).exp()) + SIGMA2 * v
}

/// The bristle equation alone at an imposed velocity.
struct BristlesAtVelocity<'a> {
    friction: &'a LuGreParams,
    velocity: f64,
}

impl OdeSystem<1> for BristlesAtVelocity<'_> {
    fn derivative(&self, z: &[f64; 1]) -> [f64; 1] {
        [self.friction.bristle_rate(self.velocity, z[0])]
    }
}

impl OdeJacobian<1> for BristlesAtVelocity<'_> {
    fn jacobian(&self, _z: &[f64; 1]) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(-self.friction.f(self.velocity))
    }
}

#[test]
fn steady_state_friction_at_constant_velocity() {
    steady_state_friction_at_constant_velocity_with::<Dopri5<1>>();
    steady_state_friction_at_constant_velocity_with::<Dopri5Ros4<1>>();
}

fn steady_state_friction_at_constant_velocity_with<I: Integrator<1>>() {
    let plant = canudas_de_wit();
    let p = &plant.friction;
    let magnitudes = [1e-5, 1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2, 0.1, 1.0];
    for velocity in magnitudes.iter().flat_map(|v| [*v, -*v]) {
        let system = BristlesAtVelocity {
            friction: p,
            velocity,
        };
        let mut solver = I::make(1e-10, [F_S / SIGMA0]);
        let mut z = [0.0];
        // The bristles relax at the rate |v|/g >= |v|*sigma0/F_s: 40 time constants.
        let duration = 40.0 * F_S / SIGMA0 / velocity.abs();
        let calls = 100;
        for _ in 0..calls {
            solver.step(&system, &mut z, duration / calls as f64)
                .unwrap();
        }
        let friction = p.friction_torque(velocity, z[0]) + p.viscous * velocity;
        let expected = steady_state_friction(velocity);
        assert!(
            (friction - expected).abs() <= 1e-9 * expected.abs(),
            "v = {velocity}: {friction} vs {expected}"
        );
        assert!((p.steady_state_torque(velocity) - expected).abs() <= 1e-12 * expected.abs());
    }
}

/// The mass under an applied force that is a function of time; time is the 4th state.
struct ForcedMass<F: Fn(f64) -> f64> {
    plant: BallScrew,
    force: F,
}

impl<F: Fn(f64) -> f64> OdeSystem<4> for ForcedMass<F> {
    fn derivative(&self, x: &[f64; 4]) -> [f64; 4] {
        let [v, a, zdot] = self
            .plant
            .derivative(&[x[0], x[1], x[2]], (self.force)(x[3]));
        [v, a, zdot, 1.0]
    }
}

impl<F: Fn(f64) -> f64> OdeJacobian<4> for ForcedMass<F> {
    fn jacobian(&self, x: &[f64; 4]) -> SMatrix<f64, 4, 4> {
        // dF/dt by a central difference (the forces here are ramps, held or not).
        let dt = 1e-7;
        let rate = ((self.force)(x[3] + dt) - (self.force)(x[3] - dt)) / (2.0 * dt);
        forced_plant_jacobian(&self.plant, x, (self.force)(x[3]), [0.0, 0.0, 0.0, rate])
    }
}

#[test]
fn pre_sliding_is_bounded_without_drift_and_near_quasi_static() {
    pre_sliding_is_bounded_without_drift_and_near_quasi_static_with::<Dopri5<4>>();
    pre_sliding_is_bounded_without_drift_and_near_quasi_static_with::<Dopri5Ros4<4>>();
}

fn pre_sliding_is_bounded_without_drift_and_near_quasi_static_with<I: Integrator<4>>() {
    // Force ramped over 10 s to F < F_s, then held for 20 s. Quasi-static displacement (v << v_s,
    // so g = F_s/sigma0 and dz/dx = 1 - sigma0*z/F_s, with sigma0*z = F at rest):
    // x = -(F_s/sigma0)*ln(1 - F/F_s).
    let ramp_time = 10.0;
    for held_force in [0.3, 0.75, 1.2, 1.4] {
        let system = ForcedMass {
            plant: canudas_de_wit(),
            force: |t: f64| held_force * (t / ramp_time).min(1.0),
        };
        // Displacements are microns: a 1 nm position scale instead of the plant's 1 m, and a
        // tight tolerance so that the drift check measures the model, not the integrator.
        let [_, v_scale, z_scale, t_scale] = scale4(&system.plant);
        let mut solver = I::make(1e-12, [1e-9, v_scale, z_scale, t_scale]);
        let mut x = [0.0; 4];
        let mut max_speed: f64 = 0.0;
        let mut position_at = |x: &mut [f64; 4], until: f64, solver: &mut I| {
            while x[3] < until - 1e-9 {
                solver.step(&system, x, 0.01).unwrap();
                max_speed = max_speed.max(x[1].abs());
            }
            x[0]
        };
        let after_settling = position_at(&mut x, ramp_time + 2.0, &mut solver);
        let at_end = position_at(&mut x, ramp_time + 20.0, &mut solver);
        let quasi_static = -(F_S / SIGMA0) * (1.0 - held_force / F_S).ln();
        let relative_gap = (at_end - quasi_static).abs() / quasi_static;
        println!(
            "{}: pre-sliding F = {held_force}: x = {at_end:.6e} m, quasi-static {quasi_static:.6e} m \
             (relative gap {relative_gap:.1e}), drift over 18 s {:.1e} m, max |v| {max_speed:.1e} m/s",
            I::NAME,
            at_end - after_settling
        );
        // Sticking: velocities stay far below v_s (microns per second).
        assert!(max_speed < 0.1 * V_S, "{max_speed}");
        // No drift while held: the bristle spring-damper settles within a second (time
        // constant ~2*m/(sigma1*(1 - F/F_s)) <= 50 ms), after which the model is at rest. q is a
        // neutral direction, so integration errors add up there; measured drift: ~1e-12 m at
        // tolerance 1e-10, ~1e-14 m at 1e-12 (numerical, shrinking with the tolerance).
        assert!(
            (at_end - after_settling).abs() <= 1e-8 * quasi_static,
            "drift {}",
            at_end - after_settling
        );
        // The gap to the quasi-static curve is a rate effect (bristle damping lag, g(v) < F_s/sigma0
        // at v > 0, the small velocity reversal when the ramp stops): a 10x faster ramp gives a
        // ~10x larger gap, and it grows as F -> F_s where the slope 1/(1 - F/F_s) of the log is
        // large. Measured: 5.5e-5 at F = 0.3 N up to 5.5e-3 at F = 1.4 N; allow 1 %.
        assert!(
            relative_gap < 0.01,
            "F = {held_force}: {at_end:e} vs {quasi_static:e}"
        );
    }
}

#[test]
fn break_away_force_falls_as_the_force_rate_rises() {
    break_away_force_falls_as_the_force_rate_rises_with::<Dopri5<4>>();
    break_away_force_falls_as_the_force_rate_rises_with::<Dopri5Ros4<4>>();
}

fn break_away_force_falls_as_the_force_rate_rises_with<I: Integrator<4>>() {
    // F = r*t. Break-away force measured as the peak of the LuGre friction sigma0*z + sigma1*zdot
    // (viscous part excluded). Canudas de Wit et al. (1995) report that the break-away force falls
    // as the rate of force increase rises (docs/paper-notes.md agrees). Simulated: it falls monotonically
    // from ~F_s at slow rates towards ~F_c at 30 N/s; at faster rates (>= 100 N/s) the peak is set
    // by the overshoot of the bristle oscillation and is no longer monotonic, so only
    // 0.1-30 N/s is asserted.
    let plant = canudas_de_wit();
    let rates = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0];
    let mut peaks = Vec::new();
    for rate in rates {
        let system = ForcedMass {
            plant,
            force: move |t: f64| rate * t,
        };
        let mut solver = I::make(1e-10, scale4(&plant));
        let mut x = [0.0; 4];
        let mut peak: f64 = 0.0;
        let call = 1e-4;
        // Stop well into gross sliding, where the friction has fallen to ~F_c.
        while x[1] < 50.0 * V_S {
            solver.step(&system, &mut x, call).unwrap();
            peak = peak.max(plant.friction.friction_torque(x[1], x[2]));
            assert!(x[3] < 3.0 * F_S / rate, "no break-away at rate {rate}");
        }
        println!("{}: break-away at rate {rate} N/s: peak friction {peak:.5} N", I::NAME);
        peaks.push(peak);
    }
    assert!(
        (F_S - peaks[0]) / F_S < 0.02,
        "slow ramp breaks away near F_s: {}",
        peaks[0]
    );
    assert!(peaks.windows(2).all(|w| w[1] < w[0]), "{peaks:?}");
    assert!(peaks[rates.len() - 1] < 1.1 * F_C, "{peaks:?}");

    // Cross-check one ramp against the RK4 reference: the friction history must agree.
    let rate = 3.0;
    let system = ForcedMass {
        plant,
        force: move |t: f64| rate * t,
    };
    let mut solver = I::make(1e-10, scale4(&plant));
    let (mut x, mut reference) = ([0.0; 4], [0.0; 4]);
    let mut max_friction_gap: f64 = 0.0;
    for _ in 0..700 {
        solver.step(&system, &mut x, 1e-3).unwrap(); // 0.7 s: through break-away at ~0.45 s
        common::rk4_advance(&system, &mut reference, 1e-3, 1000);
        let gap = plant.friction.friction_torque(x[1], x[2])
            - plant.friction.friction_torque(reference[1], reference[2]);
        max_friction_gap = max_friction_gap.max(gap.abs());
    }
    assert!(
        reference[1] > 50.0 * V_S,
        "must have broken away: v = {}",
        reference[1]
    );
    assert!(max_friction_gap < 1e-6, "{max_friction_gap:e}");
}

/// The mass pulled through a spring k = 2 N/m whose free end moves at 0.1 m/s; the end position
/// is the 4th state.
struct SpringPulledMass {
    plant: BallScrew,
}

const SPRING: f64 = 2.0;
const PULL_SPEED: f64 = 0.1;

impl OdeSystem<4> for SpringPulledMass {
    fn derivative(&self, x: &[f64; 4]) -> [f64; 4] {
        let force = SPRING * (x[3] - x[0]);
        let [v, a, zdot] = self.plant.derivative(&[x[0], x[1], x[2]], force);
        [v, a, zdot, PULL_SPEED]
    }
}

impl OdeJacobian<4> for SpringPulledMass {
    fn jacobian(&self, x: &[f64; 4]) -> SMatrix<f64, 4, 4> {
        forced_plant_jacobian(&self.plant, x, SPRING * (x[3] - x[0]), [-SPRING, 0.0, 0.0, SPRING])
    }
}

#[test]
fn stick_slip_is_periodic_with_stick_phases() {
    stick_slip_is_periodic_with_stick_phases_with::<Dopri5<4>>();
    stick_slip_is_periodic_with_stick_phases_with::<Dopri5Ros4<4>>();
}

fn stick_slip_is_periodic_with_stick_phases_with<I: Integrator<4>>() {
    let system = SpringPulledMass {
        plant: canudas_de_wit(),
    };
    let mut solver = I::make(1e-10, scale4(&system.plant));
    let mut x = [0.0; 4];
    let call = 1e-3;
    let mut time = 0.0;
    let mut slip_starts = Vec::new(); // upward crossings of v = 0.05 m/s, linearly interpolated
    let mut stick_time_per_cycle = Vec::new();
    let mut stick_time = 0.0;
    let threshold = 0.05;
    while time < 40.0 {
        let before = x;
        solver.step(&system, &mut x, call).unwrap();
        time += call;
        if x[1].abs() < 1e-4 {
            stick_time += call;
        }
        if before[1] < threshold && x[1] >= threshold {
            let fraction = (threshold - before[1]) / (x[1] - before[1]);
            slip_starts.push(time - call + fraction * call);
            stick_time_per_cycle.push(stick_time);
            stick_time = 0.0;
        }
    }
    let periods: Vec<f64> = slip_starts.windows(2).map(|w| w[1] - w[0]).collect();
    println!("{}: stick-slip: slips start at {slip_starts:.4?}; periods {periods:.5?}; stick time per cycle {stick_time_per_cycle:.3?}", I::NAME);
    assert!(periods.len() >= 3, "{slip_starts:?}");
    // The first cycle starts from rest with a relaxed spring; compare the later ones.
    let settled = &periods[1..];
    let mean = settled.iter().sum::<f64>() / settled.len() as f64;
    assert!(
        settled.iter().all(|p| (p - mean).abs() < 0.01 * mean),
        "{periods:?}"
    );
    for stick in &stick_time_per_cycle[1..] {
        assert!(
            *stick > 0.2 * mean,
            "stick phase too short: {stick} of {mean}"
        );
    }

    // Cross-check the first two cycles (15 s) against the 1 µs RK4 reference.
    let mut solver = I::make(1e-10, scale4(&system.plant));
    let (mut x, mut reference) = ([0.0; 4], [0.0; 4]);
    let (mut max_gap, mut max_position): (f64, f64) = (0.0, 0.0);
    for _ in 0..1500 {
        solver.step(&system, &mut x, 0.01).unwrap();
        common::rk4_advance(&system, &mut reference, 0.01, 10_000);
        max_gap = max_gap.max((x[0] - reference[0]).abs());
        max_position = max_position.max(reference[0].abs());
    }
    println!("{}: stick-slip vs RK4 over 15 s: max|x - x_ref| = {max_gap:.2e} m of max|x| = {max_position:.3} m", I::NAME);
    assert!(max_gap < 1e-6 * max_position, "{max_gap:e}");
}
