//! dist/BallScrewServo.ssp: the closed loop as an SSP 1.0 system, generated from the variable
//! tables (no hand-written XML). The archive holds
//! - SystemStructure.ssd, the system an SSP engine loads by default: components `plant` and
//!   `ctrl` (their FMI 2.0 archives in resources/), every output and parameter and the connected
//!   inputs as connectors, the three connections of the contract, the units, and a default
//!   experiment of 20 s at 4 ms (OSP annotation for libcosim). Each component binds one parameter
//!   set, case 1: resources/case1/{plant,ctrl}.ssv (set name `case1`, names as in the FMUs);
//! - Case2.ssd, the same system binding resources/case2/{plant,ctrl}.ssv (set name `case2`);
//! - the two cases as unbound system-level sets resources/case1.ssv and resources/case2.ssv, with
//!   names prefixed by the component (`ctrl.computation_delay`), for engines that take one set for
//!   the whole system (fmpy's `simulate_ssp(parameter_set=...)`).
//!
//! One binding per component and structure: SSP 1.0 applies every ParameterBinding in order, so a
//! second binding in SystemStructure.ssd would override the first, while an engine that takes
//! one named set would see several. With one, every engine reads the same default (docs/ssp.md).
//! Both cases set ctrl.computation_delay = 1, so the loop is the same in Gauss-Seidel and Jacobi
//! engines (every SSP engine we know steps Jacobi).

use frictionfmu::plant::cases;
use frictionfmu::variables::{Causality, VarType, Variable, UNITS};

const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// A component of the system: its name in the SSD, its FMU, and its variables.
pub struct Component {
    pub name: &'static str,
    pub identifier: &'static str,
    pub variables: &'static [Variable],
}

/// The contract's connections: (start element, connector) -> (end element, connector).
const CONNECTIONS: [(&str, &str, &str, &str); 3] =
    [("plant", "q", "ctrl", "q"), ("plant", "qdot", "ctrl", "qdot"), ("ctrl", "u", "plant", "u")];


fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Shortest decimal that reads back as `x` (Rust's `{:?}` for f64).
fn number(x: f64) -> String {
    format!("{x:?}")
}

/// One parameter set: (name, type, value) triples.
fn parameter_set(set_name: &str, parameters: &[(String, VarType, f64)]) -> String {
    let mut xml = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet xmlns:ssv=\"{SSV}\" version=\"1.0\" name=\"{set_name}\">\n  <ssv:Parameters>\n"
    );
    for (name, var_type, value) in parameters {
        let element = match var_type {
            VarType::Real => format!("<ssv:Real value=\"{}\"/>", number(*value)),
            VarType::Integer => format!("<ssv:Integer value=\"{}\"/>", *value as i64),
        };
        xml.push_str(&format!("    <ssv:Parameter name=\"{}\">{element}</ssv:Parameter>\n", escape(name)));
    }
    xml.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    xml
}

/// The parameters each case sets on each component (unprefixed names).
fn case_parameters(case: u8, component: &Component) -> Vec<(String, VarType, f64)> {
    let v = component.variables;
    match component.name {
        // The plant parameters the cases set (frictionfmu::plant::cases): case 1 at their start
        // values, case 2 scaled (the paper's friction mismatch; the controller keeps the nominal ones).
        "plant" => cases::plant_values(case).iter().map(|&(var, x)| (v[var.index()].name.to_string(), VarType::Real, x)).collect(),
        _ => vec![("computation_delay".to_string(), VarType::Integer, 1.0)],
    }
}

fn unit_definitions(components: &[Component]) -> String {
    let mut used: Vec<&str> = Vec::new();
    for (component, v) in components.iter().flat_map(|c| c.variables.iter().map(move |v| (c.name, v))) {
        if !is_connector(component, v) {
            continue;
        }
        if let Some(unit) = v.unit {
            if !used.contains(&unit) {
                used.push(unit);
            }
        }
    }
    let mut xml = String::from("  <ssd:Units>\n");
    for (name, exponents) in UNITS.iter().filter(|(name, _)| used.contains(name)) {
        let attributes: String = ["kg", "m", "s", "rad"]
            .iter()
            .zip(exponents)
            .filter(|(_, e)| **e != 0)
            .map(|(base, e)| format!(" {base}=\"{e}\""))
            .collect();
        xml.push_str(&format!("    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attributes}/></ssc:Unit>\n", escape(name)));
    }
    xml.push_str("  </ssd:Units>\n");
    xml
}

