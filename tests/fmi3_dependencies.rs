//! fmi3GetVariableDependencies of the PACKAGED FMI 3.0 archives (dist/fmi3/*.fmu; build them
//! first with `cargo run --release --quiet --bin package`) against the ModelStructure of the
//! modelDescription.xml in the same archive, in every mode an instance passes through:
//! Instantiated and Initialization Mode must answer the InitialUnknown dependencies; Event, Step,
//! Continuous-Time Mode and Terminated the Output / ContinuousStateDerivative ones; every other
//! variable (inputs, parameters, time) depends on nothing.
//!
//! The shared library is loaded with dlopen and called through its C symbols, as a master
//! would; the XML is read here with plain string matching, not by the code that wrote it.

use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

type Instance = *mut c_void;
type LogMessage = extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
const OK: c_int = 0;
const FMI3_DEPENDENT: c_int = 5;

extern "C" {
    fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *const c_char;
}
const RTLD_NOW: c_int = 2;
const RTLD_LOCAL: c_int = 0;

extern "C" fn ignore_log(_: *mut c_void, _: c_int, _: *const c_char, _: *const c_char) {}

/// The ModelStructure lists of a description: element name -> (value reference -> dependencies).
type Structure = BTreeMap<String, BTreeMap<u32, Vec<u32>>>;

fn attribute(element: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = element.find(&key)? + key.len();
    let end = start + element[start..].find('"')?;
    Some(element[start..end].to_string())
}

fn model_structure(xml: &str) -> Structure {
    let start = xml.find("<ModelStructure>").expect("ModelStructure");
    let end = xml.find("</ModelStructure>").expect("</ModelStructure>");
    let mut lists = Structure::new();
    for element in xml[start..end].split('<').skip(2).filter(|e| !e.trim().is_empty()) {
        let tag = element.split_whitespace().next().unwrap().to_string();
        let vr: u32 = attribute(element, "valueReference").expect("valueReference").parse().unwrap();
        // Our descriptions always state the attribute (absent would mean "depends on every known").
        let dependencies = attribute(element, "dependencies").unwrap_or_else(|| panic!("{tag} {vr}: no dependencies"));
        let vrs = dependencies.split_whitespace().map(|d| d.parse().unwrap()).collect();
        assert!(lists.entry(tag).or_default().insert(vr, vrs).is_none(), "{vr} listed twice");
    }
    lists
}

/// Every value reference of the description (the model's variables and `time`).
fn value_references(xml: &str) -> Vec<u32> {
    let start = xml.find("<ModelVariables>").unwrap();
    let end = xml.find("</ModelVariables>").unwrap();
    xml[start..end].split('<').filter_map(|e| attribute(e, "valueReference")).map(|v| v.parse().unwrap()).collect()
}

struct Fmu {
    library: *mut c_void,
    xml: String,
    token: CString,
}

