//! LuGreBallScrew variables: the public contract of `docs/interface.md`, declared once.
//! `build.rs` includes this file to render modelDescription.xml.

use crate::variables::ModelInfo;

// The rows name each other through `vr`, which the declaration below generates.

crate::declare_variables! {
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
    J: Real, Parameter, Fixed => .unit("kg.m2").start(0.246)
        .description("Inertia of the shaft (> 0)");
    sigma0: Real, Parameter, Tunable => .unit("N.m/rad").start(86.4)
        .description("Bristle stiffness (> 0)");
    sigma1: Real, Parameter, Tunable => .unit("N.m.s/rad").start(4.7)
        .description("Bristle damping (>= 0)");
    sigma2: Real, Parameter, Tunable => .unit("N.m.s/rad").start(0.05)
        .description("Viscous friction (>= 0; not in the paper's Table 1)");
    T_c: Real, Parameter, Tunable => .unit("N.m").start(0.088)
        .description("Coulomb friction (0 < T_c <= T_s)");
    T_s: Real, Parameter, Tunable => .unit("N.m").start(0.11)
        .description("Stiction level (>= T_c)");
    qdot_s: Real, Parameter, Tunable => .unit("rad/s").start(0.056)
        .description("Stribeck velocity (> 0)");
    stribeck_exponent: Real, Parameter, Tunable => .unit("1").start(2.0)
        .description("Exponent i of eq. 4 (> 0)");
    q0: Real, Parameter, Fixed => .unit("rad").start(0.0)
        .description("Initial position");
    qdot0: Real, Parameter, Fixed => .unit("rad/s").start(0.0)
        .description("Initial velocity");
    z0: Real, Parameter, Fixed => .unit("rad").start(0.0)
        .description("Initial bristle deflection");
    encoder_counts: Integer, Parameter, Fixed => .start(0.0)
        .description("Encoder counts per revolution, 0 = ideal sensor (>= 0)");
    integrator_tolerance: Real, Parameter, Fixed => .unit("1").start(1e-10)
        .description("Local error tolerance of the adaptive integrator (Dormand-Prince 5(4), switching to the L-stable Rosenbrock ROS4 where the bristles are stiff), relative to the state scale (0 < tol <= 1e-3); not in the contract v1");
    // Appended after the contract's variables, so that their value references stay as they were.
    qddot: Real, Local, Continuous => .unit("rad/s2").derivative_of(vr::qdot).depends_on(&[vr::u, vr::T_load, vr::qdot, vr::z])
        .initial_depends_on(&[vr::J, vr::sigma0, vr::sigma1, vr::sigma2, vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::qdot0, vr::z0])
        .description("Shaft acceleration der(qdot) (eq. 1), a state derivative of Model Exchange");
    zdot: Real, Local, Continuous => .unit("rad/s").derivative_of(vr::z).depends_on(&[vr::qdot, vr::z])
        .initial_depends_on(&[vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::qdot0, vr::z0])
        .description("Bristle deflection rate der(z) (eq. 2), a state derivative of Model Exchange");
}

pub const INFO: ModelInfo = ModelInfo {
    model_identifier: "LuGreBallScrew",
    model_name: "LuGreBallScrew",
    description: "Ball-screw servo shaft with LuGre dynamic friction (eqs. 1-5 of the paper)",
    variables: VARIABLES,
    model_exchange: true,
};

/// The plant's interface on a model that does nothing: the floor of a master's call overhead.
pub const INERT_INFO: ModelInfo =
    INFO.inert("InertPlant", "LuGreBallScrew's variables on a model that computes nothing (benchmark floor)");
