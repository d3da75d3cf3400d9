//! Ball-screw shaft dynamics with LuGre friction, eqs. 1-5 of the paper:
//! `J*qddot + sigma2*qdot + T_f = u + T_load`, `zdot = qdot - |qdot|/g(qdot)*z`.

use crate::integrate::{OdeJacobian, OdeSystem};
use crate::plant::lugre::LuGreParams;
use nalgebra::{Matrix3, Vector3};

/// State of the shaft: position q (rad), velocity qdot (rad/s), bristle deflection z (rad).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct ShaftState {
    pub position: f64,
    pub velocity: f64,
    pub bristle_deflection: f64,
}

impl ShaftState {
    pub const fn to_array(self) -> [f64; 3] {
        [self.position, self.velocity, self.bristle_deflection]
    }
    pub const fn from_array(x: [f64; 3]) -> Self {
        ShaftState { position: x[0], velocity: x[1], bristle_deflection: x[2] }
    }
}

/// The mechanical plant: inertia and friction.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct BallScrew {
    /// J (kg.m2).
    pub inertia: f64,
    pub friction: LuGreParams,
}

impl BallScrew {
    /// The paper's plant: the LuGreBallScrew FMU's start values (its variable declaration binds
    /// them to these fields).
    pub fn paper() -> BallScrew {
        crate::models::lugre_ball_screw::PlantParameters::default().shaft
    }

    /// Time derivative of [q, qdot, z] under the total applied torque `u + T_load` (eq. 1, 2).
    #[inline]
    pub fn derivative(&self, x: &[f64; 3], applied_torque: f64) -> [f64; 3] {
        self.derivative_given_bristle_rate(x, self.friction.bristle_rate(x[1], x[2]), applied_torque)
    }

    /// [`derivative`](Self::derivative) from zdot at `x` (eq. 2, the only part that needs the
    /// Stribeck curve): `derivative(x, u)` bit for bit when `bristle_rate` is zdot at `x`, so an
    /// earlier evaluation at the same state serves under a new torque without an `exp`.
    #[inline]
    pub fn derivative_given_bristle_rate(&self, x: &[f64; 3], bristle_rate: f64, applied_torque: f64) -> [f64; 3] {
        let [_, v, z] = *x;
        let p = &self.friction;
        let friction = p.stiffness * z + p.damping * bristle_rate; // eq. 5
        // Multiply by 1/J (independent of the state, so off the critical path) rather than divide.
        let acceleration = (applied_torque - p.viscous * v - friction) * (1.0 / self.inertia); // eq. 1
        [v, acceleration, bristle_rate]
    }

    /// Jacobian of [`derivative`](Self::derivative): with respect to the state [q, qdot, z]
    /// (3x3) and with respect to the applied torque (3x1).
    ///
    /// From eqs. 1-2 with `zdot = qdot - f(qdot)*z`, `f = |qdot|/g(qdot)`:
    /// `d zdot/d qdot = 1 - f'(qdot)*z`, `d zdot/dz = -f`,
    /// `d qddot/d qdot = -(sigma2 + sigma1*d zdot/d qdot)/J`,
    /// `d qddot/dz = -(sigma0 - sigma1*f)/J = -Phi(qdot)/J` (eq. 7), `d qddot/du = 1/J`;
    /// q enters nothing, so the first column is zero. At qdot = 0, f' is the mean of its
    /// one-sided values (see [`LuGreParams::f_with_slope`]). The torque enters additively, so
    /// the state Jacobian does not depend on it.
    pub fn jacobian(&self, x: &[f64; 3], applied_torque: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let (_, jacobian) = self.derivative_with_jacobian(x, applied_torque);
        (jacobian, Vector3::new(0.0, 1.0 / self.inertia, 0.0))
    }

