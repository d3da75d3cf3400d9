//! One Co-Simulation instance of an FMI 2.0 or 3.0 archive, with the calls the master makes
//! and every failure as a message (the FMU's own messages appended), never a panic.

use crate::archive::{Archive, Import, Kind, Variable};
use crate::messages;
use fmi::fmi2::instance::{CoSimulation as _, Common as _, InstanceCS as Instance2};
use fmi::fmi3::instance::InstanceCS as Instance3;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use std::path::Path;

enum Instance {
    Fmi2(Instance2),
    Fmi3(Instance3),
}

/// A value to set: the master converts it to the variable's declared type.
pub type Start = (String, f64);

pub struct Slave {
    /// "plant" or "ctrl": prefix of messages and of trace columns
    pub role: &'static str,
    /// index under which its messages are filed (messages::calling)
    pub who: usize,
    // Field order: the instance (freed in its Drop) before the archive, whose Drop removes the
    // extracted directory holding the shared library.
    instance: Option<Instance>,
    pub archive: Archive,
    name: String,
}

fn status<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

impl Slave {
    pub fn open(path: &Path, role: &'static str, who: usize) -> Result<Slave, String> {
        let archive = crate::archive::open(path).map_err(|e| format!("{role} {}: {e}", path.display()))?;
        let name = if role == "ctrl" { "controller".to_string() } else { role.to_string() };
        let mut slave = Slave { role, who, instance: None, archive, name };
        slave.instantiate()?;
        Ok(slave)
    }

    /// A new instance (the old one, if any, terminated and freed first).
    pub fn instantiate(&mut self) -> Result<(), String> {
        self.free();
        messages::calling(self.who);
        let instance = match &self.archive.import {
            Import::Fmi2(import) => import.instantiate_cs(&self.name, false, false).map(Instance::Fmi2),
            Import::Fmi3(import) => import.instantiate_cs(&self.name, false, false, false, false, &[]).map(Instance::Fmi3),
        };
        self.instance = Some(instance.map_err(|e| self.failed("instantiate", &e.to_string()))?);
        Ok(())
    }

    /// fmiTerminate (its result ignored) and fmiFreeInstance.
    pub fn free(&mut self) {
        messages::calling(self.who);
        match self.instance.take() {
            Some(Instance::Fmi2(mut i)) => {
                let _ = i.terminate();
            }
            Some(Instance::Fmi3(mut i)) => {
                let _ = i.terminate();
            }
            None => {}
        }
    }

    // Only on an error: kept out of the hot path of the per-step calls.
    #[cold]
    #[inline(never)]
    fn failed(&self, what: &str, status: &str) -> String {
        let said = messages::peek(self.who, messages::Severity::Info);
        let mut text = format!("{}: {what} failed ({status})", self.role);
        if !said.is_empty() {
            text.push_str(": ");
            text.push_str(&said.join("; "));
        }
        text
    }

    pub fn variable(&self, name: &str) -> Result<&Variable, String> {
        self.archive
            .variable(name)
            .ok_or_else(|| format!("{}.{name}: {} has no variable {name:?}", self.role, self.archive.model_name))
    }

    fn instance(&mut self) -> Result<&mut Instance, String> {
        match self.instance.as_mut() {
            Some(i) => Ok(i),
            None => Err(gone(self.role)),
        }
    }

    /// fmiReset: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.reset().map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.reset().map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("reset", &s))
    }

    /// The calls of `cosim.Slave`'s initialisation: FMI 2.0 fmi2SetupExperiment(no tolerance,
    /// 0, stop) and fmi2EnterInitializationMode, FMI 3.0 fmi3EnterInitializationMode(no
    /// tolerance, 0, stop); the start values one call each in the given order; then
    /// fmiExitInitializationMode.
    pub fn initialize(&mut self, starts: &[Start], stop: f64) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.setup_experiment(None, 0.0, Some(stop)).and_then(|_| i.enter_initialization_mode()).map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.enter_initialization_mode(None, 0.0, Some(stop)).map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("enterInitializationMode", &s))?;
        for (name, value) in starts {
            self.set_value(name, *value)?;
        }
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.exit_initialization_mode().map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.exit_initialization_mode().map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("exitInitializationMode", &s))
    }

    /// Sets one variable by name as its declared type (an Integer needs a whole number).
    pub fn set_value(&mut self, name: &str, value: f64) -> Result<(), String> {
        let v = self.variable(name)?.clone();
        match v.kind {
            Kind::Real => self.set_reals(&[v.vr], &[value]).map_err(|e| format!("{e} (setting {}.{name} = {value})", self.role)),
            Kind::Integer => {
                if value.fract() != 0.0 || !(i32::MIN as f64..=i32::MAX as f64).contains(&value) {
                    return Err(format!("{}.{name} is an Integer: {value} is not a whole number in its range", self.role));
                }
                self.set_integers(&[v.vr], &[value as i32]).map_err(|e| format!("{e} (setting {}.{name} = {value})", self.role))
            }
            Kind::Other => Err(format!("{}.{name}: only Real/Float64 and Integer/Int32 variables can be set", self.role)),
        }
    }

    #[inline(always)]
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.get_real(vrs, out).map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.get_float64(vrs, out).map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("get Real", &s))
    }

    #[inline(always)]
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.set_real(vrs, values).map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.set_float64(vrs, values).map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("set Real", &s))
    }

    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.set_integer(vrs, values).map(|_| ()).map_err(status),
            Instance::Fmi3(i) => i.set_int32(vrs, values).map(|_| ()).map_err(status),
        };
        r.map_err(|s| self.failed("set Integer", &s))
    }

    /// fmiDoStep(t, h, noSetFMUStatePriorToCurrentPoint = true); FMI 3.0: an FMU that asks for
    /// event handling, ends the simulation or returns early is an error for this master (it
    /// instantiates without event mode or early return).
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        messages::calling(self.who);
        let r = match self.instance()? {
            Instance::Fmi2(i) => i.do_step(t, h, true).map(|_| ()).map_err(status),
            Instance::Fmi3(i) => {
                let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
                match i.do_step(t, h, true, &mut event, &mut terminate, &mut early, &mut last) {
                    Ok(_) if terminate => Err("terminateSimulation".to_string()),
                    Ok(_) if early => Err(format!("earlyReturn at {last}")),
                    Ok(_) => Ok(()),
                    Err(e) => Err(status(e)),
                }
            }
        };
        r.map_err(|s| self.failed(&format!("doStep at t = {t} s"), &s))
    }
}

#[cold]
#[inline(never)]
fn gone(role: &str) -> String {
    format!("{role}: no instance (a previous error freed it)")
}

impl Drop for Slave {
    fn drop(&mut self) {
        self.free();
    }
}
