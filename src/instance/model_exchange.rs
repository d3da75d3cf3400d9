//! Model Exchange, the same in FMI 2.0 (chapter 3) and FMI 3.0 (chapter 3) but for names: time
//! and continuous states set by the importer's integrator, state derivatives, nominals, event
//! indicators (there are none) and directional derivatives from the model's analytic Jacobian.
//! The version layers name the functions and their arguments and say in which phase each is
//! legal; every function here refuses a Co-Simulation instance.

use std::ffi::c_void;

use super::core::Core;
use super::handle::{check_length, guarded, slice, slice_mut, Handle};
use super::phase::{Interface, Phases};
use super::status::Status;
use crate::model::ContinuousModel;

/// One call of a Model Exchange function: its name, its legal phases and the name of the
/// C signature's length argument ("nx", "nContinuousStates", ...).
pub struct Call<'a> {
    pub function: &'a str,
    pub allowed: Phases,
    pub count_name: &'a str,
}

/// A vector of the continuous-state length that the model fills.
#[derive(Clone, Copy)]
pub enum StateVector {
    States,
    Derivatives,
    Nominals,
}

impl<M: ContinuousModel> Core<M> {
    /// fmi2SetTime / fmi3SetTime: the time of the next evaluation (FMI 2.0 3.2.2, FMI 3.0 3.2.3).
    pub fn set_time(&mut self, function: &str, time: f64) -> Status {
        if !time.is_finite() {
            return self.refuse(function, &format!("time = {time} is not finite"));
        }
        self.time = time;
        self.outputs_stale = true;
        Status::Ok
    }

    /// fmi2SetContinuousStates / fmi3SetContinuousStates: all or nothing.
    pub fn set_continuous_states(&mut self, function: &str, x: &[f64]) -> Status {
        if let Some(i) = x.iter().position(|x| !x.is_finite()) {
            return self.refuse(function, &format!("state {i} = {} is not finite; no state changed", x[i]));
        }
        let Some(model) = self.model.as_mut() else {
            return self.refuse(function, "no model (internal error)");
        };
        model.set_continuous_states(x);
        self.outputs_stale = true;
        Status::Ok
    }

    /// The states, their derivatives or their nominals; before initialisation ends, from the
    /// values set so far.
    pub fn state_vector(&mut self, function: &str, which: StateVector, out: &mut [f64]) -> Status {
        let filled = self.with_model(function, "the continuous states", |model, values| {
            match which {
                StateVector::States => model.continuous_states(out),
                StateVector::Derivatives => model.derivatives(values, out),
                StateVector::Nominals => model.nominals(out),
            }
            match out.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(format!("element {i} = {} is not finite", out[i])),
                None => Ok(()),
            }
        });
        filled.err().unwrap_or(Status::Ok)
    }

    /// Sum over the knowns of d unknown / d known * seed, for each unknown (FMI 2.0 2.1.9, FMI 3.0
    /// 2.2.11). Every value reference is checked before anything is written.
    pub fn directional_derivative(&mut self, function: &str, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> Status {
        let position = |list: &[u32], vr: u32| list.iter().position(|&x| x == vr);
        let mut rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            match position(M::JACOBIAN_UNKNOWNS, vr) {
                Some(row) => rows.push(row),
                None => return self.refuse(function, &format!("unknown {vr} is not a state derivative or output (valid: {:?})", M::JACOBIAN_UNKNOWNS)),
            }
        }
        let mut columns = Vec::with_capacity(knowns.len());
        for &vr in knowns {
            match position(M::JACOBIAN_KNOWNS, vr) {
                Some(column) => columns.push(column),
                None => return self.refuse(function, &format!("known {vr} is not a continuous state or input (valid: {:?})", M::JACOBIAN_KNOWNS)),
            }
        }
        if let Some(i) = seed.iter().position(|x| !x.is_finite()) {
            return self.refuse(function, &format!("seed {i} = {} is not finite", seed[i]));
        }
        let jacobian = match self.with_model(function, "the Jacobian", |model, values| Ok(model.jacobian(values))) {
            Ok(jacobian) => jacobian,
            Err(status) => return status,
        };
        let width = M::JACOBIAN_KNOWNS.len();
        for (out, &row) in sensitivity.iter_mut().zip(&rows) {
            *out = columns.iter().zip(seed).map(|(&column, &s)| jacobian[row * width + column] * s).sum();
        }
        Status::Ok
    }
}

/// Runs `body` on a Model Exchange instance in a legal phase; refuses a Co-Simulation one.
pub fn model_exchange_call<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, body: impl FnOnce(&mut Core<M>) -> Status) -> Status {
    guarded::<M, X>(instance, call.function, call.allowed, |handle: &mut Handle<M, X>| {
        let core = &mut handle.core;
        if core.interface() != Interface::ModelExchange {
            return core.refuse(call.function, "a Model Exchange function, but the instance was instantiated for Co-Simulation");
        }
        body(core)
    })
}

/// Refuses a C vector whose length is not the number of continuous states.
fn check_state_count<M: ContinuousModel>(core: &Core<M>, call: &Call, n: usize) -> Result<(), Status> {
    check_length(core, call.function, call.count_name, n)?;
    if n != M::N_STATES {
        return Err(core.refuse(call.function, &format!("{} = {n}, but the model has {} continuous states", call.count_name, M::N_STATES)));
    }
    Ok(())
}

