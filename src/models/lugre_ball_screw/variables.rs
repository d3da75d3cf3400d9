//! LuGreBallScrew variables: the public contract of `docs/interface.md`, declared once.
//! `build.rs` includes this file to render modelDescription.xml.

use crate::variables::{ModelInfo, StudyCase, STUDY_EXPERIMENT};

// The rows name each other through `vr`, which the declaration below generates.

crate::declare_variables! {
    typed: super::PlantParameters;
    u: Real, Input, Continuous => .unit("N.m").start(0.0)
        .description("Motor torque on the screw shaft");
    T_load: Real, Input, Continuous => .unit("N.m").start(0.0)
        .description("External torque, adds to u");
    q: Real, Output, Continuous => .unit("rad").depends_on(&[vr::q]).initial_depends_on(&[vr::q0])
        .description("Shaft position");
    qdot: Real, Output, Continuous => .unit("rad/s").derivative_of(vr::q).depends_on(&[vr::qdot]).initial_depends_on(&[vr::qdot0])
        .description("Shaft velocity; also der(q), the first state derivative of Model Exchange");
    z: Real, Output, Continuous => .unit("rad").depends_on(&[vr::z]).initial_depends_on(&[vr::z0])
        .description("LuGre bristle deflection, the hidden friction state (eq. 2)");
    T_f: Real, Output, Continuous => .unit("N.m").depends_on(&[vr::qdot, vr::z])
        .initial_depends_on(&[vr::sigma0, vr::sigma1, vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::qdot0, vr::z0])
        .description("LuGre friction torque sigma0*z + sigma1*zdot (eq. 5; viscous part excluded)");
    q_meas: Real, Output, Continuous => .unit("rad").depends_on(&[vr::q]).initial_depends_on(&[vr::q0, vr::encoder_counts])
        .description("Encoder reading: q quantised to 2*pi/encoder_counts; equals q when encoder_counts = 0");
    J: Real, Parameter, Fixed -> shaft.inertia => .unit("kg.m2").start(0.246) .description("Inertia of the shaft (> 0)");
    sigma0: Real, Parameter, Tunable -> shaft.friction.stiffness => .unit("N.m/rad").start(86.4) .description("Bristle stiffness (> 0)");
    sigma1: Real, Parameter, Tunable -> shaft.friction.damping => .unit("N.m.s/rad").start(4.7) .description("Bristle damping (>= 0)");
    sigma2: Real, Parameter, Tunable -> shaft.friction.viscous => .unit("N.m.s/rad").start(0.05)
        .description("Viscous friction (>= 0; not in the paper's Table 1)");
    T_c: Real, Parameter, Tunable -> shaft.friction.coulomb => .unit("N.m").start(0.088) .description("Coulomb friction (0 < T_c <= T_s)");
    T_s: Real, Parameter, Tunable -> shaft.friction.stiction => .unit("N.m").start(0.11) .description("Stiction level (>= T_c)");
    qdot_s: Real, Parameter, Tunable -> shaft.friction.stribeck_velocity => .unit("rad/s").start(0.056) .description("Stribeck velocity (> 0)");
    stribeck_exponent: Real, Parameter, Tunable -> shaft.friction.stribeck_exponent => .unit("1").start(2.0)
        .description("Exponent i of eq. 4 (> 0)");
    q0: Real, Parameter, Fixed -> initial.position => .unit("rad").start(0.0) .description("Initial position");
    qdot0: Real, Parameter, Fixed -> initial.velocity => .unit("rad/s").start(0.0) .description("Initial velocity");
    z0: Real, Parameter, Fixed -> initial.bristle_deflection => .unit("rad").start(0.0) .description("Initial bristle deflection");
    encoder_counts: Integer, Parameter, Fixed -> encoder_counts => .start(0.0) .description("Encoder counts per revolution, 0 = ideal sensor (>= 0)");
    integrator_tolerance: Real, Parameter, Fixed -> integrator_tolerance => .unit("1").start(1e-10)
        .description("Local error tolerance of the adaptive integrator (Dormand-Prince 5(4), switching to the L-stable Rosenbrock ROS4 where the bristles are stiff), relative to the state scale (0 < tol <= 1e-3); not in the contract v1");
    // Appended after the contract's variables, so that their value references stay as they were.
    qddot: Real, Local, Continuous => .unit("rad/s2").derivative_of(vr::qdot).depends_on(&[vr::u, vr::T_load, vr::qdot, vr::z])
        .initial_depends_on(&[vr::J, vr::sigma0, vr::sigma1, vr::sigma2, vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::qdot0, vr::z0])
        .description("Shaft acceleration der(qdot) (eq. 1), a state derivative of Model Exchange");
    zdot: Real, Local, Continuous => .unit("rad/s").derivative_of(vr::z).depends_on(&[vr::qdot, vr::z])
        .initial_depends_on(&[vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::qdot0, vr::z0])
        .description("Bristle deflection rate der(z) (eq. 2), a state derivative of Model Exchange");
}

/// Case 2 of the paper's study (docs/paper-notes.md 7): the friction torques doubled (g = T_s/sigma0
/// unchanged), the controller keeping its nominal values. Read by `plant::cases`, the SSP builder
/// and, through the description's annotation, the Python package.
pub const CASE2: StudyCase =
    StudyCase { name: "case2", factor: 2.0, parameters: &[vr::T_c, vr::T_s, vr::sigma0, vr::sigma1, vr::sigma2] };

pub const INFO: ModelInfo = ModelInfo {
    model_identifier: "LuGreBallScrew",
    model_name: "LuGreBallScrew",
    description: "Ball-screw servo shaft with LuGre dynamic friction (eqs. 1-5 of the paper)",
    variables: VARIABLES,
    model_exchange: true,
    default_experiment: STUDY_EXPERIMENT,
    study_cases: &[CASE2],
};

/// The plant's interface on a model that does nothing: the floor of a master's call overhead.
pub const INERT_INFO: ModelInfo =
    INFO.inert("InertPlant", "LuGreBallScrew's variables on a model that computes nothing (benchmark floor)");
