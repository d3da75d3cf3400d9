//! An independent FMI 2.0 master in Rust: the `fmi` crate loads the PACKAGED archives
//! dist/LuGreBallScrew.fmu and dist/FrictionController.fmu (build them first with
//! `cargo run --release --quiet --bin package`; scripts/test.sh does) and runs the closed loop of
//! the interface contract (shared docs/interface.md, "Closed loop"):
//!
//! Gauss-Seidel at 4 ms for 40 s: at t_k read plant q, qdot; set controller q, qdot; read
//! controller u; set plant u; doStep controller, then plant, from t_k = k*h.
//! Modes 0 (SMC), 1 (SOB), 2 (SOB+RFNR) x case 1 (plant defaults) and case 2 (plant T_c, T_s,
//! sigma0, sigma1, sigma2 doubled; the controller keeps its nominal values).
//!
//! It checks the claims of python_tests/test_closed_loop.py and writes the traces of every run to
//! target/rust_master/mode{M}_case{C}.csv (same columns, same order as cosim.closed_loop), which
//! python_tests/test_rust_master.py compares with the fmpy master. Run with `--nocapture` for the
//! table of figures.
//!
//! The same loop runs over the FMI 3.0 archives dist/fmi3/*.fmu through the crate's `fmi3`
//! module (fmi3InstantiateCoSimulation without event mode, fmi3EnterInitializationMode with the
//! stop time, Float64 / Int32 access, fmi3DoStep with its out-arguments checked); its traces must
//! equal the FMI 2.0 ones bit for bit (test `fmi3_traces_equal_fmi2_bit_for_bit`).

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Fmi2ModelDescription, ScalarVariableElement};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS as Instance3CS;
use fmi::fmi3::schema::{Fmi3ModelDescription, VariableType};
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const STOP: f64 = 40.0;
const STEP: f64 = frictionfmu::models::friction_controller::INFO.default_experiment.step_size;
const MODES: [(i32, &str); 3] = [(0, "SMC"), (1, "SOB"), (2, "SOB+RFNR")];
const PLANT_OUTPUTS: [&str; 5] = ["q", "qdot", "z", "T_f", "q_meas"];
const CONTROLLER_OUTPUTS: [&str; 8] = ["u", "q_d", "e", "s", "z_hat", "T_z_hat", "T_d_hat", "U_hat"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fmu_path(name: &str) -> PathBuf {
    archive_path(&root().join("dist").join(format!("{name}.fmu")))
}

fn fmu3_path(name: &str) -> PathBuf {
    archive_path(&root().join("dist").join("fmi3").join(format!("{name}.fmu")))
}

fn archive_path(path: &Path) -> PathBuf {
    let path = path.to_path_buf();
    assert!(
        path.is_file(),
        "{} is missing: build the FMUs first with `cargo run --release --quiet --bin package` \
         (scripts/test.sh packages before `cargo test`)",
        path.display()
    );
    path
}

/// A start value, typed as the model description declares the variable.
#[derive(Clone, Copy, Debug)]
enum Value {
    Real(f64),
    Integer(i32),
}

impl Value {
    /// The value as the variable's declared type (`integer`: Integer / Int32, else Real / Float64).
    fn as_declared(self, integer: bool) -> Value {
        match (self, integer) {
            (Value::Real(x), true) => Value::Integer(x as i32),
            (Value::Integer(i), false) => Value::Real(i as f64),
            (value, _) => value,
        }
    }
}

/// The value reference of `name` and whether it is an Integer / Int32.
fn declared(vrs: &HashMap<String, (u32, bool)>, name: &str) -> (u32, bool) {
    *vrs.get(name).unwrap_or_else(|| panic!("no variable {name:?}"))
}

/// One co-simulation instance of a packaged FMU, addressed by variable name.
struct Slave {
    // Field order: the instance (fmi2FreeInstance in its Drop) goes before the import, whose
    // Drop removes the extracted directory holding the shared library.
    instance: InstanceCS,
    vrs: HashMap<String, (u32, bool)>, // name -> (value reference, is Integer)
    _import: Fmi2Import,
}

impl Slave {
    fn new(fmu: &Path, name: &str, start_values: &[(&str, Value)], stop_time: f64) -> Self {
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .unwrap_or_else(|e| panic!("cannot import {}: {e}", fmu.display()));
        let md: &Fmi2ModelDescription = import.model_description();
        let vrs = md
            .get_model_variables()
            .map(|v| {
                let integer = matches!(v.elem, ScalarVariableElement::Integer(_));
                (v.name.clone(), (v.value_reference, integer))
            })
            .collect::<HashMap<_, _>>();
        let mut instance = import
            .instantiate_cs(name, false, false)
            .unwrap_or_else(|e| panic!("cannot instantiate {}: {e}", fmu.display()));
        // setupExperiment(no tolerance, 0, stop) + enterInitializationMode, as cosim.Slave.
        Common::setup_experiment(&mut instance, None, 0.0, Some(stop_time)).expect("setupExperiment");
        Common::enter_initialization_mode(&mut instance).expect("enterInitializationMode");
        let mut slave = Slave { instance, vrs, _import: import };
        for &(key, value) in start_values {
            slave.set(key, value);
        }
        Common::exit_initialization_mode(&mut slave.instance).expect("exitInitializationMode");
        slave
    }

    fn vr(&self, name: &str) -> u32 {
        declared(&self.vrs, name).0
    }

    fn set(&mut self, name: &str, value: Value) {
        let (vr, integer) = declared(&self.vrs, name);
        match value.as_declared(integer) {
            Value::Integer(i) => self.instance.set_integer(&[vr], &[i]).map(|_| ()),
            Value::Real(x) => self.instance.set_real(&[vr], &[x]).map(|_| ()),
        }
        .unwrap_or_else(|e| panic!("set {name}: {e:?}"));
    }

    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) {
        self.instance.get_real(vrs, values).expect("fmi2GetReal");
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) {
        self.instance.set_real(vrs, values).expect("fmi2SetReal");
    }

    fn do_step(&mut self, t: f64, h: f64) {
        self.instance.do_step(t, h, true).expect("fmi2DoStep");
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        let _ = Common::terminate(&mut self.instance);
    }
}

