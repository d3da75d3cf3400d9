//! The Model Exchange layer of LuGreBallScrew, exercised directly (no fmpy): the
//! `ContinuousModel` implementation and the FMI 2.0 / 3.0 Model Exchange functions over it.
//!
//! - the state derivatives are the plant's right-hand side (eqs. 1, 2), bit for bit;
//! - the Jacobian behind the directional derivatives agrees with central differences of the
//!   derivatives (and of T_f) at stick, slip and reversal;
//! - the CS doStep equals integrating the ME derivatives with a tight independent integrator
//!   (fixed-step RK4 at 1 us through `set_continuous_states` / `derivatives`);
//! - continuous states and FMU states round-trip, through the trait and the C functions.
//!
//! Run with `--nocapture` to see the measured gaps.

use std::ffi::{c_void, CString};
use std::f64::consts::PI;

use frictionfmu::fmi2::functions as f2;
use frictionfmu::fmi2::model_exchange as me2;
use frictionfmu::fmi2::types::*;
use frictionfmu::fmi3::functions as f3;
use frictionfmu::fmi3::model_exchange as me3;
use frictionfmu::fmi3::types::*;
use frictionfmu::instance::model_exchange::{DirectionalArrays, StateVector};
use frictionfmu::plant::lugre::LuGreParams;
use frictionfmu::model::{ContinuousModel, Model, Warn};
use frictionfmu::models::lugre_ball_screw::{Var, VARIABLES};
use frictionfmu::models::LuGreBallScrew;
use frictionfmu::plant::BallScrew;

struct NoWarnings;
impl Warn for NoWarnings {
    fn warn(&mut self, topic: u32, message: &str) {
        panic!("unexpected warning {topic}: {message}");
    }
}

/// The values array at the description's start values, with `changes` applied.
fn values(changes: &[(Var, f64)]) -> Vec<f64> {
    let mut values: Vec<f64> = VARIABLES.iter().map(|v| v.start.unwrap_or(0.0)).collect();
    for &(var, x) in changes {
        values[var.index()] = x;
    }
    values
}

fn model(values: &[f64]) -> LuGreBallScrew {
    LuGreBallScrew::new(values, 0.0).expect("valid parameters")
}

fn derivatives(model: &mut LuGreBallScrew, values: &[f64], x: [f64; 3]) -> [f64; 3] {
    model.set_continuous_states(&x);
    let mut dx = [0.0; 3];
    model.derivatives(values, &mut dx);
    dx
}

/// T_s/sigma0 of the paper set (the FMU's defaults): the largest bristle deflection at rest.
fn g0() -> f64 {
    LuGreParams::paper().stiction / LuGreParams::paper().stiffness
}

