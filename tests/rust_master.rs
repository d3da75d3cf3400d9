//! An independent FMI 2.0 master in Rust: the `fmi` crate loads the PACKAGED archives
//! dist/LuGreBallScrew.fmu and dist/FrictionController.fmu (build them first with
//! `cargo run --release --quiet --bin package`; scripts/test.sh does) and runs the closed loop of
//! the interface contract (shared INTERFACE.md, "Closed loop"):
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

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Fmi2ModelDescription, ScalarVariableElement};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const STOP: f64 = 40.0;
const STEP: f64 = 0.004;
const MODES: [(i32, &str); 3] = [(0, "SMC"), (1, "SOB"), (2, "SOB+RFNR")];
const PLANT_OUTPUTS: [&str; 5] = ["q", "qdot", "z", "T_f", "q_meas"];
const CONTROLLER_OUTPUTS: [&str; 8] = ["u", "q_d", "e", "s", "z_hat", "T_z_hat", "T_d_hat", "U_hat"];
/// Plant defaults of the parameters that case 2 doubles (INTERFACE.md).
const CASE2_DOUBLED: [(&str, f64); 5] = [
    ("T_c", 0.088),
    ("T_s", 0.11),
    ("sigma0", 86.4),
    ("sigma1", 4.7),
    ("sigma2", 0.05),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fmu_path(name: &str) -> PathBuf {
    let path = root().join("dist").join(format!("{name}.fmu"));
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
        self.vrs.get(name).unwrap_or_else(|| panic!("no variable {name:?}")).0
    }

    fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    fn set(&mut self, name: &str, value: Value) {
        let (vr, integer) = *self.vrs.get(name).unwrap_or_else(|| panic!("no variable {name:?}"));
        match (value, integer) {
            (Value::Integer(i), true) => self.instance.set_integer(&[vr], &[i]).map(|_| ()),
            (Value::Real(x), false) => self.instance.set_real(&[vr], &[x]).map(|_| ()),
            (Value::Integer(i), false) => self.instance.set_real(&[vr], &[i as f64]).map(|_| ()),
            (Value::Real(x), true) => self.instance.set_integer(&[vr], &[x as i32]).map(|_| ()),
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

fn closed_loop(mode: i32, case: u8, stop: f64, step: f64) -> Run {
    let plant_values: Vec<(&str, Value)> = match case {
        1 => vec![],
        2 => CASE2_DOUBLED.iter().map(|&(k, v)| (k, Value::Real(2.0 * v))).collect(),
        _ => panic!("case must be 1 or 2"),
    };
    let mut plant = Slave::new(&fmu_path("LuGreBallScrew"), "plant", &plant_values, stop);
    let mut ctrl = Slave::new(
        &fmu_path("FrictionController"),
        "controller",
        &[("mode", Value::Integer(mode))],
        stop,
    );
    let plant_out = plant.vrs(&PLANT_OUTPUTS);
    let ctrl_out = ctrl.vrs(&CONTROLLER_OUTPUTS);
    let ctrl_in = ctrl.vrs(&["q", "qdot"]);
    let plant_in = plant.vrs(&["u"]);
    let (iq, iqd, iu) = (0, 1, 0);
    let n = (stop / step + 1e-9).floor() as usize;
    let mut y = [0.0; PLANT_OUTPUTS.len()];
    let mut c = [0.0; CONTROLLER_OUTPUTS.len()];
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * step;
        plant.get_reals(&plant_out, &mut y);
        ctrl.set_reals(&ctrl_in, &[y[iq], y[iqd]]);
        ctrl.get_reals(&ctrl_out, &mut c);
        plant.set_reals(&plant_in, &[c[iu]]);
        let mut row = Vec::with_capacity(1 + y.len() + c.len());
        row.push(t);
        row.extend_from_slice(&y);
        row.extend_from_slice(&c);
        rows.push(row);
        if k < n {
            ctrl.do_step(t, step);
            plant.do_step(t, step);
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

/// The six runs, computed once for all tests of this file, on two threads.
fn runs() -> &'static HashMap<(i32, u8), Run> {
    static RUNS: OnceLock<HashMap<(i32, u8), Run>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let keys: Vec<(i32, u8)> =
            [1u8, 2].iter().flat_map(|&c| MODES.iter().map(move |&(m, _)| (m, c))).collect();
        let runs: HashMap<(i32, u8), Run> = std::thread::scope(|s| {
            let handles: Vec<_> = keys
                .chunks(keys.len().div_ceil(2))
                .map(|chunk| {
                    s.spawn(move || {
                        chunk
                            .iter()
                            .map(|&(m, c)| ((m, c), closed_loop(m, c, STOP, STEP)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles.into_iter().flat_map(|h| h.join().expect("closed loop panicked")).collect()
        });
        for (&(m, c), run) in &runs {
            run.write_csv(&csv_path(m, c));
        }
        runs
    })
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