    /// [`derivative`](Self::derivative) and the state Jacobian of [`jacobian`](Self::jacobian)
    /// from one evaluation of the Stribeck curve.
    #[inline]
    pub fn derivative_with_jacobian(&self, x: &[f64; 3], applied_torque: f64) -> ([f64; 3], Matrix3<f64>) {
        let [_, v, z] = *x;
        let p = &self.friction;
        let (f, slope) = p.f_with_slope(v);
        let zdot = v - f * z; // eq. 2, as in `bristle_rate` (f as in `LuGreParams::f`)
        let inverse_inertia = 1.0 / self.inertia;
        let dx = self.derivative_given_bristle_rate(x, zdot, applied_torque); // derivative() bit for bit
        let dzdot_dv = 1.0 - slope * z;
        let dzdot_dz = -f;
        #[rustfmt::skip]
        let jacobian = Matrix3::new(
            0.0, 1.0, 0.0,
            0.0, -(p.viscous + p.damping * dzdot_dv) * inverse_inertia, -(p.stiffness + p.damping * dzdot_dz) * inverse_inertia,
            0.0, dzdot_dv, dzdot_dz,
        );
        (dx, jacobian)
    }

    /// Absolute error scale for the integrators ([`Dopri5Ros4`](crate::integrate::dopri5_ros4::Dopri5Ros4)) on [q, qdot, z]; the error of
    /// component i is held below `tolerance*(scale[i] + |x_i|)`.
    ///
    /// `[1 rad, qdot_s, T_s/sigma0]`: q relative to its size (|q| <~ 1 rad on the paper's
    /// reference); qdot and z at the size they have near stick, where the friction transitions that
    /// decide q happen (z never exceeds T_s/sigma0 in magnitude for long). At tolerance 1e-10 this
    /// keeps q within ~1e-10 rad of a 1 µs RK4 reference over 20 s on the paper profiles, at ~7
    /// evaluations per 4 ms call (tests/plant_accuracy.rs); a 1 rad/s velocity scale saves under
    /// 2 % of the work and costs a 5x larger error.
    pub fn state_scale(&self) -> [f64; 3] {
        let p = &self.friction;
        [1.0, p.stribeck_velocity, p.stiction / p.stiffness]
    }

    /// Friction torque T_f at a state (eq. 5).
    #[inline]
    pub fn friction_torque(&self, state: &ShaftState) -> f64 {
        self.friction.friction_torque(state.velocity, state.bristle_deflection)
    }
}

/// The shaft under a torque held constant over an integration call: the [`OdeSystem`] that the
/// plant FMU integrates between communication points.
#[derive(Clone, Copy, Debug)]
pub struct DrivenShaft<'a> {
    pub plant: &'a BallScrew,
    /// Total applied torque `u + T_load` (N.m).
    pub applied_torque: f64,
}

impl OdeSystem<3> for DrivenShaft<'_> {
    #[inline]
    fn derivative(&self, x: &[f64; 3]) -> [f64; 3] {
        self.plant.derivative(x, self.applied_torque)
    }

    /// Only the torque may differ from the earlier evaluation at `x`: zdot is re-used.
    #[inline]
    fn derivative_from_earlier(&self, x: &[f64; 3], earlier: &[f64; 3]) -> [f64; 3] {
        self.plant.derivative_given_bristle_rate(x, earlier[2], self.applied_torque)
    }
}