impl Fmu {
    fn load(name: &str) -> Fmu {
        let archive = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("dist/fmi3/{name}.fmu"));
        assert!(archive.is_file(), "{} is missing: build the FMUs first with `cargo run --release --quiet --bin package`", archive.display());
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&archive).unwrap()).unwrap();
        let mut xml = String::new();
        zip.by_name("modelDescription.xml").unwrap().read_to_string(&mut xml).unwrap();
        // A directory per load: the tests run in parallel, and rewriting a loaded library breaks it.
        static LOADS: AtomicUsize = AtomicUsize::new(0);
        let load = LOADS.fetch_add(1, Ordering::Relaxed);
        let directory = std::env::temp_dir().join(format!("fmi3_dependencies_{name}_{}_{load}", std::process::id()));
        std::fs::create_dir_all(&directory).unwrap();
        let so = directory.join(format!("{name}.so"));
        let mut binary = Vec::new();
        zip.by_name(&format!("binaries/x86_64-linux/{name}.so")).unwrap().read_to_end(&mut binary).unwrap();
        std::fs::write(&so, binary).unwrap();
        let path = CString::new(so.to_str().unwrap()).unwrap();
        let library = unsafe { dlopen(path.as_ptr(), RTLD_NOW | RTLD_LOCAL) };
        assert!(!library.is_null(), "dlopen {}: {:?}", so.display(), unsafe { CStr::from_ptr(dlerror()) });
        // The mapping outlives the file.
        let _ = std::fs::remove_dir_all(&directory);
        let token = CString::new(attribute(&xml, "instantiationToken").unwrap()).unwrap();
        Fmu { library, xml, token }
    }

    /// The symbol `name` as a function pointer of type `F`.
    unsafe fn symbol<F: Copy>(&self, name: &str) -> F {
        let c = CString::new(name).unwrap();
        let address = dlsym(self.library, c.as_ptr());
        assert!(!address.is_null(), "{name} is not exported");
        std::mem::transmute_copy(&address)
    }

    fn call(&self, name: &str, instance: Instance) {
        let f: extern "C" fn(Instance) -> c_int = unsafe { self.symbol(name) };
        assert_eq!(f(instance), OK, "{name}");
    }

    /// What fmi3GetVariableDependencies answers for `vr`: sorted independents.
    fn dependencies(&self, instance: Instance, vr: u32) -> Vec<u32> {
        type Count = extern "C" fn(Instance, u32, *mut usize) -> c_int;
        type Get = extern "C" fn(Instance, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize) -> c_int;
        let (count, get): (Count, Get) =
            unsafe { (self.symbol("fmi3GetNumberOfVariableDependencies"), self.symbol("fmi3GetVariableDependencies")) };
        let mut n = usize::MAX;
        assert_eq!(count(instance, vr, &mut n), OK, "fmi3GetNumberOfVariableDependencies({vr})");
        let (mut dependent_elements, mut independents, mut independent_elements, mut kinds) =
            (vec![9usize; n], vec![u32::MAX; n], vec![9usize; n], vec![-1 as c_int; n]);
        let status = get(
            instance,
            vr,
            dependent_elements.as_mut_ptr(),
            independents.as_mut_ptr(),
            independent_elements.as_mut_ptr(),
            kinds.as_mut_ptr(),
            n,
        );
        assert_eq!(status, OK, "fmi3GetVariableDependencies({vr})");
        assert!(dependent_elements.iter().chain(&independent_elements).all(|&e| e == 0), "{vr}: scalar element indices");
        assert!(kinds.iter().all(|&k| k == FMI3_DEPENDENT), "{vr}: kinds {kinds:?}");
        independents.sort_unstable();
        independents
    }

    /// Checks every value reference's answer in the current mode: the `lists` of the XML, a
    /// variable in none of them depends on nothing.
    fn check(&self, instance: Instance, mode: &str, lists: &[&str]) {
        let structure = model_structure(&self.xml);
        let mut checked = 0;
        for vr in value_references(&self.xml) {
            let declared: Vec<&Vec<u32>> = lists.iter().filter_map(|l| structure.get(*l).and_then(|m| m.get(&vr))).collect();
            let answer = self.dependencies(instance, vr);
            match declared.first() {
                Some(expected) => {
                    assert!(declared.iter().all(|d| d == expected), "{mode}: {vr} listed with different dependencies");
                    assert_eq!(&answer, *expected, "{mode}: value reference {vr}");
                    checked += 1;
                }
                None => assert!(answer.is_empty(), "{mode}: value reference {vr} is no unknown, yet depends on {answer:?}"),
            }
        }
        assert!(checked > 0, "{mode}: no unknown checked");
    }
}

const INITIAL: &[&str] = &["InitialUnknown"];
const RUNTIME: &[&str] = &["Output", "ContinuousStateDerivative"];

