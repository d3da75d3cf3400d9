//! LuGreBallScrew: the ball-screw shaft with LuGre friction (eqs. 1-5) as a model.

mod variables;

pub use variables::{vr, Var, CASE2, INERT_INFO, INFO, START_VALUES, VARIABLES};

use crate::integrate::dopri5_ros4::Dopri5Ros4;
use crate::integrate::{IntegrationError, StepMemory};
use crate::plant::lugre::LuGreParams;
use crate::model::{ContinuousModel, Model, StepError, Warn};
use crate::plant::{BallScrew, DrivenShaft, ShaftState};

pub struct LuGreBallScrew {
    plant: BallScrew,
    state: ShaftState,
    /// DOPRI5 where the bristles are not stiff, L-stable ROS4 where they are (switched per sub-step).
    integrator: Dopri5Ros4<3>,
    /// Counts per revolution of the encoder; 0 = ideal sensor.
    encoder_counts: i32,
}

fn finite(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() { Ok(value) } else { Err(format!("{name} = {value} is not finite")) }
}

/// Names what is not finite at `state`: the friction torque or a derivative (an extreme initial
/// state or tuning can overflow them even when every value is finite).
fn check_dynamics(plant: &BallScrew, state: &ShaftState) -> Result<(), &'static str> {
    if !plant.friction_torque(state).is_finite() {
        Err("friction torque T_f")
    } else if !plant.derivative(&state.to_array(), 0.0).iter().all(|d| d.is_finite()) {
        Err("state derivative")
    } else {
        Ok(())
    }
}

/// u + T_load: the inputs enter the dynamics only as their sum.
fn applied_torque(values: &[f64]) -> f64 {
    values[Var::u.index()] + values[Var::T_load.index()]
}

/// Every parameter, typed: the declaration (variables.rs) binds each variable to its field.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct PlantParameters {
    /// J and the LuGre parameters.
    pub shaft: BallScrew,
    /// q0, qdot0, z0.
    pub initial: ShaftState,
    /// Counts per revolution of the encoder; 0 = ideal sensor.
    pub encoder_counts: i32,
    /// Local error tolerance of the integrator, relative to the state scale.
    pub integrator_tolerance: f64,
}

/// The typed parameters from a values array (unchecked but for the integers); at
/// [`START_VALUES`] they are the FMU's defaults.
pub use variables::typed_parameters as plant_parameters;

impl LuGreBallScrew {
    /// Encoder reading: q rounded down to a whole count of `2*pi/encoder_counts`.
    fn measured_position(&self) -> f64 {
        let q = self.state.position;
        if self.encoder_counts == 0 {
            return q;
        }
        let resolution = std::f64::consts::TAU / self.encoder_counts as f64;
        (q / resolution).floor() * resolution
    }
}

/// What evolves: the shaft state and the integrator's step memory.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    shaft: ShaftState,
    integrator: StepMemory,
}

impl Model for LuGreBallScrew {
    type State = PlantState;
    const INFO: crate::variables::ModelInfo = INFO;
    crate::generated_description!("LuGreBallScrew");

    fn new(values: &[f64], _start_time: f64) -> Result<Self, String> {
        let PlantParameters { shaft: plant, initial: state, encoder_counts, integrator_tolerance } = plant_parameters(values)?;
        let inertia = finite("J", plant.inertia)?;
        if inertia <= 0.0 {
            return Err(format!("J = {inertia} must be > 0"));
        }
        plant.friction.validate(LuGreParams::NAMES)?;
        if encoder_counts < 0 {
            return Err(format!("encoder_counts = {encoder_counts} must be >= 0"));
        }
        let tolerance = finite("integrator_tolerance", integrator_tolerance)?;
        if !(tolerance > 0.0 && tolerance <= 1e-3) {
            return Err(format!("integrator_tolerance = {tolerance} must be in (0, 1e-3]"));
        }
        finite("q0", state.position)?;
        finite("qdot0", state.velocity)?;
        finite("z0", state.bristle_deflection)?;
        check_dynamics(&plant, &state).map_err(|what| {
            format!(
                "the initial state q0 = {:?}, qdot0 = {:?}, z0 = {:?} gives a non-finite {what}",
                state.position, state.velocity, state.bristle_deflection
            )
        })?;
        // The error scale [1, qdot_s, T_s/sigma0] overflows for extreme (valid) parameters.
        let integrator = Dopri5Ros4::try_new(tolerance, plant.state_scale())
            .map_err(|why| format!("these parameters give the integrator an unusable error scale [1, qdot_s, T_s/sigma0]: {why}"))?;
        Ok(LuGreBallScrew { integrator, plant, state, encoder_counts })
    }