/// The connectors of a component: outputs, parameters and the inputs that a connection drives.
/// The unconnected inputs (T_load, the external reference) are left out: fmpy 0.3.32's SSP
/// wiring gives an unconnected input the source of the connection listed before it, so listing
/// them would feed u into T_load; they keep their start values.
fn is_connector(component: &str, v: &Variable) -> bool {
    match v.causality {
        Causality::Input => CONNECTIONS.iter().any(|(_, _, end, connector)| *end == component && *connector == v.name),
        Causality::Output | Causality::Parameter => true,
        Causality::Local => false,
    }
}

fn connectors(component: &str, variables: &[Variable]) -> String {
    let mut xml = String::from("        <ssd:Connectors>\n");
    for v in variables.iter().filter(|v| is_connector(component, v)) {
        let kind = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
            Causality::Local => unreachable!("locals are not connectors"),
        };
        let unit = v.unit.map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
        let var_type = match v.var_type {
            VarType::Real => format!("<ssc:Real{unit}/>"),
            VarType::Integer => "<ssc:Integer/>".to_string(),
        };
        xml.push_str(&format!(
            "          <ssd:Connector name=\"{}\" kind=\"{kind}\" description=\"{}\">{var_type}</ssd:Connector>\n",
            escape(v.name),
            escape(v.description)
        ));
    }
    xml.push_str("        </ssd:Connectors>\n");
    xml
}

/// The system structures of the archive: (file, name, the case its components bind).
/// SystemStructure.ssd, the default of SSP 1.0, is case 1.
const STRUCTURES: [(&str, &str, u8); 2] =
    [("SystemStructure.ssd", "BallScrewServo", 1), ("Case2.ssd", "BallScrewServo_case2", 2)];

/// A system structure whose components bind the parameter sets of `case` (and nothing else).
fn system_structure(components: &[Component], name: &str, case: u8) -> String {
    let mut xml = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription xmlns:ssd=\"{SSD}\" xmlns:ssc=\"{SSC}\" xmlns:osp=\"{OSP}\" version=\"1.0\" name=\"{name}\">\n  <ssd:System name=\"BallScrewServo\" description=\"Ball-screw servo with LuGre friction (plant) and the friction-compensating controller (ctrl), wired as in the interface contract\">\n    <ssd:Elements>\n"
    );
    for c in components {
        xml.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n",
            c.name, c.identifier
        ));
        xml.push_str(&connectors(c.name, c.variables));
        xml.push_str(&format!(
            "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding source=\"resources/case{case}/{}.ssv\"/>\n        </ssd:ParameterBindings>\n      </ssd:Component>\n",
            c.name
        ));
    }
    xml.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (start, start_connector, end, end_connector) in CONNECTIONS {
        xml.push_str(&format!(
            "      <ssd:Connection startElement=\"{start}\" startConnector=\"{start_connector}\" endElement=\"{end}\" endConnector=\"{end_connector}\"/>\n"
        ));
    }
    xml.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    xml.push_str(&unit_definitions(components));
    xml.push_str(
        "  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"20\">\n    <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"0.004\"/></osp:Algorithm>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n",
    );
    xml
}

/// Every file of the SSP archive but the FMUs: (path in the archive, content).
pub fn documents(components: &[Component]) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> =
        STRUCTURES.iter().map(|(file, name, case)| (file.to_string(), system_structure(components, name, *case))).collect();
    for case in [1u8, 2] {
        let set_name = format!("case{case}");
        let mut system_set = Vec::new();
        for c in components {
            let parameters = case_parameters(case, c);
            system_set.extend(parameters.iter().map(|(n, t, x)| (format!("{}.{n}", c.name), *t, *x)));
            files.push((format!("resources/case{case}/{}.ssv", c.name), parameter_set(&set_name, &parameters)));
        }
        files.push((format!("resources/case{case}.ssv"), parameter_set(&set_name, &system_set)));
    }
    files
}