fn co_simulation(name: &str, event_mode_used: bool) {
    let fmu = Fmu::load(name);
    type Instantiate = extern "C" fn(
        *const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const u32, usize, *mut c_void, LogMessage, *mut c_void,
    ) -> Instance;
    type EnterInitialization = extern "C" fn(Instance, bool, f64, f64, bool, f64) -> c_int;
    let instance_name = CString::new("dependencies").unwrap();
    let empty = CString::new("").unwrap();
    unsafe {
        let instantiate: Instantiate = fmu.symbol("fmi3InstantiateCoSimulation");
        let instance = instantiate(instance_name.as_ptr(), fmu.token.as_ptr(), empty.as_ptr(), false, false, event_mode_used, false,
            std::ptr::null(), 0, std::ptr::null_mut(), ignore_log, std::ptr::null_mut());
        assert!(!instance.is_null(), "{name}: fmi3InstantiateCoSimulation");
        fmu.check(instance, "Instantiated", INITIAL);
        let enter: EnterInitialization = fmu.symbol("fmi3EnterInitializationMode");
        assert_eq!(enter(instance, false, 0.0, 0.0, true, 1.0), OK);
        fmu.check(instance, "Initialization Mode", INITIAL);
        fmu.call("fmi3ExitInitializationMode", instance);
        if event_mode_used {
            fmu.check(instance, "Event Mode", RUNTIME);
            fmu.call("fmi3EnterStepMode", instance);
        }
        fmu.check(instance, "Step Mode", RUNTIME);
        fmu.call("fmi3Terminate", instance);
        fmu.check(instance, "Terminated", RUNTIME);
        fmu.call("fmi3Reset", instance);
        fmu.check(instance, "Instantiated after fmi3Reset", INITIAL);
        let free: extern "C" fn(Instance) = fmu.symbol("fmi3FreeInstance");
        free(instance);
    }
}

#[test]
fn plant_co_simulation_answers_the_description_in_every_mode() {
    co_simulation("LuGreBallScrew", false);
    co_simulation("LuGreBallScrew", true);
}

#[test]
fn controller_co_simulation_answers_the_description_in_every_mode() {
    co_simulation("FrictionController", false);
    co_simulation("FrictionController", true);
}

#[test]
fn plant_model_exchange_answers_the_description_in_every_mode() {
    let fmu = Fmu::load("LuGreBallScrew");
    type Instantiate = extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, LogMessage) -> Instance;
    type EnterInitialization = extern "C" fn(Instance, bool, f64, f64, bool, f64) -> c_int;
    let instance_name = CString::new("dependencies").unwrap();
    let empty = CString::new("").unwrap();
    unsafe {
        let instantiate: Instantiate = fmu.symbol("fmi3InstantiateModelExchange");
        let instance =
            instantiate(instance_name.as_ptr(), fmu.token.as_ptr(), empty.as_ptr(), false, false, std::ptr::null_mut(), ignore_log);
        assert!(!instance.is_null(), "fmi3InstantiateModelExchange");
        fmu.check(instance, "Instantiated", INITIAL);
        let enter: EnterInitialization = fmu.symbol("fmi3EnterInitializationMode");
        assert_eq!(enter(instance, false, 0.0, 0.0, false, 0.0), OK);
        fmu.check(instance, "Initialization Mode", INITIAL);
        fmu.call("fmi3ExitInitializationMode", instance);
        fmu.check(instance, "Event Mode", RUNTIME);
        fmu.call("fmi3EnterContinuousTimeMode", instance);
        fmu.check(instance, "Continuous-Time Mode", RUNTIME);
        fmu.call("fmi3Terminate", instance);
        fmu.check(instance, "Terminated", RUNTIME);
        let free: extern "C" fn(Instance) = fmu.symbol("fmi3FreeInstance");
        free(instance);
    }
}

/// The states and derivatives the issue found unanswered or mixed: q's initial dependency is q0
/// alone, and qddot / zdot report theirs (ModelStructure declares them).
#[test]
fn plant_initial_and_runtime_lists_differ_as_declared() {
    let structure = model_structure(&Fmu::load("LuGreBallScrew").xml);
    use frictionfmu::models::lugre_ball_screw::Var;
    let q = Var::q as u32;
    assert_eq!(structure["InitialUnknown"][&q], vec![Var::q0 as u32]);
    assert_eq!(structure["Output"][&q], vec![q]);
    for derivative in [Var::qddot as u32, Var::zdot as u32] {
        assert!(!structure["ContinuousStateDerivative"][&derivative].is_empty());
        assert!(!structure["InitialUnknown"][&derivative].is_empty());
    }
}
