//! One closed-loop run on an instantiated pair: wiring, initialisation, the loop, the metrics.

use crate::archive::{Causality, Kind};
use crate::master::{self, Change, Order, Plan, Trace};
use crate::messages::{self, Severity};
use crate::metrics::{self, Metrics};
use crate::slave::{Slave, Start};

/// A variable of one of the two FMUs: "plant.q", "ctrl.u".
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Port {
    pub on_plant: bool,
    pub name: String,
}

impl Port {
    pub fn parse(text: &str) -> Result<Port, String> {
        match text.split_once('.') {
            Some(("plant", name)) if !name.is_empty() => Ok(Port { on_plant: true, name: name.into() }),
            Some(("ctrl", name)) if !name.is_empty() => Ok(Port { on_plant: false, name: name.into() }),
            _ => Err(format!("{text:?} is not plant.NAME or ctrl.NAME")),
        }
    }
}

/// The contract's wiring: plant.q -> ctrl.q, plant.qdot -> ctrl.qdot, ctrl.u -> plant.u.
pub fn contract_connections() -> Vec<(Port, Port)> {
    ["plant.q=ctrl.q", "plant.qdot=ctrl.qdot", "ctrl.u=plant.u"]
        .iter()
        .map(|c| parse_connection(c).expect("the contract's connections parse"))
        .collect()
}

/// "FROM=TO" between the two FMUs.
pub fn parse_connection(text: &str) -> Result<(Port, Port), String> {
    let (from, to) = text.split_once('=').ok_or_else(|| format!("{text:?} is not FROM=TO"))?;
    let (from, to) = (Port::parse(from)?, Port::parse(to)?);
    if from.on_plant == to.on_plant {
        return Err(format!("{text:?} connects an FMU to itself"));
    }
    Ok((from, to))
}

/// `connections` with `c` in place of the one driving the same input (or added).
pub fn connect(connections: &mut Vec<(Port, Port)>, c: (Port, Port)) {
    match connections.iter_mut().find(|(_, to)| *to == c.1) {
        Some(existing) => *existing = c,
        None => connections.push(c),
    }
}

pub struct RunSpec {
    pub stop: f64,
    pub step: f64,
    pub order: Order,
    pub plant_starts: Vec<Start>,
    pub ctrl_starts: Vec<Start>,
    pub changes: Vec<Change>,
    pub connections: Vec<(Port, Port)>,
    pub du_chatter: f64,
    /// record every Real output (the CSV trace) rather than what the metrics need
    pub record_all: bool,
    /// fmiReset before the initialisation (a reused pair)
    pub reset: bool,
}

/// Column names and value references of what a run reads.
pub struct Reads {
    pub plant: Vec<String>,
    pub ctrl: Vec<String>,
    pub plan: Plan,
    /// where e and u are in the rows: (plant q, ctrl q_d) or ctrl e; ctrl u
    e_from: ErrorSource,
    u_at: Option<usize>,
}

enum ErrorSource {
    QdMinusQ(usize, usize),
    Ctrl(usize),
    None,
}

fn real_port<'a>(slave: &'a Slave, name: &str, causality: Causality, what: &str) -> Result<&'a crate::archive::Variable, String> {
    let v = slave.variable(name)?;
    if v.kind != Kind::Real || v.causality != causality {
        return Err(format!("{}.{name} is not a Real {what} of {}", slave.role, slave.archive.model_name));
    }
    Ok(v)
}

fn index_of(names: &mut Vec<String>, vrs: &mut Vec<u32>, slave: &Slave, name: &str) -> Result<usize, String> {
    if let Some(i) = names.iter().position(|n| n == name) {
        return Ok(i);
    }
    let vr = real_port(slave, name, Causality::Output, "output")?.vr;
    names.push(name.to_string());
    vrs.push(vr);
    Ok(names.len() - 1)
}

