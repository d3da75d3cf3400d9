//! Ball-screw shaft dynamics with LuGre friction, eqs. 1-5 of the paper:
//! `J*qddot + sigma2*qdot + T_f = u + T_load`, `zdot = qdot - |qdot|/g(qdot)*z`.

use crate::integrator::{OdeJacobian, OdeSystem};
use crate::lugre::LuGreParams;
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
    pub const PAPER: BallScrew = BallScrew { inertia: 0.246, friction: LuGreParams::PAPER };

    /// Time derivative of [q, qdot, z] under the total applied torque `u + T_load` (eq. 1, 2).
    #[inline]
    pub fn derivative(&self, x: &[f64; 3], applied_torque: f64) -> [f64; 3] {
        let [_, v, z] = *x;
        let p = &self.friction;
        let zdot = p.bristle_rate(v, z);
        let friction = p.stiffness * z + p.damping * zdot; // eq. 5
        let acceleration = (applied_torque - p.viscous * v - friction) / self.inertia; // eq. 1
        [v, acceleration, zdot]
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
        let zdot = v - f * z; // eq. 2
        let friction = p.stiffness * z + p.damping * zdot; // eq. 5
        let acceleration = (applied_torque - p.viscous * v - friction) / self.inertia; // eq. 1
        let inverse_inertia = 1.0 / self.inertia;
        let dzdot_dv = 1.0 - slope * z;
        let dzdot_dz = -f;
        #[rustfmt::skip]
        let jacobian = Matrix3::new(
            0.0, 1.0, 0.0,
            0.0, -(p.viscous + p.damping * dzdot_dv) * inverse_inertia, -(p.stiffness + p.damping * dzdot_dz) * inverse_inertia,
            0.0, dzdot_dv, dzdot_dz,
        );
        ([v, acceleration, zdot], jacobian)
    }

    /// Absolute error scale for [`Dopri5`](crate::integrator::Dopri5) on [q, qdot, z]; the error of
    /// component i is held below `tolerance*(scale[i] + |x_i|)`.
    ///
    /// `[1 rad, qdot_s, T_s/sigma0]`: q relative to its size (|q| <~ 1 rad on the paper's
    /// reference); qdot and z at the size they have near stick, where the friction transitions that
    /// decide q happen (z never exceeds T_s/sigma0 in magnitude for long). At tolerance 1e-10 this
    /// keeps q within ~1e-10 rad of a 1 µs RK4 reference over 20 s on the paper profiles, at ~8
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_matches_eqs_1_and_2() {
        let plant = BallScrew::PAPER;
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
        let plant = BallScrew::PAPER;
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
        let plant = BallScrew { friction: LuGreParams::PAPER.doubled(), ..BallScrew::PAPER };
        let shaft = DrivenShaft { plant: &plant, applied_torque: -0.3 };
        let x = [0.2, -0.04, -2e-3];
        assert_eq!(shaft.derivative(&x), plant.derivative(&x, -0.3));
    }

    #[test]
    fn state_scale_of_the_paper_set() {
        assert_eq!(BallScrew::PAPER.state_scale(), [1.0, 0.056, 0.11 / 86.4]);
        let state = ShaftState { position: 0.1, velocity: 0.03, bristle_deflection: 1e-3 };
        assert_eq!(ShaftState::from_array(state.to_array()), state);
        assert!((BallScrew::PAPER.friction_torque(&state) - 0.1108347553570124).abs() < 1e-15);
    }
}
