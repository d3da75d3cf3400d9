//! FrictionController variables: the public contract of `docs/interface.md`, declared once.
//! `build.rs` includes this file to render modelDescription.xml.

use crate::models::lugre_ball_screw as plant;
use crate::variables::{ModelInfo, STUDY_EXPERIMENT};

// The rows name each other through `vr`, which the declaration below generates. The nominal model
// (J and the LuGre parameters) starts at the plant's declared values: the paper's plant.

/// Every input: the law is evaluated from the measurement and the reference at a sample instant.
const ALL_INPUTS: &[u32] = &[vr::q, vr::qdot, vr::q_ref, vr::qdot_ref, vr::qddot_ref];
/// What e, edot and s are made of (the reference acceleration enters u only).
const TRACKING_INPUTS: &[u32] = &[vr::q, vr::qdot, vr::q_ref, vr::qdot_ref];
/// Parameters of the friction estimate Phi(qdot)*z_hat at the first instant.
const OBSERVER_PARAMETERS: &[u32] =
    &[vr::reference, vr::J, vr::sigma0, vr::sigma1, vr::T_c, vr::T_s, vr::qdot_s, vr::stribeck_exponent, vr::c1, vr::k1];
/// Parameters the first command depends on (the integral of e, w and U_hat start at 0).
const LAW_PARAMETERS: &[u32] = &[
    vr::mode, vr::reference, vr::J, vr::sigma0, vr::sigma1, vr::sigma2, vr::T_c, vr::T_s, vr::qdot_s,
    vr::stribeck_exponent, vr::c1, vr::c2, vr::beta, vr::k1, vr::u_max, vr::rfnn_e_scale,
    vr::rfnn_edot_scale, vr::rfnn_seed,
];

