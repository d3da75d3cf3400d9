//! Ball-screw shaft dynamics with LuGre friction, eqs. 1-5 of the paper:
//! `J*qddot + sigma2*qdot + T_f = u + T_load`, `zdot = qdot - |qdot|/g(qdot)*z`.

use crate::lugre::LuGreParams;

/// State of the shaft: position q (rad), velocity qdot (rad/s), bristle deflection z (rad).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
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
#[derive(Clone, Copy, Debug, PartialEq)]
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

    /// Friction torque T_f at a state (eq. 5).
    #[inline]
    pub fn friction_torque(&self, state: &ShaftState) -> f64 {
        self.friction.friction_torque(state.velocity, state.bristle_deflection)
    }
}

/// The shaft under a torque held over an integration call: the ODE the integrator advances.
pub struct DrivenShaft<'a> {
    pub plant: &'a BallScrew,
    pub applied_torque: f64,
}

impl crate::integrator::OdeSystem<3> for DrivenShaft<'_> {
    #[inline]
    fn derivative(&self, x: &[f64; 3]) -> [f64; 3] {
        self.plant.derivative(x, self.applied_torque)
    }
}

impl BallScrew {
    /// Absolute scales of [q, qdot, z] for the integrator's error norm (TEMPORARY).
    pub fn state_scale(&self) -> [f64; 3] {
        [1.0, 1.0, self.friction.stiction / self.friction.stiffness]
    }
}