/// One co-simulation instance of a packaged FMI 3.0 archive, addressed by variable name: the
/// same calls as [`Slave`] with the FMI 3.0 functions (no event mode, so Step Mode right after
/// fmi3ExitInitializationMode).
struct Slave3 {
    // Field order as in Slave: fmi3FreeInstance before the extracted directory goes.
    instance: Instance3CS,
    vrs: HashMap<String, (u32, bool)>, // name -> (value reference, is Int32)
    time: f64,
    _import: Fmi3Import,
}

/// The error of fmi 0.8.0 (fmi-schema 0.8.0) on our FMI 3.0 descriptions: its `FmiFloat64`
/// (macro `impl_float_type` in fmi-schema/src/fmi3/variable/mod.rs) is parsed with
/// `strict(unknown_attribute)` and has no `unit` field (nor quantity, displayUnit,
/// relativeQuantity, unbounded, nominal), although fmi3Variable.xsd gives Float32/Float64 the
/// attribute groups fmi3RealBaseAttributes (quantity, unit, displayUnit, relativeQuantity,
/// unbounded) and nominal. Not fixed upstream either (rust-fmi main of 2026-04).
const CRATE_UNIT_LIMITATION: &str = "unknown field \"unit\" in element \"FmiFloat64\"";

/// The description with every ` unit="..."` attribute removed (nothing else changes: the
/// instantiationToken is an attribute of the root and stays).
fn without_unit_attributes(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(i) = rest.find(" unit=\"") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 7..];
        let end = after.find('"').expect("unterminated unit attribute");
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    out
}