/// Event Mode from Continuous-Time Mode and back, or staying (fmi2EnterEventMode,
/// fmi2EnterContinuousTimeMode, fmi3EnterContinuousTimeMode, fmi3EnterEventMode of Model Exchange).
pub fn switch_mode<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, phase: super::phase::Phase) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| core.switch_mode(phase))
}

pub fn set_time<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, time: f64) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| core.set_time(call.function, time))
}

/// # Safety
/// `x` null or valid for `n` reads.
pub unsafe fn set_continuous_states<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, x: *const f64, n: usize) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| {
        if let Err(status) = check_state_count(core, call, n) {
            return status;
        }
        match slice(core, call.function, "x", call.count_name, x, n) {
            Ok(x) => core.set_continuous_states(call.function, x),
            Err(status) => status,
        }
    })
}

/// # Safety
/// `out` null or valid for `n` writes.
pub unsafe fn get_state_vector<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, which: StateVector, out: *mut f64, n: usize) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| {
        if let Err(status) = check_state_count(core, call, n) {
            return status;
        }
        let mut buffer = vec![0.0; n];
        let status = core.state_vector(call.function, which, &mut buffer);
        if status == Status::Ok {
            match slice_mut(core, call.function, "the output array", call.count_name, out, n) {
                Ok(out) => out.copy_from_slice(&buffer),
                Err(status) => return status,
            }
        }
        status
    })
}

/// fmi2GetEventIndicators / fmi3GetEventIndicators: the models have none, so only 0 is right.
pub fn get_event_indicators<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, n: usize) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| {
        if n == 0 {
            Status::Ok
        } else {
            core.refuse(call.function, &format!("{} = {n}, but the model has no event indicators", call.count_name))
        }
    })
}

/// fmi2CompletedIntegratorStep / fmi3CompletedIntegratorStep: no step event and no termination
/// (the descriptions say the call is not needed; it is accepted).
///
/// # Safety
/// The pointers null or valid for one write.
pub unsafe fn completed_integrator_step<M: ContinuousModel, X, B: Copy>(instance: *mut c_void, call: &Call, flags: [*mut B; 2], no: B) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| {
        if flags.iter().any(|p| p.is_null()) {
            return core.refuse(call.function, "enterEventMode or terminateSimulation is NULL");
        }
        for p in flags {
            *p = no;
        }
        Status::Ok
    })
}

/// The C arrays of fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative.
pub struct DirectionalArrays {
    pub unknowns: *const u32,
    pub n_unknowns: usize,
    pub knowns: *const u32,
    pub n_knowns: usize,
    pub seed: *const f64,
    /// FMI 3.0 passes the seed's and the sensitivity's lengths; FMI 2.0 implies them.
    pub n_seed: usize,
    pub sensitivity: *mut f64,
    pub n_sensitivity: usize,
}

/// # Safety
/// The arrays null or valid for their lengths.
pub unsafe fn directional_derivative<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, names: [&str; 4], a: DirectionalArrays) -> Status {
    let [unknowns_name, knowns_name, seed_name, sensitivity_name] = names;
    model_exchange_call::<M, X>(instance, call, |core| {
        let f = call.function;
        for (name, n) in [("nUnknowns", a.n_unknowns), ("nKnowns", a.n_knowns), ("nSeed", a.n_seed), ("nSensitivity", a.n_sensitivity)] {
            if let Err(status) = check_length(core, f, name, n) {
                return status;
            }
        }
        // All our variables are scalars: one seed per known, one sensitivity per unknown.
        if a.n_seed != a.n_knowns || a.n_sensitivity != a.n_unknowns {
            let why = format!("nSeed = {} must equal nKnowns = {} and nSensitivity = {} nUnknowns = {} (all variables are scalars)", a.n_seed, a.n_knowns, a.n_sensitivity, a.n_unknowns);
            return core.refuse(f, &why);
        }
        let arrays = (
            slice(core, f, unknowns_name, "nUnknowns", a.unknowns, a.n_unknowns),
            slice(core, f, knowns_name, "nKnowns", a.knowns, a.n_knowns),
            slice(core, f, seed_name, "nKnowns", a.seed, a.n_seed),
            slice_mut(core, f, sensitivity_name, "nUnknowns", a.sensitivity, a.n_sensitivity),
        );
        let (Ok(unknowns), Ok(knowns), Ok(seed), Ok(sensitivity)) = arrays else {
            return Status::Error;
        };
        let mut buffer = vec![0.0; unknowns.len()];
        let status = core.directional_derivative(f, unknowns, knowns, seed, &mut buffer);
        if status == Status::Ok {
            sensitivity.copy_from_slice(&buffer);
        }
        status
    })
}

/// fmi3GetNumberOfContinuousStates / fmi3GetNumberOfEventIndicators: `count` into `*out`.
///
/// # Safety
/// `out` null or valid for one write.
pub unsafe fn get_count<M: ContinuousModel, X>(instance: *mut c_void, call: &Call, out: *mut usize, count: usize) -> Status {
    model_exchange_call::<M, X>(instance, call, |core| {
        if out.is_null() {
            return core.refuse(call.function, &format!("{} is NULL", call.count_name));
        }
        *out = count;
        Status::Ok
    })
}
