//! `frictionfmu-sim`: a co-simulation master for a plant and a controller FMU (FMI 2.0 or 3.0
//! Co-Simulation archives, loaded with the `fmi` crate), the closed loop of docs/interface.md.
//!
//!     frictionfmu-sim [--plant P.fmu] [--controller C.fmu] [--stop 40] [--step 0.004]
//!                     [--set plant.X=V ...] [--connect FROM=TO ...] [--at T:plant.X=V ...]
//!                     [--order gauss-seidel|jacobi|plant-first] [--du-chatter 1.0] [--out trace.csv]
//!     frictionfmu-sim batch [--plant P.fmu] [--controller C.fmu]   (JSON lines, see batch.rs)
//!
//! The last line on stdout is a JSON summary: rms_e, max_e, max_du, chatter (as
//! cosim/sweep_worker.py's metrics), status (ok / failed), message, messages. Exit status 0 for
//! a finished run, 1 for a run an FMU ended (its message on stderr and in the summary), 2 for a
//! bad argument (named on stderr).

mod archive;
mod batch;
mod master;
mod messages;
mod metrics;
mod run;
mod slave;

use master::{Change, Order};
use run::{connect, contract_connections, parse_connection, Port, RunSpec};
use slave::Slave;
use std::io::Write;
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: frictionfmu-sim [--plant P.fmu] [--controller C.fmu] [--stop S] [--step H] \
[--set plant.X=V]... [--connect FROM=TO]... [--at T:plant.X=V]... [--order gauss-seidel|jacobi|plant-first] \
[--du-chatter X] [--out trace.csv]\n       frictionfmu-sim batch [--plant P.fmu] [--controller C.fmu] < runs.jsonl";

/// dist/NAME.fmu: of $FRICTIONFMU_DIST, else ./dist, else the checkout this binary was built in.
fn default_fmu(name: &str) -> PathBuf {
    if let Ok(dir) = std::env::var("FRICTIONFMU_DIST") {
        return Path::new(&dir).join(name);
    }
    let here = Path::new("dist").join(name);
    if here.is_file() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("dist").join(name)
}

struct Args {
    plant: PathBuf,
    controller: PathBuf,
    spec: RunSpec,
    out: Option<PathBuf>,
}

fn value_of(flag: &str, it: &mut impl Iterator<Item = String>) -> Result<String, String> {
    it.next().ok_or_else(|| format!("{flag} needs a value"))
}

fn number(flag: &str, text: &str) -> Result<f64, String> {
    text.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{flag}: {text:?} is not a finite number"))
}

/// "plant.X=V"
fn assignment(flag: &str, text: &str) -> Result<(Port, f64), String> {
    let (name, value) = text.split_once('=').ok_or_else(|| format!("{flag}: {text:?} is not plant.NAME=VALUE or ctrl.NAME=VALUE"))?;
    Ok((Port::parse(name).map_err(|e| format!("{flag}: {e}"))?, number(flag, value)?))
}

fn fmu_path(flag: &str, text: String) -> Result<PathBuf, String> {
    let p = PathBuf::from(text);
    if !p.is_file() {
        return Err(format!("{flag}: {} is not a file", p.display()));
    }
    Ok(p)
}