/// The crate's import of an FMI 3.0 archive: as shipped if the crate parses its description,
/// otherwise (only for [`CRATE_UNIT_LIMITATION`]) an in-memory copy of the archive whose
/// modelDescription.xml has no unit attributes -- the binary is the same bytes. Returns the
/// import and whether the copy was needed.
fn import3(fmu: &Path) -> (Fmi3Import, bool) {
    match fmi::import::from_path::<Fmi3Import>(fmu) {
        Ok(import) => (import, false),
        Err(e) if e.to_string().contains(CRATE_UNIT_LIMITATION) => {
            use std::io::{Cursor, Read};
            let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
            let mut copy = zip::ZipWriter::new(Cursor::new(Vec::new()));
            let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
            for i in 0..archive.len() {
                let mut entry = archive.by_index(i).unwrap();
                let name = entry.name().to_string();
                let mut bytes = Vec::new();
                entry.read_to_end(&mut bytes).unwrap();
                if name == "modelDescription.xml" {
                    bytes = without_unit_attributes(std::str::from_utf8(&bytes).unwrap()).into_bytes();
                }
                if name.ends_with('/') {
                    copy.add_directory(name, options).unwrap();
                } else {
                    copy.start_file(name, options).unwrap();
                    copy.write_all(&bytes).unwrap();
                }
            }
            let mut cursor = copy.finish().unwrap();
            cursor.set_position(0);
            let import = fmi::import::new(cursor)
                .unwrap_or_else(|e| panic!("cannot import {} even without unit attributes: {e}", fmu.display()));
            (import, true)
        }
        Err(e) => panic!("cannot import {}: {e}", fmu.display()),
    }
}

impl Slave3 {
    fn new(fmu: &Path, name: &str, start_values: &[(&str, Value)], stop_time: f64) -> Self {
        let (import, _) = import3(fmu);
        let md: &Fmi3ModelDescription = import.model_description();
        let vrs = md
            .model_variables
            .iter_abstract()
            .map(|v| (v.name().to_string(), (v.value_reference(), v.data_type() == VariableType::FmiInt32)))
            .collect::<HashMap<_, _>>();
        // visible, loggingOn, eventModeUsed, earlyReturnAllowed all false; no intermediate variables.
        let mut instance = import
            .instantiate_cs(name, false, false, false, false, &[])
            .unwrap_or_else(|e| panic!("cannot instantiate {}: {e}", fmu.display()));
        instance.enter_initialization_mode(None, 0.0, Some(stop_time)).expect("fmi3EnterInitializationMode");
        let mut slave = Slave3 { instance, vrs, time: 0.0, _import: import };
        for &(key, value) in start_values {
            slave.set(key, value);
        }
        slave.instance.exit_initialization_mode().expect("fmi3ExitInitializationMode");
        slave
    }

    fn set(&mut self, name: &str, value: Value) {
        let (vr, integer) = declared(&self.vrs, name);
        match value.as_declared(integer) {
            Value::Integer(i) => self.instance.set_int32(&[vr], &[i]).map(|_| ()),
            Value::Real(x) => self.instance.set_float64(&[vr], &[x]).map(|_| ()),
        }
        .unwrap_or_else(|e| panic!("set {name}: {e:?}"));
    }
}

impl Drop for Slave3 {
    fn drop(&mut self) {
        let _ = self.instance.terminate();
    }
}

/// What the closed loop needs of a slave, FMI 2.0 or FMI 3.0.
trait Cosim: Sized {
    fn create(fmu_name: &str, name: &str, start_values: &[(&str, Value)], stop_time: f64) -> Self;
    fn value_reference(&self, name: &str) -> u32;
    fn get(&mut self, vrs: &[u32], values: &mut [f64]);
    fn put(&mut self, vrs: &[u32], values: &[f64]);
    fn step(&mut self, t: f64, h: f64);
    fn references(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.value_reference(n)).collect()
    }
}

impl Cosim for Slave {
    fn create(fmu_name: &str, name: &str, start_values: &[(&str, Value)], stop_time: f64) -> Self {
        Slave::new(&fmu_path(fmu_name), name, start_values, stop_time)
    }
    fn value_reference(&self, name: &str) -> u32 {
        self.vr(name)
    }
    fn get(&mut self, vrs: &[u32], values: &mut [f64]) {
        self.get_reals(vrs, values)
    }
    fn put(&mut self, vrs: &[u32], values: &[f64]) {
        self.set_reals(vrs, values)
    }
    fn step(&mut self, t: f64, h: f64) {
        self.do_step(t, h)
    }
}

