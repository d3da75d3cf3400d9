//! `frictionfmu-sim batch`: runs read as JSON lines from stdin, one result line each on stdout,
//! on one instance pair reset between runs (re-instantiated after a failed run, so an FMU left
//! in an error state is never reused), as cosim/sweep_worker.py's Pair does.
//!
//! A run: {"id": any, "stop": 20, "step": 0.004, "plant": {"T_c": 0.1, ...}, "ctrl": {"mode": 2,
//! ...}, "changes": [[10.0, "plant.T_load", 0.2], ...], "connect": ["plant.q_meas=ctrl.q"],
//! "order": "gauss-seidel", "du_chatter": 1.0}; only stop and step are required. Start values
//! are set in the order given. The result: {"id", "status", "message", "rms_e", "max_e",
//! "max_du", "chatter", "messages", "wall"} (nan as null). A line that is not a valid run gets
//! a failed result naming the problem; the batch goes on until stdin ends.

use crate::master::{Change, Order};
use crate::run::{self, connect, contract_connections, parse_connection, RunSpec};
use crate::slave::{Slave, Start};
use serde_json::{Map, Value};
use std::io::{BufRead, Write};
use std::time::Instant;

fn number(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64().ok_or_else(|| format!("{what}: {v} is not a number"))
}

fn starts(v: Option<&Value>, what: &str) -> Result<Vec<Start>, String> {
    match v {
        None | Some(Value::Null) => Ok(Vec::new()),
        Some(Value::Object(map)) => map.iter().map(|(k, x)| Ok((k.clone(), number(x, &format!("{what}.{k}"))?))).collect(),
        Some(other) => Err(format!("{what}: {other} is not an object of start values")),
    }
}

fn parse(line: &Map<String, Value>) -> Result<RunSpec, String> {
    let known = ["id", "stop", "step", "plant", "ctrl", "changes", "connect", "order", "du_chatter"];
    if let Some(k) = line.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(format!("unknown key {k:?} (known: {})", known.join(", ")));
    }
    let stop = number(line.get("stop").ok_or("no \"stop\"")?, "stop")?;
    let step = number(line.get("step").ok_or("no \"step\"")?, "step")?;
    let mut changes = Vec::new();
    if let Some(list) = line.get("changes") {
        for c in list.as_array().ok_or("changes: not a list")? {
            let c = c.as_array().filter(|c| c.len() == 3).ok_or_else(|| format!("changes: {c} is not [time, \"plant.NAME\", value]"))?;
            let port = run::Port::parse(c[1].as_str().ok_or_else(|| format!("changes: {} is not a name", c[1]))?)?;
            changes.push(Change { time: number(&c[0], "changes time")?, on_plant: port.on_plant, name: port.name, value: number(&c[2], "changes value")? });
        }
    }
    let mut connections = contract_connections();
    if let Some(list) = line.get("connect") {
        for c in list.as_array().ok_or("connect: not a list")? {
            connect(&mut connections, parse_connection(c.as_str().ok_or_else(|| format!("connect: {c} is not FROM=TO"))?)?);
        }
    }
    let order = match line.get("order") {
        None => Order::GaussSeidel,
        Some(o) => o.as_str().and_then(Order::parse).ok_or_else(|| format!("order: {o} is not gauss-seidel, jacobi or plant-first"))?,
    };
    let du_chatter = line.get("du_chatter").map_or(Ok(1.0), |v| number(v, "du_chatter"))?;
    Ok(RunSpec {
        stop,
        step,
        order,
        plant_starts: starts(line.get("plant"), "plant")?,
        ctrl_starts: starts(line.get("ctrl"), "ctrl")?,
        changes,
        connections,
        du_chatter,
        record_all: false,
        reset: true,
    })
}

fn failed(message: String) -> Map<String, Value> {
    let mut m = Map::new();
    for k in ["rms_e", "max_e", "max_du", "chatter"] {
        m.insert(k.into(), Value::Null);
    }
    m.insert("status".into(), "failed".into());
    m.insert("message".into(), message.into());
    m.insert("messages".into(), Value::Array(Vec::new()));
    m
}

pub struct Pair {
    plant: Slave,
    ctrl: Slave,
    /// false after a failed run: instantiate anew before the next
    usable: bool,
}

impl Pair {
    pub fn open(plant: &std::path::Path, ctrl: &std::path::Path) -> Result<Pair, String> {
        Ok(Pair { plant: Slave::open(plant, "plant", 0)?, ctrl: Slave::open(ctrl, "ctrl", 1)?, usable: true })
    }

    /// One line in, one result out.
    pub fn run_line(&mut self, text: &str) -> Map<String, Value> {
        let t0 = Instant::now();
        let parsed: Result<Map<String, Value>, String> = serde_json::from_str(text).map_err(|e| format!("not a JSON object: {e}"));
        let id = parsed.as_ref().ok().and_then(|m| m.get("id").cloned()).unwrap_or(Value::Null);
        let mut out = match parsed.and_then(|m| parse(&m)) {
            Err(e) => failed(e),
            Ok(spec) => self.run(&spec),
        };
        out.insert("id".into(), id);
        out.insert("wall".into(), t0.elapsed().as_secs_f64().into());
        out
    }

    fn run(&mut self, spec: &RunSpec) -> Map<String, Value> {
        if !self.usable {
            if let Err(e) = self.plant.instantiate().and_then(|_| self.ctrl.instantiate()) {
                return failed(e);
            }
            self.usable = true;
        }
        let reads = match run::reads(&self.plant, &self.ctrl, spec) {
            Ok(r) => r,
            Err(e) => return failed(e),
        };
        let outcome = run::run_once(&mut self.plant, &mut self.ctrl, spec, &reads);
        if !outcome.ok {
            self.usable = false;
        }
        run::summary(&outcome)
    }
}

/// The batch loop over stdin; Err only for the pair that cannot be opened or a broken stdout.
pub fn main(plant: &std::path::Path, ctrl: &std::path::Path) -> Result<(), String> {
    let mut pair = Pair::open(plant, ctrl)?;
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| format!("stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let result = pair.run_line(&line);
        serde_json::to_writer(&mut out, &Value::Object(result)).map_err(|e| format!("stdout: {e}"))?;
        // One line per run as it ends: the caller reads results while the batch goes on.
        out.write_all(b"\n").and_then(|_| out.flush()).map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(())
}