    fn calculate_outputs(&mut self, values: &mut [f64]) -> Result<(), String> {
        // The state derivatives also follow the inputs, and an extreme torque can overflow qddot:
        // the core refuses to serve a non-finite local, without holding back the outputs.
        // After a step, f at the state is the integrator's last stage: re-used, no exp.
        let x = self.state.to_array();
        let [_, acceleration, bristle_rate] = match self.integrator.carried_slope(&x) {
            Some(stage) => self.plant.derivative_given_bristle_rate(&x, stage[2], applied_torque(values)),
            None => self.plant.derivative(&x, applied_torque(values)),
        };
        let friction = &self.plant.friction;
        let outputs = [
            (Var::q, self.state.position),
            (Var::qdot, self.state.velocity),
            (Var::z, self.state.bristle_deflection),
            // Eq. 5 from the zdot just computed: `friction_torque` bit for bit, one exp fewer.
            (Var::T_f, friction.stiffness * self.state.bristle_deflection + friction.damping * bristle_rate),
            (Var::q_meas, self.measured_position()),
        ];
        // The integrator refuses non-finite states and `new`/`retune` refuse states whose
        // friction overflows, so this holds; it is checked all the same, as nothing non-finite
        // may be served (nor stored, where an FMU state would copy it).
        if let Some((var, value)) = outputs.iter().find(|(_, value)| !value.is_finite()) {
            return Err(format!("output {} = {value} is not finite", VARIABLES[var.index()].name));
        }
        values[Var::qddot.index()] = acceleration;
        values[Var::zdot.index()] = bristle_rate;
        for (var, value) in outputs {
            values[var.index()] = value;
        }
        Ok(())
    }

    fn do_step(&mut self, values: &[f64], time: f64, step: f64, _warn: &mut dyn Warn) -> Result<(), StepError> {
        let applied_torque = applied_torque(values);
        let shaft = DrivenShaft { plant: &self.plant, applied_torque };
        let mut x = self.state.to_array();
        self.integrator.advance(&shaft, &mut x, step).map_err(|e| {
            let why = match e {
                IntegrationError::NonFinite => "the state became non-finite",
                IntegrationError::StepSizeUnderflow => "the step size fell below the resolution of time",
                IntegrationError::TooManySteps => "too many sub-steps were needed",
            };
            StepError::from(format!(
                "integration from t = {time} over {step} s failed: {why} (u + T_load = {applied_torque}); state kept at t = {time}"
            ))
        })?;
        self.state = ShaftState::from_array(x);
        Ok(())
    }

    fn retune(&mut self, values: &[f64]) -> Result<(), String> {
        // Friction changes from the next step on; the shaft state (z included) is kept, and so is
        // the integrator's step memory, under the error scale of the new parameters.
        let friction = plant_parameters(values)?.shaft.friction;
        friction.validate(LuGreParams::NAMES)?;
        let plant = BallScrew { friction, ..self.plant };
        check_dynamics(&plant, &self.state)
            .map_err(|what| format!("these friction parameters give a non-finite {what} at the current state"))?;
        self.integrator.set_scale(plant.state_scale())?;
        self.plant = plant;
        Ok(())
    }

    fn save_state(&self) -> PlantState {
        PlantState { shaft: self.state, integrator: self.integrator.memory() }
    }

    fn restore_state(&mut self, state: &PlantState) -> Result<(), String> {
        let shaft = state.shaft;
        if !shaft.to_array().iter().all(|x| x.is_finite()) {
            return Err(format!("shaft state {shaft:?} is not finite"));
        }
        self.integrator.set_memory(state.integrator)?;
        self.state = shaft;
        Ok(())
    }
}

/// Model Exchange: the same equations as `do_step` integrates (`BallScrew::derivative` and
/// `BallScrew::jacobian`), evaluated at the state the importer's integrator sets.
impl ContinuousModel for LuGreBallScrew {
    const N_STATES: usize = 3;
    const JACOBIAN_UNKNOWNS: &'static [u32] = &[
        Var::q as u32, Var::qdot as u32, Var::z as u32, Var::T_f as u32, Var::q_meas as u32, Var::qddot as u32, Var::zdot as u32,
    ];
    const JACOBIAN_KNOWNS: &'static [u32] = &[Var::q as u32, Var::qdot as u32, Var::z as u32, Var::u as u32, Var::T_load as u32];

    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.state.to_array());
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.state = ShaftState { position: x[0], velocity: x[1], bristle_deflection: x[2] };
    }

    fn derivatives(&self, values: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&self.plant.derivative(&self.state.to_array(), applied_torque(values)));
    }

    fn nominals(&self, nominals: &mut [f64]) {
        nominals.copy_from_slice(&self.plant.state_scale());
    }

    /// Rows q, qdot, z, T_f, q_meas, qddot, zdot; columns q, qdot, z, u, T_load. The state rows
    /// are identities; T_f = sigma0*z + sigma1*zdot (eq. 5) takes the zdot row; q_meas follows q
    /// with an ideal sensor and is piecewise constant (derivative 0) with an encoder.
    fn jacobian(&self, values: &[f64]) -> Vec<f64> {
        let (state_jacobian, torque_column) = self.plant.jacobian(&self.state.to_array(), applied_torque(values));
        let derivative_row = |i: usize| [0, 1, 2].map(|j| state_jacobian[(i, j)]).into_iter().chain([torque_column[i]; 2]);
        let sigma0 = self.plant.friction.stiffness;
        let sigma1 = self.plant.friction.damping;
        let friction_row = derivative_row(2).enumerate().map(|(j, d)| sigma1 * d + if j == 2 { sigma0 } else { 0.0 });
        let measured = if self.encoder_counts == 0 { 1.0 } else { 0.0 };
        let mut rows: Vec<f64> = Vec::with_capacity(35);
        rows.extend([1.0, 0.0, 0.0, 0.0, 0.0]);
        rows.extend([0.0, 1.0, 0.0, 0.0, 0.0]);
        rows.extend([0.0, 0.0, 1.0, 0.0, 0.0]);
        rows.extend(friction_row);
        rows.extend([measured, 0.0, 0.0, 0.0, 0.0]);
        rows.extend(derivative_row(1));
        rows.extend(derivative_row(2));
        rows
    }
}