/// (name, state [q, qdot, z], u): stick at v = 0, slip slow and fast, a reversal (v < 0, z > 0),
/// and a round-off velocity next to stick.
fn points() -> [(&'static str, [f64; 3], f64); 6] {
    let g0 = g0();
    [
        ("stick, v = 0", [0.1, 0.0, 0.5 * g0], 0.05),
        ("stick, v = 0, z < 0", [-0.4, 0.0, -0.9 * g0], -0.02),
        ("slip, v = 0.05", [0.3, 0.05, 0.9 * g0], 0.07),
        ("slip, v = 0.5", [0.3, 0.5, 0.8 * g0], 0.2),
        ("reversal, v = -0.02, z > 0", [0.2, -0.02, 0.7 * g0], -0.1),
        ("near stick, v = 1e-7", [0.0, 1e-7, 0.2 * g0], 0.0),
    ]
}

#[test]
fn derivatives_are_the_plant_right_hand_side() {
    for (params, case) in [(LuGreParams::paper(), "paper"), (LuGreParams::paper().doubled(), "case 2")] {
        let p = params;
        let v = values(&[
            (Var::sigma0, p.stiffness),
            (Var::sigma1, p.damping),
            (Var::sigma2, p.viscous),
            (Var::T_c, p.coulomb),
            (Var::T_s, p.stiction),
        ]);
        let j = BallScrew::paper().inertia;
        let plant = BallScrew { inertia: j, friction: p };
        let mut m = model(&v);
        for (name, x, u) in points() {
            for t_load in [0.0, 0.013] {
                let mut v = v.clone();
                v[Var::u.index()] = u;
                v[Var::T_load.index()] = t_load;
                let dx = derivatives(&mut m, &v, x);
                // Bit for bit the function CS integrates, with the inputs summed.
                assert_eq!(dx, plant.derivative(&x, u + t_load), "{case} {name}");
                // And eqs. 1, 2 written out here: zdot = v - |v|/g(v)*z, J*qddot = u + T_load - sigma2*v - T_f.
                let [_, qdot, z] = x;
                let g = (p.coulomb + (p.stiction - p.coulomb) * (-(qdot.abs() / p.stribeck_velocity).powi(2)).exp()) / p.stiffness;
                let zdot = qdot - qdot.abs() / g * z;
                let qddot = (u + t_load - p.viscous * qdot - p.stiffness * z - p.damping * zdot) / j;
                // Round-off relative to the terms' sizes (zdot cancels in slip).
                let zdot_terms = qdot.abs() + (qdot / g * z).abs();
                let qddot_terms = ((u + t_load).abs() + (p.viscous * qdot).abs() + (p.stiffness * z).abs() + (p.damping * zdot).abs()) / j;
                let close = |a: f64, b: f64, terms: f64| (a - b).abs() <= 1e-14 * terms;
                assert!(
                    dx[0] == qdot && close(dx[1], qddot, qddot_terms) && close(dx[2], zdot, zdot_terms),
                    "{case} {name}: {dx:?} vs {:?}",
                    [qdot, qddot, zdot]
                );
            }
        }
    }
}

#[test]
fn derivatives_follow_the_states_set_and_nothing_else() {
    // The derivatives depend on the states set last and on the inputs, not on history: the same
    // state set again after another gives the same bits.
    let v = values(&[(Var::u, 0.07)]);
    let mut m = model(&v);
    let first = derivatives(&mut m, &v, points()[2].1);
    derivatives(&mut m, &v, points()[3].1);
    assert_eq!(derivatives(&mut m, &v, points()[2].1), first);
}

/// Row names of `ContinuousModel::jacobian` (JACOBIAN_UNKNOWNS) and column names (JACOBIAN_KNOWNS).
const ROWS: [Var; 7] = [Var::q, Var::qdot, Var::z, Var::T_f, Var::q_meas, Var::qddot, Var::zdot];
const COLUMNS: [Var; 5] = [Var::q, Var::qdot, Var::z, Var::u, Var::T_load];

/// Every unknown of the Jacobian at state `x` with `values`: [q, qdot, z, T_f, q_meas, qddot, zdot].
fn unknowns(m: &mut LuGreBallScrew, values: &[f64], x: [f64; 3]) -> [f64; 7] {
    let mut values = values.to_vec();
    let dx = derivatives(m, &values, x);
    m.calculate_outputs(&mut values).unwrap();
    let get = |var: Var| values[var.index()];
    [get(Var::q), get(Var::qdot), get(Var::z), get(Var::T_f), get(Var::q_meas), dx[1], dx[2]]
}

#[test]
fn jacobian_tables_name_the_rows_and_columns() {
    assert_eq!(LuGreBallScrew::JACOBIAN_UNKNOWNS, ROWS.map(|v| v as u32));
    assert_eq!(LuGreBallScrew::JACOBIAN_KNOWNS, COLUMNS.map(|v| v as u32));
}

#[test]
fn jacobian_matches_central_differences_at_stick_slip_and_reversal() {
    for encoder_counts in [0.0, 4096.0] {
        let v0 = values(&[(Var::encoder_counts, encoder_counts)]);
        let mut m = model(&v0);
        for (name, x, u) in points() {
            let mut v = v0.clone();
            v[Var::u.index()] = u;
            m.set_continuous_states(&x);
            let jacobian = m.jacobian(&v);
            assert_eq!(jacobian.len(), ROWS.len() * COLUMNS.len());
            let knowns = [x[0], x[1], x[2], u, 0.0];
            let mut worst: f64 = 0.0;
            for (j, _) in COLUMNS.iter().enumerate() {
                // Steps on the smooth side of the |v| kink, except at v = 0 itself, where the
                // FMU takes the mean of the one-sided slopes: what a central difference across 0 gives.
                let delta = if j == 1 && x[1] != 0.0 { 1e-4 * x[1].abs() } else if j == 1 { 1e-9 } else { 1e-6 * (1e-3 + knowns[j].abs()) };
                let mut at = |sign: f64| {
                    let mut k = knowns;
                    k[j] += sign * delta;
                    let mut v = v.clone();
                    v[Var::u.index()] = k[3];
                    v[Var::T_load.index()] = k[4];
                    unknowns(&mut m, &v, [k[0], k[1], k[2]])
                };
                let (plus, minus) = (at(1.0), at(-1.0));
                for (i, row) in ROWS.iter().enumerate() {
                    if *row == Var::q_meas && encoder_counts != 0.0 {
                        // Piecewise constant: slope 0 (a difference may straddle a count).
                        assert_eq!(jacobian[i * COLUMNS.len() + j], 0.0, "{name}: d q_meas / d {:?}", COLUMNS[j]);
                        continue;
                    }
                    let numeric = (plus[i] - minus[i]) / (2.0 * delta);
                    // Relative to the row's size (its largest entry), as entries may be 0.
                    let analytic_row = &jacobian[i * COLUMNS.len()..(i + 1) * COLUMNS.len()];
                    let scale = analytic_row.iter().fold(1e-12_f64, |a, b| a.max(b.abs()));
                    worst = worst.max((jacobian[i * COLUMNS.len() + j] - numeric).abs() / scale);
                }
            }
            println!("encoder {encoder_counts} {name}: max relative gap Jacobian vs central differences = {worst:.2e}");
            assert!(worst < 1e-8, "{name}: {worst:e}");
        }
    }
}

/// The sine (stick, slip, reversals) and two-tone torque profiles of the Python tests.
fn profile(name: &str, t: f64) -> f64 {
    match name {
        "sin0.1Hz" => 0.15 * (2.0 * PI * 0.1 * t).sin(),
        _ => 0.12 * (2.0 * PI * 0.05 * t).sin() + 0.03 * (2.0 * PI * 0.37 * t).sin(),
    }
}

/// One classic RK4 step of the ME derivatives, every stage through `set_continuous_states`.
fn rk4_step_me(m: &mut LuGreBallScrew, values: &[f64], x: &mut [f64; 3], h: f64) {
    let offset = |x: &[f64; 3], k: &[f64; 3], a: f64| [0, 1, 2].map(|i| x[i] + a * h * k[i]);
    let k1 = derivatives(m, values, *x);
    let k2 = derivatives(m, values, offset(x, &k1, 0.5));
    let k3 = derivatives(m, values, offset(x, &k2, 0.5));
    let k4 = derivatives(m, values, offset(x, &k3, 1.0));
    for i in 0..3 {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[test]
fn cs_do_step_equals_integrating_the_me_derivatives() {
    const H: f64 = frictionfmu::models::lugre_ball_screw::INFO.default_experiment.step_size;
    const CALLS: usize = 5000; // 20 s
    const SUBSTEPS: usize = 4000; // 1 us
    for name in ["sin0.1Hz", "two-tone"] {
        let mut v = values(&[]);
        let mut cs = model(&v);
        let mut me = model(&v);
        let mut x = [0.0; 3];
        let (mut worst, mut max_q): (f64, f64) = (0.0, 0.0);
        for k in 0..CALLS {
            let t = k as f64 * H;
            v[Var::u.index()] = profile(name, t);
            cs.do_step(&v, t, H, &mut NoWarnings).unwrap();
            for _ in 0..SUBSTEPS {
                rk4_step_me(&mut me, &v, &mut x, H / SUBSTEPS as f64);
            }
            let mut state = [0.0; 3];
            cs.continuous_states(&mut state);
            worst = worst.max((state[0] - x[0]).abs());
            max_q = max_q.max(x[0].abs());
        }
        println!("{name}: max |q_CS - q_RK4(ME derivatives)| = {worst:.2e} rad over 20 s (max |q| = {max_q:.3})");
        assert!(max_q > 0.5, "the profile must move the shaft through slip");
        assert!(worst < 1e-10, "{name}: {worst:e}");
    }
}

#[test]
fn continuous_states_round_trip_through_the_model() {
    let v = values(&[(Var::q0, 0.25), (Var::qdot0, -0.01), (Var::z0, 3e-4)]);
    let mut m = model(&v);
    let mut x = [0.0; 3];
    m.continuous_states(&mut x);
    assert_eq!(x, [0.25, -0.01, 3e-4], "the initial states are q0, qdot0, z0");
    let mut nominals = [0.0; 3];
    m.nominals(&mut nominals);
    let p = LuGreParams::paper();
    assert_eq!(nominals, [1.0, p.stribeck_velocity, p.stiction / p.stiffness], "nominals are the CS error scale: [1, qdot_s, T_s/sigma0]");
    for (_, state, _) in points() {
        m.set_continuous_states(&state);
        m.continuous_states(&mut x);
        assert_eq!(x, state);
    }
    // An FMU state (save/restore) carries the continuous states set by an importer.
    m.set_continuous_states(&points()[2].1);
    let saved = m.save_state();
    m.set_continuous_states(&points()[3].1);
    m.restore_state(&saved).unwrap();
    m.continuous_states(&mut x);
    assert_eq!(x, points()[2].1);
    // The outputs are the states set.
    let mut values = v.clone();
    m.calculate_outputs(&mut values).unwrap();
    assert_eq!([values[Var::q.index()], values[Var::qdot.index()], values[Var::z.index()]], points()[2].1);
}

// --- through the C functions of FMI 2.0 and 3.0 ---------------------------------------------------

/// The calls both versions' round trips make, as plain functions of the instance that return the
/// status as its number (0 = OK, 3 = Error in both versions), so the checks are written once.
struct Calls {
    set_u: fn(*mut c_void, f64) -> i32,
    set_states: fn(*mut c_void, *const f64, usize) -> i32,
    get_vector: fn(*mut c_void, StateVector, *mut f64, usize) -> i32,
    get_fmu_state: fn(*mut c_void, &mut *mut c_void) -> i32,
    set_fmu_state: fn(*mut c_void, *mut c_void) -> i32,
    free_fmu_state: fn(*mut c_void, &mut *mut c_void) -> i32,
}

const OK: i32 = 0;
const ERROR: i32 = 3;

const FMI2: Calls = Calls {
    set_u: |c, u| unsafe { f2::set_real::<LuGreBallScrew>(c, &(Var::u as u32), 1, &u) as i32 },
    set_states: |c, x, n| unsafe { me2::set_continuous_states::<LuGreBallScrew>(c, x, n) as i32 },
    get_vector: |c, which, out, n| {
        let name = if matches!(which, StateVector::Derivatives) { "fmi2GetDerivatives" } else { "fmi2GetContinuousStates" };
        unsafe { me2::get_state_vector::<LuGreBallScrew>(c, name, which, out, n) as i32 }
    },
    get_fmu_state: |c, state| unsafe { f2::get_fmu_state::<LuGreBallScrew>(c, state) as i32 },
    set_fmu_state: |c, state| unsafe { f2::set_fmu_state::<LuGreBallScrew>(c, state) as i32 },
    free_fmu_state: |c, state| unsafe { f2::free_fmu_state::<LuGreBallScrew>(c, state) as i32 },
};

const FMI3: Calls = Calls {
    set_u: |c, u| unsafe { f3::set_float64::<LuGreBallScrew>(c, &(Var::u as u32), 1, &u, 1) as i32 },
    set_states: |c, x, n| unsafe { me3::set_continuous_states::<LuGreBallScrew>(c, x, n) as i32 },
    get_vector: |c, which, out, n| {
        let name = match which {
            StateVector::States => "fmi3GetContinuousStates",
            StateVector::Derivatives => "fmi3GetContinuousStateDerivatives",
            StateVector::Nominals => "fmi3GetNominalsOfContinuousStates",
        };
        unsafe { me3::get_state_vector::<LuGreBallScrew>(c, name, which, out, n) as i32 }
    },
    get_fmu_state: |c, state| unsafe { f3::get_fmu_state::<LuGreBallScrew>(c, state) as i32 },
    set_fmu_state: |c, state| unsafe { f3::set_fmu_state::<LuGreBallScrew>(c, state) as i32 },
    free_fmu_state: |c, state| unsafe { f3::free_fmu_state::<LuGreBallScrew>(c, state) as i32 },
};

/// One of the state vectors, read through `calls`.
fn read(calls: &Calls, c: *mut c_void, which: StateVector) -> [f64; 3] {
    let mut out = [0.0; 3];
    assert_eq!((calls.get_vector)(c, which, out.as_mut_ptr(), 3), OK);
    out
}

/// Sets u and the states `x` of an instance in Continuous-Time Mode: the states read back are `x`
/// and the derivatives the plant's right-hand side, which it returns.
fn set_and_read_back(calls: &Calls, c: *mut c_void, u: f64, x: [f64; 3]) -> [f64; 3] {
    assert_eq!((calls.set_u)(c, u), OK);
    assert_eq!((calls.set_states)(c, x.as_ptr(), 3), OK);
    assert_eq!(read(calls, c, StateVector::States), x);
    let dx = read(calls, c, StateVector::Derivatives);
    assert_eq!(dx, BallScrew::paper().derivative(&x, u));
    dx
}

/// After [`set_and_read_back`] at (u, x): an FMU state saved, the states overwritten with `other`,
/// the state restored gives x and its derivatives back; then wrong sizes and NULLs are refused
/// and change nothing.
fn fmu_state_restores_and_bad_arrays_are_refused(calls: &Calls, c: *mut c_void, u: f64, x: [f64; 3], other: [f64; 3]) {
    let mut state: *mut c_void = std::ptr::null_mut();
    assert_eq!((calls.get_fmu_state)(c, &mut state), OK);
    assert_eq!((calls.set_states)(c, other.as_ptr(), 3), OK);
    assert_eq!((calls.set_fmu_state)(c, state), OK);
    assert_eq!(read(calls, c, StateVector::States), x);
    assert_eq!(read(calls, c, StateVector::Derivatives), BallScrew::paper().derivative(&x, u));
    assert_eq!((calls.free_fmu_state)(c, &mut state), OK);

    let mut back = [0.0; 4];
    assert_eq!((calls.set_states)(c, other.as_ptr(), 2), ERROR);
    assert_eq!((calls.set_states)(c, std::ptr::null(), 3), ERROR);
    assert_eq!((calls.get_vector)(c, StateVector::States, back.as_mut_ptr(), 4), ERROR);
    assert_eq!((calls.get_vector)(c, StateVector::States, std::ptr::null_mut(), 3), ERROR);
    assert_eq!(read(calls, c, StateVector::States), x);
}

#[test]
fn fmi2_model_exchange_functions_round_trip() {
    type M = LuGreBallScrew;
    let name = CString::new("me").unwrap();
    let guid = CString::new(M::GUID).unwrap();
    let callbacks = Fmi2CallbackFunctions::silent();
    unsafe {
        let c = f2::instantiate::<M>(name.as_ptr(), FMI2_MODEL_EXCHANGE, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(f2::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
        assert_eq!(f2::enter_initialization_mode::<M>(c), Fmi2Status::Ok);
        assert_eq!(f2::exit_initialization_mode::<M>(c), Fmi2Status::Ok);
        let mut info = std::mem::zeroed::<Fmi2EventInfo>();
        assert_eq!(me2::new_discrete_states::<M>(c, &mut info), Fmi2Status::Ok);
        assert_eq!(info.new_discrete_states_needed, FMI2_FALSE);
        assert_eq!(me2::enter_continuous_time_mode::<M>(c), Fmi2Status::Ok);
        assert_eq!(me2::set_time::<M>(c, 0.5), Fmi2Status::Ok);

        let (u, x) = (0.07, points()[2].1);
        let dx = set_and_read_back(&FMI2, c, u, x);
        // The locals qddot, zdot are the same derivatives.
        let mut locals = [0.0; 2];
        assert_eq!(f2::get_real::<M>(c, [Var::qddot as u32, Var::zdot as u32].as_ptr(), 2, locals.as_mut_ptr()), Fmi2Status::Ok);
        assert_eq!(locals, [dx[1], dx[2]]);
        // A directional derivative is the Jacobian row times the seed.
        let (jacobian, torque) = BallScrew::paper().jacobian(&x, u);
        let mut sensitivity = [0.0; 2];
        let unknown = [Var::qddot as u32, Var::zdot as u32];
        let known = [Var::qdot as u32, Var::u as u32];
        let seed = [1.0, 2.0];
        assert_eq!(me2::get_directional_derivative::<M>(c, unknown.as_ptr(), 2, known.as_ptr(), 2, seed.as_ptr(), sensitivity.as_mut_ptr()), Fmi2Status::Ok);
        assert_eq!(sensitivity, [jacobian[(1, 1)] + 2.0 * torque[1], jacobian[(2, 1)] + 2.0 * torque[2]]);
        // Event Mode and back keeps the states.
        assert_eq!(me2::enter_event_mode::<M>(c), Fmi2Status::Ok);
        assert_eq!(me2::enter_continuous_time_mode::<M>(c), Fmi2Status::Ok);

        fmu_state_restores_and_bad_arrays_are_refused(&FMI2, c, u, x, points()[4].1);
        f2::free_instance::<M>(c);
    }
}

#[test]
fn fmi3_model_exchange_functions_round_trip() {
    type M = LuGreBallScrew;
    let name = CString::new("me").unwrap();
    let token = CString::new(M::INSTANTIATION_TOKEN).unwrap();
    unsafe {
        let c = f3::instantiate_model_exchange::<M>(f3::Instantiation {
            instance_name: name.as_ptr(),
            instantiation_token: token.as_ptr(),
            logging_on: false,
            event_mode_used: true,
            n_required_intermediate_variables: 0,
            instance_environment: std::ptr::null_mut(),
            log_message: None,
        });
        assert!(!c.is_null());
        assert_eq!(f3::enter_initialization_mode::<M>(c, 0.0, false, 0.0), Fmi3Status::Ok);
        assert_eq!(f3::exit_initialization_mode::<M>(c), Fmi3Status::Ok);
        let (mut a, mut b, mut d, mut e, mut g, mut t) = (true, true, true, true, true, 1.0);
        let flags = f3::DiscreteStateFlags {
            discrete_states_need_update: &mut a,
            terminate_simulation: &mut b,
            nominals_changed: &mut d,
            values_changed: &mut e,
            next_event_time_defined: &mut g,
            next_event_time: &mut t,
        };
        assert_eq!(f3::update_discrete_states::<M>(c, flags), Fmi3Status::Ok);
        assert!(!a && !b && !g);
        assert_eq!(me3::enter_continuous_time_mode::<M>(c), Fmi3Status::Ok);

        let mut n = 0usize;
        assert_eq!(me3::get_number_of_continuous_states::<M>(c, &mut n), Fmi3Status::Ok);
        assert_eq!(n, 3);
        let (u, x) = (-0.1, points()[4].1);
        set_and_read_back(&FMI3, c, u, x);
        assert_eq!(read(&FMI3, c, StateVector::Nominals), BallScrew::paper().state_scale());

        let (jacobian, _) = BallScrew::paper().jacobian(&x, u);
        let unknown = [Var::zdot as u32];
        let known = [Var::z as u32];
        let seed = [1.0];
        let mut sensitivity = [0.0];
        let arrays = DirectionalArrays {
            unknowns: unknown.as_ptr(),
            n_unknowns: 1,
            knowns: known.as_ptr(),
            n_knowns: 1,
            seed: seed.as_ptr(),
            n_seed: 1,
            sensitivity: sensitivity.as_mut_ptr(),
            n_sensitivity: 1,
        };
        assert_eq!(me3::get_directional_derivative::<M>(c, arrays), Fmi3Status::Ok);
        assert_eq!(sensitivity[0], jacobian[(2, 2)]);

        fmu_state_restores_and_bad_arrays_are_refused(&FMI3, c, u, x, points()[0].1);
        f3::free_instance::<M>(c);
    }
}

/// Parameters each valid on their own whose integrator error scale overflows (T_s/sigma0 = inf)
/// are refused with a message, not a panic (a fuzzer found the panic, caught at the C boundary).
#[test]
fn an_overflowing_error_scale_is_refused_with_a_message() {
    let extreme = values(&[(Var::sigma0, 1e-310), (Var::T_c, 1.0), (Var::T_s, 1e10)]);
    let message = LuGreBallScrew::new(&extreme, 0.0).err().expect("refused");
    assert!(message.contains("unusable error scale") && message.contains("scale[2] = inf"), "{message}");
}