crate::declare_variables! {
    typed: super::ControllerSettings;
    q: Real, Input, Continuous => .unit("rad").start(0.0)
        .description("Measured position");
    qdot: Real, Input, Continuous => .unit("rad/s").start(0.0)
        .description("Measured velocity");
    q_ref: Real, Input, Continuous => .unit("rad").start(0.0)
        .description("External reference position, used when reference = 0");
    qdot_ref: Real, Input, Continuous => .unit("rad/s").start(0.0)
        .description("External reference velocity, used when reference = 0");
    qddot_ref: Real, Input, Continuous => .unit("rad/s2").start(0.0)
        .description("External reference acceleration, used when reference = 0");
    u: Real, Output, Discrete => .unit("N.m").depends_on(ALL_INPUTS).initial_depends_on(LAW_PARAMETERS)
        .description("Torque command, saturated to +-u_max; computed at each sample instant and held in between");
    q_d: Real, Output, Discrete => .unit("rad").depends_on(&[vr::q_ref]).initial_depends_on(&[vr::reference])
        .description("Reference position in use");
    e: Real, Output, Discrete => .unit("rad").depends_on(&[vr::q, vr::q_ref]).initial_depends_on(&[vr::reference])
        .description("Tracking error q_d - q (eq. 10)");
    s: Real, Output, Discrete => .unit("rad/s").depends_on(TRACKING_INPUTS).initial_depends_on(&[vr::reference, vr::c1])
        .description("Sliding variable edot + c1*e + c2*integral(e) (eq. 9)");
    z_hat: Real, Output, Discrete => .unit("rad").depends_on(TRACKING_INPUTS).initial_depends_on(&[vr::reference, vr::J, vr::sigma1, vr::k1, vr::c1])
        .description("Observer estimate of the bristle deflection z (eqs. 37-38)");
    T_z_hat: Real, Output, Discrete => .unit("N.m").depends_on(TRACKING_INPUTS)
        .initial_depends_on(OBSERVER_PARAMETERS)
        .description("Estimated friction torque Phi(qdot)*z_hat (eq. 20)");
    T_d_hat: Real, Output, Discrete => .unit("N.m").depends_on(TRACKING_INPUTS)
        .initial_depends_on(&[vr::mode, vr::reference, vr::rfnn_e_scale, vr::rfnn_edot_scale, vr::rfnn_seed])
        .description("RFNN estimate of the lumped friction uncertainty (eqs. 21-28)");
    U_hat: Real, Output, Discrete => .unit("N.m")
        .description("Adaptive estimate of the RFNN approximation error (eq. 41); modes 2 and 5");
    mode: Integer, Parameter, Fixed -> law.mode => .codes(&["SMC", "SOB", "SOB+RFNR", "SMC+DOB", "PID", "SOB+map"]).start(2.0)
        .description("0 = SMC (eq. 11 without the friction term), 1 = SOB (eq. 20 without T_d_hat), 2 = SOB+RFNR (eq. 34), 3 = SMC + disturbance observer, 4 = PID with velocity and acceleration feedforward, 5 = SOB + friction map learned over the desired velocity");
    reference: Integer, Parameter, Fixed -> law.reference => .codes(&["external inputs", "paper profile"]).start(1.0)
        .description("0 = external inputs q_ref, qdot_ref, qddot_ref; 1 = paper profile 0.2*(1-exp(-2*pi*0.3*t))*sin(2*pi*0.05*t)");
    sample_period: Real, Parameter, Fixed -> law.sample_period => .unit("s").start(STUDY_EXPERIMENT.step_size)
        .description("Controller sampling period (> 0)");
    J: Real, Parameter, Fixed -> law.nominal.inertia => .unit_and_start_of(plant::VARIABLES, plant::vr::J)
        .description("Nominal inertia used by the controller (> 0)");
    sigma0: Real, Parameter, Fixed -> law.nominal.friction.stiffness => .unit_and_start_of(plant::VARIABLES, plant::vr::sigma0)
        .description("Nominal bristle stiffness (> 0)");
    sigma1: Real, Parameter, Fixed -> law.nominal.friction.damping => .unit_and_start_of(plant::VARIABLES, plant::vr::sigma1)
        .description("Nominal bristle damping (> 0: the observer divides by it)");
    sigma2: Real, Parameter, Fixed -> law.nominal.friction.viscous => .unit_and_start_of(plant::VARIABLES, plant::vr::sigma2)
        .description("Nominal viscous friction (>= 0)");
    T_c: Real, Parameter, Fixed -> law.nominal.friction.coulomb => .unit_and_start_of(plant::VARIABLES, plant::vr::T_c)
        .description("Nominal Coulomb friction (0 < T_c <= T_s)");
    T_s: Real, Parameter, Fixed -> law.nominal.friction.stiction => .unit_and_start_of(plant::VARIABLES, plant::vr::T_s)
        .description("Nominal stiction level (>= T_c)");
    qdot_s: Real, Parameter, Fixed -> law.nominal.friction.stribeck_velocity => .unit_and_start_of(plant::VARIABLES, plant::vr::qdot_s)
        .description("Nominal Stribeck velocity (> 0)");
    stribeck_exponent: Real, Parameter, Fixed -> law.nominal.friction.stribeck_exponent => .unit_and_start_of(plant::VARIABLES, plant::vr::stribeck_exponent)
        .description("Nominal exponent i of eq. 4 (> 0)");
    c1: Real, Parameter, Tunable -> law.c1 => .unit("1/s").start(2.0)
        .description("Sliding surface gain (> 0)");
    c2: Real, Parameter, Tunable -> law.c2 => .unit("1/s2").start(1.0)
        .description("Sliding surface integral gain (>= 0)");
    beta: Real, Parameter, Tunable -> law.beta => .unit("N.m.s/rad").start(60.0)
        .description("Reaching gain (> 0; about [35, 120] works at a 4 ms sample)");
    k1: Real, Parameter, Tunable -> law.k1 => .unit("1").start(0.0)
        .description("Observer gain of eq. 37 (>= 0)");
    eta: Real, Parameter, Tunable -> law.eta => .unit("N.m/rad").start(2000.0)
        .description("Adaptation gain of eq. 41 (>= 0)");
    u_max: Real, Parameter, Tunable -> law.u_max => .unit("N.m").start(3.0)
        .description("Actuator saturation (> 0)");
    rfnn_e_scale: Real, Parameter, Fixed -> law.rfnn_e_scale => .unit("rad").start(1e-3)
        .description("RFNN input normalisation of e (> 0)");
    rfnn_edot_scale: Real, Parameter, Fixed -> law.rfnn_edot_scale => .unit("rad/s").start(1e-2)
        .description("RFNN input normalisation of edot (> 0)");
    rfnn_lr_w: Real, Parameter, Tunable -> law.rfnn_lr_w => .unit("1").start(1e4)
        .description("RFNN learning rate of the output weights, per second (>= 0)");
    rfnn_lr_m: Real, Parameter, Tunable -> law.rfnn_lr_m => .unit("1").start(1.0)
        .description("RFNN learning rate of the membership centres, per second (>= 0)");
    rfnn_lr_sigma: Real, Parameter, Tunable -> law.rfnn_lr_sigma => .unit("1").start(1.0)
        .description("RFNN learning rate of the membership widths, per second (>= 0)");
    rfnn_lr_r: Real, Parameter, Tunable -> law.rfnn_lr_r => .unit("1").start(1.0)
        .description("RFNN learning rate of the recurrent weights, per second (>= 0)");
    rfnn_seed: Integer, Parameter, Fixed -> law.rfnn_seed => .start(0.0)
        .description("Seed of the RFNN initialisation");
    rfnn_learning_signal: Integer, Parameter, Fixed -> law.rfnn_learning_signal => .codes(&["e", "s"]).start(0.0)
        .description("Output error delta of the RFNN learning law: 0 = e (gradient of e^2/2, eq. 29), 1 = s; not in the contract v1");
    computation_delay: Integer, Parameter, Fixed -> law.computation_delay => .codes(&["none, direct feedthrough", "one sample, predicted"]).start(0.0).min(0.0).max(1.0)
        .description("0 = u at t_k from the inputs set at t_k (direct feedthrough); 1 = u served on [t_k, t_k+1) computed at t_k-1 from the inputs set then, at the plant state predicted one sample ahead: no direct feedthrough, the same trajectory in Gauss-Seidel and Jacobi masters");
    dob_bandwidth: Real, Parameter, Fixed -> law.dob_bandwidth => .unit("rad/s").start(200.0)
        .description("Mode 3: bandwidth of the disturbance observer's low-pass filter (> 0)");
    pid_kp: Real, Parameter, Fixed -> law.pid.kp => .unit("N.m/rad").start(5682.0)
        .description("Mode 4: proportional gain (>= 0); default: triple pole at 87.7 rad/s on the nominal rigid body");
    pid_ki: Real, Parameter, Fixed -> law.pid.ki => .unit("N.m/(rad.s)").start(1.662e5)
        .description("Mode 4: integral gain (>= 0)");
    pid_kd: Real, Parameter, Fixed -> law.pid.kd => .unit("N.m.s/rad").start(60.0)
        .description("Mode 4: derivative gain (>= 0)");
    map_velocity_range: Real, Parameter, Fixed -> law.map.velocity_range => .unit("rad/s").start(0.075)
        .description("Mode 5: desired speed of the friction map's last node (> 0)");
    map_rate: Real, Parameter, Fixed -> law.map.rate => .unit("1/s").start(50.0)
        .description("Mode 5: learning rate from U_hat of the friction map's nodes and of its scale of the nominal friction along the desired motion (>= 0)");
    map_leakage: Real, Parameter, Fixed -> law.map.leakage => .unit("1/s").start(2.0)
        .description("Mode 5: leakage of the friction map's nodes, and of its scale below the first node's speed (>= 0)");
    T_dob: Real, Output, Discrete => .unit("N.m").depends_on(TRACKING_INPUTS)
        .description("Mode 3: disturbance observer estimate of every torque the nominal rigid body misses");
    T_map: Real, Output, Discrete => .unit("N.m").depends_on(&[vr::qdot_ref, vr::qddot_ref])
        .description("Mode 5: learned friction map F_dir(qdot_d) + theta*T_nom, T_nom the nominal LuGre friction along the desired motion");
    velocity_source: Integer, Parameter, Fixed -> law.velocity_source => .codes(&["qdot input", "backward difference of q", "observer"]).start(0.0).min(0.0).max(2.0)
        .description("Velocity used by the law and every estimator: 0 = the qdot input; 1 = backward difference (q_k - q_k-1)/h of the q input (0 at the first sample); 2 = observer on the nominal rigid body fed the applied u and the LuGre friction estimate T_z_hat (modes 1, 2, 5) plus the RFNN's T_d_hat (mode 2), each clamped to +-2*T_s, corrected by the q input. With 1 and 2 the qdot input is ignored");
    velocity_observer_bandwidth: Real, Parameter, Fixed -> law.velocity_observer_bandwidth => .unit("rad/s").start(50.0)
        .description("velocity_source = 2: the observer's triple pole (> 0)");
    qdot_hat: Real, Output, Discrete => .unit("rad/s").depends_on(&[vr::q, vr::qdot])
        .description("Velocity the law used: the qdot input (velocity_source = 0) or its estimate");
    q_encoder_counts: Integer, Parameter, Fixed -> law.q_encoder_counts => .start(0.0).min(0.0)
        .description("Counts per revolution of the encoder whose reading is the q input, a counter that truncates (q = N*2*pi/q_encoder_counts for a shaft within count N, as the plant's q_meas with its encoder_counts): the controller uses the middle of the count, q + pi/q_encoder_counts, which removes the reading's mean error of half a count; 0 = the q input is used as it is; contract v3");
    bandwidth_cap: Integer, Parameter, Fixed -> law.bandwidth_cap => .codes(&["the gains as given", "capped by the sample period"]).start(1.0).min(0.0).max(1.0)
        .description("1 = the design bandwidths follow the sample period (docs/sampling.md): beta/J capped at 1/sample_period, eta, the RFNN rates and the PID and DOB gains scaled with it, the observer's Phi*s coupling capped at 0.8/sample_period, and with velocity_source = 2 the adaptation kept below 0.9x the velocity observer's bandwidth (no change at the paper's 4 ms); 0 = the gains exactly as given; contract v3");
    input_timing: Integer, Parameter, Fixed -> input_timing => .codes(&["inputs set before doStep(t, h) are the values at t", "they are the plant's values at t + h: a master that steps the plant first"]).start(0.0).min(0.0).max(1.0)
        .description("0 = the inputs set before doStep(t, h) are the values at t (the standard); 1 = they are the plant's values at t + h (a master that steps the plant first and passes its end-of-step outputs): the sample of that doStep's end is taken from them and its u serves [t + h, t + 2h); the inputs at the start time are those set before the first doStep; contract v3");
}

pub const INFO: ModelInfo = ModelInfo {
    model_identifier: "FrictionController",
    model_name: "FrictionController",
    description: "Sliding-mode friction compensation with a robust friction state observer, RFNN estimator and adaptive error estimator (SMC, SOB, SOB+RFNR)",
    variables: VARIABLES,
    model_exchange: false,
    default_experiment: STUDY_EXPERIMENT,
    study_cases: &[],
};

/// The controller's interface on a model that does nothing: the floor of a master's call overhead.
pub const INERT_INFO: ModelInfo =
    INFO.inert("InertController", "FrictionController's variables on a model that computes nothing (benchmark floor)");