impl Cosim for Slave3 {
    fn create(fmu_name: &str, name: &str, start_values: &[(&str, Value)], stop_time: f64) -> Self {
        Slave3::new(&fmu3_path(fmu_name), name, start_values, stop_time)
    }
    fn value_reference(&self, name: &str) -> u32 {
        declared(&self.vrs, name).0
    }
    fn get(&mut self, vrs: &[u32], values: &mut [f64]) {
        self.instance.get_float64(vrs, values).expect("fmi3GetFloat64");
    }
    fn put(&mut self, vrs: &[u32], values: &[f64]) {
        self.instance.set_float64(vrs, values).expect("fmi3SetFloat64");
    }
    fn step(&mut self, t: f64, h: f64) {
        // The out-arguments start at the wrong answer: the FMU must write every one.
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        self.instance
            .do_step(t, h, true, &mut event, &mut terminate, &mut early, &mut last)
            .expect("fmi3DoStep");
        assert!(!event && !terminate && !early, "fmi3DoStep at t = {t}: eventHandlingNeeded {event}, \
                 terminateSimulation {terminate}, earlyReturn {early}");
        assert_eq!(last, t + h, "fmi3DoStep at t = {t}: lastSuccessfulTime");
        assert!(last > self.time);
        self.time = last;
    }
}

/// The traces of one run: time, the plant outputs, the controller outputs (cosim's columns).
struct Run {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Run {
    fn column(&self, name: &str) -> Vec<f64> {
        let i = self.columns.iter().position(|c| c == name).unwrap_or_else(|| panic!("{name}"));
        self.rows.iter().map(|r| r[i]).collect()
    }

    fn write_csv(&self, path: &Path) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
        writeln!(out, "{}", self.columns.join(",")).unwrap();
        for row in &self.rows {
            // `{:e}` without a precision prints the shortest text that parses back to the same
            // double: the CSV carries the traces bit for bit.
            let line = row.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(",");
            writeln!(out, "{line}").unwrap();
        }
        out.flush().unwrap();
    }
}

fn closed_loop_over<S: Cosim>(mode: i32, case: u8, stop: f64, step: f64) -> Run {
    let plant_values: Vec<(&str, Value)> = match case {
        1 => vec![],
        // The plant values of case 2 as the library declares them (frictionfmu::plant::cases).
        2 => frictionfmu::plant::cases::plant_values(2)
            .iter()
            .map(|&(var, x)| (frictionfmu::models::lugre_ball_screw::VARIABLES[var.index()].name, Value::Real(x)))
            .collect(),
        _ => panic!("case must be 1 or 2"),
    };
    let mut plant = S::create("LuGreBallScrew", "plant", &plant_values, stop);
    let mut ctrl = S::create("FrictionController", "controller", &[("mode", Value::Integer(mode))], stop);
    let plant_out = plant.references(&PLANT_OUTPUTS);
    let ctrl_out = ctrl.references(&CONTROLLER_OUTPUTS);
    let ctrl_in = ctrl.references(&["q", "qdot"]);
    let plant_in = plant.references(&["u"]);
    let (iq, iqd, iu) = (0, 1, 0);
    let n = (stop / step + 1e-9).floor() as usize;
    let mut y = [0.0; PLANT_OUTPUTS.len()];
    let mut c = [0.0; CONTROLLER_OUTPUTS.len()];
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * step;
        plant.get(&plant_out, &mut y);
        ctrl.put(&ctrl_in, &[y[iq], y[iqd]]);
        ctrl.get(&ctrl_out, &mut c);
        plant.put(&plant_in, &[c[iu]]);
        let mut row = Vec::with_capacity(1 + y.len() + c.len());
        row.push(t);
        row.extend_from_slice(&y);
        row.extend_from_slice(&c);
        rows.push(row);
        if k < n {
            ctrl.step(t, step);
            plant.step(t, step);
        }
    }
    let mut columns = vec!["time".to_string()];
    columns.extend(PLANT_OUTPUTS.iter().map(|n| format!("plant.{n}")));
    columns.extend(CONTROLLER_OUTPUTS.iter().map(|n| format!("ctrl.{n}")));
    Run { columns, rows }
}

fn csv_path(mode: i32, case: u8) -> PathBuf {
    root().join("target").join("rust_master").join(format!("mode{mode}_case{case}.csv"))
}