fn parse_args(argv: Vec<String>, batch: bool) -> Result<Args, String> {
    let mut plant = None;
    let mut controller = None;
    let mut spec = RunSpec {
        stop: 40.0,
        step: 0.004,
        order: Order::GaussSeidel,
        plant_starts: Vec::new(),
        ctrl_starts: Vec::new(),
        changes: Vec::new(),
        connections: contract_connections(),
        du_chatter: 1.0,
        record_all: true,
        reset: false,
    };
    let mut out = None;
    let mut it = argv.into_iter();
    while let Some(flag) = it.next() {
        let f = flag.as_str();
        match f {
            "--plant" => plant = Some(fmu_path(f, value_of(f, &mut it)?)?),
            "--controller" => controller = Some(fmu_path(f, value_of(f, &mut it)?)?),
            _ if batch => return Err(format!("batch takes --plant and --controller only, not {flag:?}")),
            "--stop" => spec.stop = number(f, &value_of(f, &mut it)?)?,
            "--step" => spec.step = number(f, &value_of(f, &mut it)?)?,
            "--du-chatter" => spec.du_chatter = number(f, &value_of(f, &mut it)?)?,
            "--set" => {
                let (port, v) = assignment(f, &value_of(f, &mut it)?)?;
                let list = if port.on_plant { &mut spec.plant_starts } else { &mut spec.ctrl_starts };
                list.push((port.name, v));
            }
            "--at" => {
                let text = value_of(f, &mut it)?;
                let (time, rest) = text.split_once(':').ok_or_else(|| format!("--at: {text:?} is not TIME:plant.NAME=VALUE"))?;
                let (port, value) = assignment(f, rest)?;
                spec.changes.push(Change { time: number(f, time)?, on_plant: port.on_plant, name: port.name, value });
            }
            "--connect" => connect(&mut spec.connections, parse_connection(&value_of(f, &mut it)?).map_err(|e| format!("--connect: {e}"))?),
            "--order" => {
                let o = value_of(f, &mut it)?;
                spec.order = Order::parse(&o).ok_or_else(|| format!("--order: {o:?} is not gauss-seidel, jacobi or plant-first"))?;
            }
            "--out" => out = Some(PathBuf::from(value_of(f, &mut it)?)),
            _ => return Err(format!("unknown argument {flag:?}")),
        }
    }
    if !(spec.step > 0.0) {
        return Err(format!("--step: {} must be > 0", spec.step));
    }
    if !(spec.stop >= spec.step) {
        return Err(format!("--stop: {} must be at least one --step ({})", spec.stop, spec.step));
    }
    let pick = |given: Option<PathBuf>, flag: &str, name: &str| -> Result<PathBuf, String> {
        match given {
            Some(p) => Ok(p),
            None => {
                let p = default_fmu(name);
                if p.is_file() { Ok(p) } else { Err(format!("{flag}: the default {} is missing (build it: cargo run --release --bin package)", p.display())) }
            }
        }
    };
    Ok(Args {
        plant: pick(plant, "--plant", "LuGreBallScrew.fmu")?,
        controller: pick(controller, "--controller", "FrictionController.fmu")?,
        spec,
        out,
    })
}

fn write_trace(path: &Path, reads: &run::Reads, trace: &master::Trace) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("--out {}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let mut header = vec!["time".to_string()];
    header.extend(reads.plant.iter().map(|n| format!("plant.{n}")));
    header.extend(reads.ctrl.iter().map(|n| format!("ctrl.{n}")));
    let io = |e: std::io::Error| format!("--out {}: {e}", path.display());
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    for (k, t) in trace.time.iter().enumerate() {
        // {:e}: the shortest digits that read back as the same f64, in exponent form.
        write!(w, "{t:e}").map_err(io)?;
        for x in trace.plant_row(k).iter().chain(trace.ctrl_row(k)) {
            write!(w, ",{x:e}").map_err(io)?;
        }
        writeln!(w).map_err(io)?;
    }
    w.flush().map_err(io)
}

fn single_run(args: Args) -> i32 {
    let opened = Slave::open(&args.plant, "plant", 0).and_then(|p| Ok((p, Slave::open(&args.controller, "ctrl", 1)?)));
    let (mut plant, mut ctrl) = match opened {
        Ok(pair) => pair,
        Err(e) => {
            eprintln!("frictionfmu-sim: {e}");
            return 1;
        }
    };
    let reads = match run::reads(&plant, &ctrl, &args.spec) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("frictionfmu-sim: {e}");
            return 2;
        }
    };
    let outcome = run::run_once(&mut plant, &mut ctrl, &args.spec, &reads);
    if let (Some(path), Some(trace)) = (&args.out, &outcome.trace) {
        if let Err(e) = write_trace(path, &reads, trace) {
            eprintln!("frictionfmu-sim: {e}");
            return 1;
        }
    }
    if !outcome.ok {
        eprintln!("frictionfmu-sim: {}", outcome.message);
    }
    println!("{}", serde_json::Value::Object(run::summary(&outcome)));
    if outcome.ok { 0 } else { 1 }
}

fn main() {
    messages::install();
    let mut argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return;
    }
    let batch = argv.first().is_some_and(|a| a == "batch");
    if batch {
        argv.remove(0);
    }
    let args = match parse_args(argv, batch) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("frictionfmu-sim: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let code = if batch {
        match batch::main(&args.plant, &args.controller) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("frictionfmu-sim batch: {e}");
                1
            }
        }
    } else {
        single_run(args)
    };
    std::process::exit(code);
}