impl OdeJacobian<3> for DrivenShaft<'_> {
    #[inline]
    fn jacobian(&self, x: &[f64; 3]) -> Matrix3<f64> {
        self.plant.derivative_with_jacobian(x, self.applied_torque).1
    }

    #[inline]
    fn derivative_with_jacobian(&self, x: &[f64; 3]) -> ([f64; 3], Matrix3<f64>) {
        self.plant.derivative_with_jacobian(x, self.applied_torque)
    }

    /// The torque enters additively (eq. 1).
    const JACOBIAN_IGNORES_INPUTS: bool = true;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_matches_eqs_1_and_2() {
        let plant = BallScrew::paper();
        let x = [0.1, 0.03, 1e-3];
        let [qdot, qddot, zdot] = plant.derivative(&x, 0.2);
        assert_eq!(qdot, 0.03);
        // zdot = 0.03 - f(0.03)*1e-3 and T_f = 0.1108347553570124 (hand values, see lugre.rs);
        // J*qddot = u - sigma2*qdot - T_f.
        assert!((zdot - 5.198884118513276e-3).abs() < 1e-16);
        let expected = (0.2 - 0.05 * 0.03 - 0.1108347553570124) / 0.246;
        assert!((qddot - expected).abs() < 1e-14, "{qddot} vs {expected}");
        // The position does not enter the dynamics.
        assert_eq!(plant.derivative(&[-7.0, 0.03, 1e-3], 0.2), [qdot, qddot, zdot]);
    }

    #[test]
    fn at_rest_the_bristles_hold_the_torque() {
        let plant = BallScrew::paper();
        // With z = u/sigma0 at rest every derivative vanishes (sticking equilibrium).
        let u = 0.1;
        let d = plant.derivative(&[0.0, 0.0, u / 86.4], u);
        assert_eq!(d[0], 0.0);
        assert!(d[1].abs() < 1e-15 && d[2] == 0.0, "{d:?}");
        // From a relaxed rest the torque accelerates the inertia.
        assert_eq!(plant.derivative(&[0.0; 3], u), [0.0, u / 0.246, 0.0]);
    }

    #[test]
    fn driven_shaft_is_the_plant_under_a_held_torque() {
        let plant = BallScrew { friction: LuGreParams::paper().doubled(), ..BallScrew::paper() };
        let shaft = DrivenShaft { plant: &plant, applied_torque: -0.3 };
        let x = [0.2, -0.04, -2e-3];
        assert_eq!(shaft.derivative(&x), plant.derivative(&x, -0.3));
    }

    #[test]
    fn state_scale_of_the_paper_set() {
        assert_eq!(BallScrew::paper().state_scale(), [1.0, 0.056, 0.11 / 86.4]);
        let state = ShaftState { position: 0.1, velocity: 0.03, bristle_deflection: 1e-3 };
        assert_eq!(ShaftState::from_array(state.to_array()), state);
        assert!((BallScrew::paper().friction_torque(&state) - 0.1108347553570124).abs() < 1e-15);
    }

    /// Central differences of `derivative` in each state component and in the torque.
    fn finite_difference_jacobian(plant: &BallScrew, x: &[f64; 3], u: f64) -> ([[f64; 3]; 3], [f64; 3]) {
        let mut jacobian = [[0.0; 3]; 3];
        for j in 0..3 {
            // A step well inside the smooth side of the |v| kink when v != 0.
            let delta = if j == 1 && x[1] != 0.0 { 1e-4 * x[1].abs() } else { 1e-6 * (1e-3 + x[j].abs()) };
            let (mut plus, mut minus) = (*x, *x);
            plus[j] += delta;
            minus[j] -= delta;
            let (fp, fm) = (plant.derivative(&plus, u), plant.derivative(&minus, u));
            for i in 0..3 {
                jacobian[i][j] = (fp[i] - fm[i]) / (2.0 * delta);
            }
        }
        let delta = 1e-6;
        let (fp, fm) = (plant.derivative(x, u + delta), plant.derivative(x, u - delta));
        let input = [0, 1, 2].map(|i| (fp[i] - fm[i]) / (2.0 * delta));
        (jacobian, input)
    }

    #[test]
    fn jacobian_matches_central_differences_at_stick_slip_and_reversal() {
        let sets = [
            ("paper", LuGreParams::paper()),
            ("case 2", LuGreParams::paper().doubled()),
            ("exponent 1", LuGreParams { stribeck_exponent: 1.0, ..LuGreParams::paper() }),
            ("exponent 0.5", LuGreParams { stribeck_exponent: 0.5, ..LuGreParams::paper() }),
            ("exponent 2.7", LuGreParams { stribeck_exponent: 2.7, ..LuGreParams::paper() }),
        ];
        let g0 = LuGreParams::paper().stiction / LuGreParams::paper().stiffness;
        let states = [
            ("stick, v = 0", [0.1, 0.0, 0.5 * g0]),
            ("stick, v = 1e-6", [0.1, 1e-6, 0.5 * g0]),
            ("slip, v = 0.05", [0.3, 0.05, 0.9 * g0]),
            ("slip, v = 0.5", [0.3, 0.5, 0.8 * g0]),
            ("slip, v = 5", [3.0, 5.0, 0.8 * g0]),
            ("reversal, v = -1e-3, z > 0", [0.2, -1e-3, 0.7 * g0]),
            ("reversal, v = -0.02, z > 0", [0.2, -0.02, 0.7 * g0]),
        ];
        for (set_name, friction) in sets {
            let plant = BallScrew { friction, ..BallScrew::paper() };
            for (state_name, x) in states {
                let u = 0.07;
                let (analytic, input) = plant.jacobian(&x, u);
                let (numeric, numeric_input) = finite_difference_jacobian(&plant, &x, u);
                // Relative to the size of the row, so that entries that cancel to ~0 are judged
                // against the scale of the terms they come from.
                for i in 0..3 {
                    let row_size = (0..3).map(|j| numeric[i][j].abs()).fold(1e-12, f64::max);
                    for j in 0..3 {
                        let gap = (analytic[(i, j)] - numeric[i][j]).abs();
                        assert!(
                            gap <= 1e-6 * row_size,
                            "{set_name}, {state_name}: d f{i}/d x{j} = {} vs central difference {} (row size {row_size:e})",
                            analytic[(i, j)],
                            numeric[i][j]
                        );
                    }
                    assert!((input[i] - numeric_input[i]).abs() <= 1e-9 * (1.0 + numeric_input[i].abs()));
                }
                assert_eq!(analytic.column(0).iter().copied().collect::<Vec<_>>(), vec![0.0; 3]);
                assert_eq!(input, Vector3::new(0.0, 1.0 / plant.inertia, 0.0));
                // derivative_with_jacobian gives the same derivative, bit for bit.
                assert_eq!(plant.derivative_with_jacobian(&x, u).0, plant.derivative(&x, u));
            }
        }
    }

    #[test]
    fn jacobian_at_rest_uses_the_mean_of_the_one_sided_slopes() {
        // d zdot/d qdot at v = 0 is 1 (the slopes from either side are 1 -+ sigma0*z/T_s).
        let plant = BallScrew::paper();
        let z = 1e-3;
        let (jacobian, _) = plant.jacobian(&[0.0, 0.0, z], 0.0);
        assert_eq!(jacobian[(2, 1)], 1.0);
        assert_eq!(jacobian[(2, 2)], 0.0); // -f(0)
        let side = 1e-9;
        let right = plant.jacobian(&[0.0, side, z], 0.0).0[(2, 1)];
        let left = plant.jacobian(&[0.0, -side, z], 0.0).0[(2, 1)];
        let kink = 86.4 * z / 0.11;
        assert!((right - (1.0 - kink)).abs() < 1e-6 && (left - (1.0 + kink)).abs() < 1e-6, "{left} {right}");
        assert!((0.5 * (left + right) - 1.0).abs() < 1e-6);
    }

    /// The FSAL stage and J carried from one call to the next (f re-derived under the new torque,
    /// no exp) change nothing: the same calls with the carry dropped before each (a memory round
    /// trip) give the same states bit for bit, through stick, slip, reversals and a stiff runaway.
    #[test]
    fn the_carried_stage_is_the_fresh_derivative_bit_for_bit() {
        use crate::integrate::dopri5_ros4::Dopri5Ros4;
        let plant = BallScrew::paper();
        let mut carried = Dopri5Ros4::new(1e-10, plant.state_scale());
        let mut fresh = carried.clone();
        let (mut x, mut y) = ([0.0; 3], [0.0; 3]);
        for k in 0..5000 {
            let t = k as f64 * 0.004;
            let torque = if (12.0..13.0).contains(&t) { 3.0 } else { 0.15 * (2.0 * t).sin() + 0.02 * (9.0 * t).cos() };
            let shaft = DrivenShaft { plant: &plant, applied_torque: torque };
            carried.advance(&shaft, &mut x, 0.004).unwrap();
            fresh.set_memory(fresh.memory()).unwrap();
            fresh.advance(&shaft, &mut y, 0.004).unwrap();
            assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "t = {t}");
        }
        // Each call that starts from a carried stage saves an evaluation.
        let saved = fresh.stats().evaluations - carried.stats().evaluations;
        assert!(saved > 2500, "{saved}: {:?} {:?}", carried.stats(), fresh.stats());
        assert!(carried.stiff_steps() > 0, "the runaway is stiff");
    }
}