/// The six runs (modes 0-2 x cases 1, 2) of one slave kind, on two threads.
fn six_runs<S: Cosim>() -> HashMap<(i32, u8), Run> {
    let keys: Vec<(i32, u8)> = [1u8, 2].iter().flat_map(|&c| MODES.iter().map(move |&(m, _)| (m, c))).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = keys
            .chunks(keys.len().div_ceil(2))
            .map(|chunk| {
                s.spawn(move || {
                    chunk.iter().map(|&(m, c)| ((m, c), closed_loop_over::<S>(m, c, STOP, STEP))).collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("closed loop panicked")).collect()
    })
}

/// The six FMI 2.0 runs, computed once for all tests of this file.
fn runs() -> &'static HashMap<(i32, u8), Run> {
    static RUNS: OnceLock<HashMap<(i32, u8), Run>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let runs = six_runs::<Slave>();
        for (&(m, c), run) in &runs {
            run.write_csv(&csv_path(m, c));
        }
        runs
    })
}

/// The same six runs over the FMI 3.0 archives.
fn runs3() -> &'static HashMap<(i32, u8), Run> {
    static RUNS: OnceLock<HashMap<(i32, u8), Run>> = OnceLock::new();
    RUNS.get_or_init(six_runs::<Slave3>)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |a: f64, v| a.max(v.abs()))
}

/// Values of `name` at t >= t_from.
fn late(run: &Run, name: &str, t_from: f64) -> Vec<f64> {
    let t = run.column("time");
    run.column(name).into_iter().zip(t).filter(|&(_, t)| t >= t_from).map(|(x, _)| x).collect()
}

/// max |u_{k+1} - u_k| over the steps that end after `t_from`.
fn max_du_after(run: &Run, t_from: f64) -> f64 {
    let (t, u) = (run.column("time"), run.column("ctrl.u"));
    (1..u.len()).filter(|&k| t[k] > t_from).map(|k| (u[k] - u[k - 1]).abs()).fold(0.0, f64::max)
}

fn mode_name(mode: i32) -> &'static str {
    MODES.iter().find(|m| m.0 == mode).unwrap().1
}

#[test]
fn print_error_table_and_traces_are_finite() {
    let runs = runs();
    println!(
        "\nRust master (fmi crate), Gauss-Seidel, h = {STEP} s, {STOP} s\n\
         case  mode       RMS e (0-40)  peak |e| (0-40)  RMS e (20-40)  peak |e| (20-40)  max|du| after 1 s"
    );
    for case in [1u8, 2] {
        for (mode, name) in MODES {
            let r = &runs[&(mode, case)];
            let e = r.column("ctrl.e");
            let e_late = late(r, "ctrl.e", 20.0);
            println!(
                "{case:>4}  {name:<9}  {:12.3e}  {:15.3e}  {:13.3e}  {:16.3e}  {:.3e}",
                rms(&e),
                peak(&e),
                rms(&e_late),
                peak(&e_late),
                max_du_after(r, 1.0)
            );
            for row in &r.rows {
                assert!(row.iter().all(|x| x.is_finite()), "non-finite value in {name} case {case}");
            }
            assert_eq!(r.rows.len(), 10001);
        }
    }
    println!("traces written to {}", csv_path(2, 2).parent().unwrap().display());
}

#[test]
fn case1_observer_beats_smc_by_100x() {
    let runs = runs();
    let smc = rms(&runs[&(0, 1)].column("ctrl.e"));
    let sob = rms(&runs[&(1, 1)].column("ctrl.e"));
    let rfnr = rms(&runs[&(2, 1)].column("ctrl.e"));
    println!("case 1: RMS e SMC/SOB = {:.1}, SMC/(SOB+RFNR) = {:.1}", smc / sob, smc / rfnr);
    assert!(smc > 100.0 * sob, "SMC {smc:e} vs SOB {sob:e}");
    assert!(smc > 100.0 * rfnr, "SMC {smc:e} vs SOB+RFNR {rfnr:e}");
    assert!(peak(&runs[&(0, 1)].column("ctrl.e")) > 3e-4);
}

#[test]
fn case1_z_hat_tracks_z() {
    let r = &runs()[&(1, 1)];
    let (z, z_hat) = (r.column("plant.z"), r.column("ctrl.z_hat"));
    let diff: Vec<f64> = z.iter().zip(&z_hat).map(|(a, b)| a - b).collect();
    assert!(rms(&diff) < 0.01 * rms(&z), "RMS(z - z_hat) {:e}, RMS z {:e}", rms(&diff), rms(&z));
}

