//! FMU state save/restore and serialization through the FMI 2.0 functions, over a
//! closed loop of both models: rollbacks continue bit-identically, in the same and in
//! a fresh instance; damaged, foreign and future-version blobs are refused cleanly.

use std::ffi::{c_void, CString};

use frictionfmu::fmi2::functions as f;
use frictionfmu::fmi2::types::*;
use frictionfmu::model::Model;
use frictionfmu::models::{friction_controller, lugre_ball_screw, FrictionController, LuGreBallScrew};

struct Instance<M: Model> {
    c: Fmi2Component,
    _marker: std::marker::PhantomData<M>,
}

impl<M: Model> Instance<M> {
    fn new(start_values: &[(u32, f64)]) -> Self {
        let name = CString::new("test").unwrap();
        let guid = CString::new(M::GUID).unwrap();
        let callbacks = Fmi2CallbackFunctions::silent();
        unsafe {
            let c = f::instantiate::<M>(name.as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0);
            assert!(!c.is_null());
            assert_eq!(f::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
            assert_eq!(f::enter_initialization_mode::<M>(c), Fmi2Status::Ok);
            for &(vr, x) in start_values {
                assert_eq!(f::set_real::<M>(c, &vr, 1, &x), Fmi2Status::Ok);
            }
            assert_eq!(f::exit_initialization_mode::<M>(c), Fmi2Status::Ok);
            Instance { c, _marker: std::marker::PhantomData }
        }
    }
    fn get(&self, vr: u32) -> f64 {
        let mut x = 0.0;
        assert_eq!(unsafe { f::get_real::<M>(self.c, &vr, 1, &mut x) }, Fmi2Status::Ok);
        x
    }
    fn set(&self, vr: u32, x: f64) {
        assert_eq!(unsafe { f::set_real::<M>(self.c, &vr, 1, &x) }, Fmi2Status::Ok);
    }
    fn step(&self, t: f64, h: f64) {
        assert_eq!(f::do_step::<M>(self.c, t, h, 0), Fmi2Status::Ok);
    }
    fn save(&self) -> Fmi2FmuState {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(unsafe { f::get_fmu_state::<M>(self.c, &mut state) }, Fmi2Status::Ok);
        state
    }
    fn restore(&self, state: Fmi2FmuState) {
        assert_eq!(unsafe { f::set_fmu_state::<M>(self.c, state) }, Fmi2Status::Ok);
    }
    fn serialize(&self, state: Fmi2FmuState) -> Vec<u8> {
        let mut size = 0usize;
        unsafe {
            assert_eq!(f::serialized_fmu_state_size::<M>(self.c, state, &mut size), Fmi2Status::Ok);
            let mut bytes = vec![0u8; size];
            assert_eq!(f::serialize_fmu_state::<M>(self.c, state, bytes.as_mut_ptr() as *mut Fmi2Byte, size), Fmi2Status::Ok);
            bytes
        }
    }
    fn deserialize(&self, bytes: &[u8]) -> Result<Fmi2FmuState, Fmi2Status> {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        let status = unsafe { f::deserialize_fmu_state::<M>(self.c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut state) };
        if status == Fmi2Status::Ok { Ok(state) } else { Err(status) }
    }
    fn free_state(&self, mut state: Fmi2FmuState) {
        assert_eq!(unsafe { f::free_fmu_state::<M>(self.c, &mut state) }, Fmi2Status::Ok);
        assert!(state.is_null());
    }
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        unsafe { f::free_instance::<M>(self.c) }
    }
}

const H: f64 = friction_controller::INFO.default_experiment.step_size;
type Plant = Instance<LuGreBallScrew>;
type Controller = Instance<FrictionController>;

/// The plant values of case 2 (frictionfmu::plant::cases).
fn case2() -> Vec<(u32, f64)> {
    frictionfmu::plant::cases::plant_values(2).iter().map(|&(var, x)| (var as u32, x)).collect()
}

/// Gauss-Seidel steps k in [from, to): returns (q, u) at each step.
fn run(plant: &Plant, ctrl: &Controller, from: usize, to: usize) -> Vec<(f64, f64)> {
    use friction_controller::Var as C;
    use lugre_ball_screw::Var as P;
    (from..to)
        .map(|k| {
            let t = k as f64 * H;
            let (q, qdot) = (plant.get(P::q as u32), plant.get(P::qdot as u32));
            ctrl.set(C::q as u32, q);
            ctrl.set(C::qdot as u32, qdot);
            let u = ctrl.get(C::u as u32);
            plant.set(P::u as u32, u);
            ctrl.step(t, H);
            plant.step(t, H);
            (q, u)
        })
        .collect()
}

fn bits(trace: &[(f64, f64)]) -> Vec<(u64, u64)> {
    trace.iter().map(|(a, b)| (a.to_bits(), b.to_bits())).collect()
}

#[test]
fn rollbacks_continue_bit_identically() {
    let plant = Plant::new(&case2());
    let ctrl = Controller::new(&[]);
    run(&plant, &ctrl, 0, 1000);
    let (plant_state, ctrl_state) = (plant.save(), ctrl.save());
    let reference = bits(&run(&plant, &ctrl, 1000, 3000));
    for _ in 0..3 {
        plant.restore(plant_state);
        ctrl.restore(ctrl_state);
        assert_eq!(bits(&run(&plant, &ctrl, 1000, 3000)), reference);
    }
    // Overwriting a state in place (non-NULL *FMUstate) works too.
    let mut reused = plant_state;
    assert_eq!(unsafe { f::get_fmu_state::<LuGreBallScrew>(plant.c, &mut reused) }, Fmi2Status::Ok);
    assert_eq!(reused, plant_state);
    plant.free_state(plant_state);
    ctrl.free_state(ctrl_state);
}