pub fn reads(plant: &Slave, ctrl: &Slave, spec: &RunSpec) -> Result<Reads, String> {
    let (mut pn, mut pv, mut cn, mut cv) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if spec.record_all {
        for v in plant.archive.outputs() {
            pn.push(v.name.clone());
            pv.push(v.vr);
        }
        for v in ctrl.archive.outputs() {
            cn.push(v.name.clone());
            cv.push(v.vr);
        }
    }
    let (mut to_ctrl, mut to_plant) = (Vec::new(), Vec::new());
    for (from, to) in &spec.connections {
        if from.on_plant {
            let i = index_of(&mut pn, &mut pv, plant, &from.name)?;
            to_ctrl.push((i, real_port(ctrl, &to.name, Causality::Input, "input")?.vr));
        } else {
            let i = index_of(&mut cn, &mut cv, ctrl, &from.name)?;
            to_plant.push((i, real_port(plant, &to.name, Causality::Input, "input")?.vr));
        }
    }
    let has = |s: &Slave, n: &str| s.archive.variable(n).is_some_and(|v| v.kind == Kind::Real && v.causality == Causality::Output);
    let e_from = if has(plant, "q") && has(ctrl, "q_d") {
        ErrorSource::QdMinusQ(index_of(&mut pn, &mut pv, plant, "q")?, index_of(&mut cn, &mut cv, ctrl, "q_d")?)
    } else if has(ctrl, "e") {
        ErrorSource::Ctrl(index_of(&mut cn, &mut cv, ctrl, "e")?)
    } else {
        ErrorSource::None
    };
    let u_at = if has(ctrl, "u") {
        Some(index_of(&mut cn, &mut cv, ctrl, "u")?)
    } else {
        spec.connections.iter().find(|(f, _)| !f.on_plant).map(|(f, _)| cn.iter().position(|n| *n == f.name).unwrap())
    };
    let plan = Plan { plant_read: pv, ctrl_read: cv, to_ctrl, to_plant, order: spec.order };
    Ok(Reads { plant: pn, ctrl: cn, plan, e_from, u_at })
}

pub struct Outcome {
    pub ok: bool,
    pub message: String,
    pub metrics: Metrics,
    /// "plant: text" of the messages at Warning or above, each once, in the order logged
    pub messages: Vec<String>,
    pub trace: Option<Trace>,
}

fn nan_metrics() -> Metrics {
    Metrics { rms_e: f64::NAN, max_e: f64::NAN, max_du: f64::NAN, chatter: f64::NAN }
}

fn logged(plant: &Slave, ctrl: &Slave) -> Vec<String> {
    let all = messages::take();
    let mut out: Vec<String> = Vec::new();
    for s in [plant, ctrl] {
        for text in messages::texts(&all, s.who, Severity::Warning) {
            let line = format!("{}: {text}", s.role);
            if !out.contains(&line) {
                out.push(line);
            }
        }
    }
    out
}

/// Initialises both instances and runs the loop; a failure of either FMU ends the run with
/// its message (the instances are then in an unknown state: the caller re-instantiates).
pub fn run_once(plant: &mut Slave, ctrl: &mut Slave, spec: &RunSpec, reads: &Reads) -> Outcome {
    messages::take();
    let result = (|| -> Result<Trace, String> {
        if !(spec.step > 0.0 && spec.step.is_finite()) || !(spec.stop >= 0.0 && spec.stop.is_finite()) {
            return Err(format!("stop {} and step {} must be finite, step > 0", spec.stop, spec.step));
        }
        if spec.reset {
            plant.reset()?;
            ctrl.reset()?;
        }
        plant.initialize(&spec.plant_starts, spec.stop)?;
        ctrl.initialize(&spec.ctrl_starts, spec.stop)?;
        let time = master::points(spec.stop, spec.step);
        master::run(plant, ctrl, &reads.plan, &time, spec.step, &spec.changes)
    })();
    match result {
        Err(message) => Outcome { ok: false, message, metrics: nan_metrics(), messages: logged(plant, ctrl), trace: None },
        Ok(trace) => {
            let e: Vec<f64> = match reads.e_from {
                ErrorSource::QdMinusQ(q, qd) => (0..trace.time.len()).map(|k| trace.ctrl_row(k)[qd] - trace.plant_row(k)[q]).collect(),
                ErrorSource::Ctrl(i) => (0..trace.time.len()).map(|k| trace.ctrl_row(k)[i]).collect(),
                ErrorSource::None => vec![f64::NAN; trace.time.len()],
            };
            let u: Vec<f64> = match reads.u_at {
                Some(i) => (0..trace.time.len()).map(|k| trace.ctrl_row(k)[i]).collect(),
                None => vec![f64::NAN; trace.time.len()],
            };
            let m = metrics::metrics(&trace.time, &e, &u, spec.du_chatter);
            let messages = logged(plant, ctrl);
            let finite = e.iter().chain(&u).all(|x| x.is_finite());
            let message = if finite { messages.join("; ") } else { "non-finite e or u in the trace".to_string() };
            Outcome { ok: finite, message, metrics: m, messages, trace: spec.record_all.then_some(trace) }
        }
    }
}

/// The JSON fields of an outcome: status, message, rms_e, max_e, max_du, chatter, messages.
pub fn summary(o: &Outcome) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    let num = |x: f64| serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, serde_json::Value::Number);
    m.insert("rms_e".into(), num(o.metrics.rms_e));
    m.insert("max_e".into(), num(o.metrics.max_e));
    m.insert("max_du".into(), num(o.metrics.max_du));
    m.insert("chatter".into(), num(o.metrics.chatter));
    m.insert("status".into(), (if o.ok { "ok" } else { "failed" }).into());
    m.insert("message".into(), o.message.clone().into());
    m.insert("messages".into(), o.messages.clone().into());
    m
}