#[test]
fn case2_rfnr_beats_sob() {
    let runs = runs();
    let (sob_run, rfnr_run) = (&runs[&(1, 2)], &runs[&(2, 2)]);
    let (sob, rfnr) = (late(sob_run, "ctrl.e", 20.0), late(rfnr_run, "ctrl.e", 20.0));
    println!(
        "case 2 (20-40 s): RMS e SOB/(SOB+RFNR) = {:.1}, peak ratio = {:.1}",
        rms(&sob) / rms(&rfnr),
        peak(&sob) / peak(&rfnr)
    );
    assert!(rms(&sob) > 10.0 * rms(&rfnr), "RMS e SOB {:e} vs SOB+RFNR {:e}", rms(&sob), rms(&rfnr));
    assert!(peak(&sob) > 5.0 * peak(&rfnr), "peak e SOB {:e} vs SOB+RFNR {:e}", peak(&sob), peak(&rfnr));
    let (u_sob, u_rfnr) = (late(sob_run, "ctrl.u", 20.0), late(rfnr_run, "ctrl.u", 20.0));
    assert!((rms(&u_sob) - rms(&u_rfnr)).abs() < 0.1 * rms(&u_sob));
}

#[test]
fn no_chattering_at_defaults() {
    for (&(mode, case), r) in runs() {
        let du = max_du_after(r, 1.0);
        assert!(du < 0.05, "{} case {case}: max |du| after 1 s = {du:e}", mode_name(mode));
    }
}

/// The FMI 3.0 archives through the crate's fmi3 module: the same traces as the FMI 2.0 archives
/// through its fmi2 module, bit for bit, in every mode and case (one core under both APIs), and
/// the FMI 2.0 traces are those that python_tests/test_rust_master.py compares with fmpy.
#[test]
fn fmi3_traces_equal_fmi2_bit_for_bit() {
    let (runs2, runs3) = (runs(), runs3());
    assert_eq!(runs3.len(), 6);
    for (key, r2) in runs2 {
        let r3 = &runs3[key];
        assert_eq!(r3.columns, r2.columns);
        assert_eq!(r3.rows.len(), r2.rows.len(), "mode {} case {}", key.0, key.1);
        for (k, (a, b)) in r2.rows.iter().zip(&r3.rows).enumerate() {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    x.to_bits() == y.to_bits(),
                    "mode {} case {}: {} at row {k} (t = {}): FMI 2.0 {x:e}, FMI 3.0 {y:e}",
                    key.0,
                    key.1,
                    r2.columns[i],
                    a[0]
                );
            }
        }
    }
    println!("FMI 3.0 (fmi crate, fmi3 module): 6 runs x {} rows equal to FMI 2.0 bit for bit", runs2[&(2, 1)].rows.len());
}

/// What the crate makes of the FMI 3.0 archives as shipped: it parses them, or it fails with
/// exactly the unit limitation described at [`CRATE_UNIT_LIMITATION`] (then the loop above runs
/// over a copy without unit attributes, same binary). Any other import error fails here.
#[test]
fn fmi3_crate_import_as_shipped() {
    for name in ["LuGreBallScrew", "FrictionController"] {
        let path = fmu3_path(name);
        match fmi::import::from_path::<Fmi3Import>(&path) {
            Ok(import) => {
                let md = import.model_description();
                assert_eq!(md.fmi_version, "3.0");
                println!("{name}: fmi crate parses dist/fmi3/{name}.fmu as shipped");
            }
            Err(e) => {
                let text = e.to_string();
                assert!(text.contains(CRATE_UNIT_LIMITATION), "{name}: unexpected import error: {text}");
                println!("{name}: fmi 0.8.0 rejects the description as shipped ({text}); the loop uses a copy without unit attributes");
                let (import, stripped) = import3(&path);
                assert!(stripped);
                // The copy's description parses and declares the same variables as the FMU's.
                let vars = import.model_description().model_variables.len();
                // The model's variables and the independent variable `time`.
                let declared = if name == "LuGreBallScrew" {
                    frictionfmu::models::lugre_ball_screw::VARIABLES.len()
                } else {
                    frictionfmu::models::friction_controller::VARIABLES.len()
                };
                assert_eq!(vars, declared + 1);
            }
        }
    }
}