#[test]
fn a_serialized_state_continues_in_a_fresh_instance() {
    let plant = Plant::new(&case2());
    let ctrl = Controller::new(&[]);
    run(&plant, &ctrl, 0, 2500);
    let (ps, cs) = (plant.save(), ctrl.save());
    let (plant_bytes, ctrl_bytes) = (plant.serialize(ps), ctrl.serialize(cs));
    let reference = bits(&run(&plant, &ctrl, 2500, 5000));

    // Fresh instances with other parameters: the state carries the values too.
    let plant2 = Plant::new(&[]);
    let ctrl2 = Controller::new(&[]);
    let ps2 = plant2.deserialize(&plant_bytes).unwrap();
    let cs2 = ctrl2.deserialize(&ctrl_bytes).unwrap();
    plant2.restore(ps2);
    ctrl2.restore(cs2);
    assert_eq!(bits(&run(&plant2, &ctrl2, 2500, 5000)), reference);
    // Serializing the deserialized state gives the same bytes.
    assert_eq!(plant2.serialize(ps2), plant_bytes);
    for (i, s) in [(&plant, ps), (&plant2, ps2)] {
        i.free_state(s);
    }
    ctrl.free_state(cs);
    ctrl2.free_state(cs2);
}

fn refused<M: Model>(instance: &Instance<M>, bytes: &[u8]) -> bool {
    instance.deserialize(bytes) == Err(Fmi2Status::Error)
}

#[test]
fn damaged_foreign_and_future_blobs_are_refused() {
    let plant = Plant::new(&[]);
    let ctrl = Controller::new(&[]);
    run(&plant, &ctrl, 0, 100);
    let ps = plant.save();
    let good = plant.serialize(ps);
    let ctrl_blob = ctrl.serialize(ctrl.save());
    let q_before = plant.get(lugre_ball_screw::Var::q as u32);

    for len in 0..good.len() {
        assert!(refused(&plant, &good[..len]), "truncated to {len} bytes was accepted");
    }
    let mut longer = good.clone();
    longer.push(0);
    assert!(refused(&plant, &longer));
    for i in 0..good.len() {
        for bit in [0x01u8, 0x80] {
            let mut bad = good.clone();
            bad[i] ^= bit;
            assert!(refused(&plant, &bad), "flipping bit {bit:#x} of byte {i} was accepted");
        }
    }
    assert!(refused(&plant, &ctrl_blob), "a controller state was accepted by the plant");
    assert!(refused(&ctrl, &good), "a plant state was accepted by the controller");

    // A future format version with a valid checksum.
    let mut future = good.clone();
    future[8..12].copy_from_slice(&(frictionfmu::instance::snapshot::FORMAT_VERSION + 1).to_le_bytes());
    let n = future.len() - 8;
    let checksum = frictionfmu::instance::snapshot::fnv1a64(&future[..n]);
    future[n..].copy_from_slice(&checksum.to_le_bytes());
    assert!(refused(&plant, &future));

    // Nothing of that touched the instance, which goes on.
    assert_eq!(plant.get(lugre_ball_screw::Var::q as u32).to_bits(), q_before.to_bits());
    run(&plant, &ctrl, 100, 110);
    plant.free_state(ps);

    // A NULL or foreign pointer given as a state is an error, not a crash.
    let mut not_a_state = 0u64;
    let pointer = &mut not_a_state as *mut u64 as *mut c_void;
    assert_eq!(unsafe { f::set_fmu_state::<LuGreBallScrew>(plant.c, std::ptr::null_mut()) }, Fmi2Status::Error);
    assert_eq!(unsafe { f::set_fmu_state::<LuGreBallScrew>(plant.c, pointer) }, Fmi2Status::Error);
    let cs = ctrl.save();
    assert_eq!(unsafe { f::set_fmu_state::<LuGreBallScrew>(plant.c, cs) }, Fmi2Status::Error);
    ctrl.free_state(cs);
}

#[test]
fn state_saved_before_initialization_restores_that_phase() {
    use lugre_ball_screw::Var;
    let name = CString::new("early").unwrap();
    let guid = CString::new(LuGreBallScrew::GUID).unwrap();
    let callbacks = Fmi2CallbackFunctions::silent();
    unsafe {
        let c = f::instantiate::<LuGreBallScrew>(name.as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0);
        let mut early: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(f::get_fmu_state::<LuGreBallScrew>(c, &mut early), Fmi2Status::Ok);
        f::setup_experiment::<LuGreBallScrew>(c, 0, 0.0, 0.0, 0, 0.0);
        f::enter_initialization_mode::<LuGreBallScrew>(c);
        let u = 0.3;
        f::set_real::<LuGreBallScrew>(c, &(Var::u as u32), 1, &u);
        f::exit_initialization_mode::<LuGreBallScrew>(c);
        assert_eq!(f::do_step::<LuGreBallScrew>(c, 0.0, 0.1, 0), Fmi2Status::Ok);
        assert_eq!(f::set_fmu_state::<LuGreBallScrew>(c, early), Fmi2Status::Ok);
        // Back in Instantiated: doStep is illegal again, initialization is legal.
        assert_eq!(f::do_step::<LuGreBallScrew>(c, 0.1, 0.1, 0), Fmi2Status::Error);
        assert_eq!(f::enter_initialization_mode::<LuGreBallScrew>(c), Fmi2Status::Ok);
        let mut u_now = 1.0;
        f::get_real::<LuGreBallScrew>(c, &(Var::u as u32), 1, &mut u_now);
        assert_eq!(u_now, 0.0);
        f::free_fmu_state::<LuGreBallScrew>(c, &mut early);
        f::free_instance::<LuGreBallScrew>(c);
    }
}
