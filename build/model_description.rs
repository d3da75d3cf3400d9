// Renders modelDescription.xml (FMI 2.0 Co-Simulation) from a model's variable table.
// Included by build.rs; the rendered text is embedded in the library, so the XML and
// the binary come from the same declaration.

use std::io::Cursor;

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

use crate::variables::{Causality, ModelInfo, VarType, Variability, Variable, UNITS};

/// Placeholder replaced by the GUID once the rest of the description is hashed.
const GUID_PLACEHOLDER: &str = "@GUID@";

pub struct Rendered {
    pub xml: String,
    pub guid: String,
}

/// Where a variable sits in the XML (1-based), as ModelStructure indices need.
fn index_of(info: &ModelInfo, name: &str) -> usize {
    match info.variables.iter().position(|v| v.name == name) {
        Some(i) => i + 1,
        None => panic!("{}: dependency on unknown variable '{name}'", info.model_identifier),
    }
}

fn check_table(info: &ModelInfo) {
    for (i, v) in info.variables.iter().enumerate() {
        assert_eq!(v.value_reference as usize, i, "{}: value references must be the table order", v.name);
        if let Some(unit) = v.unit {
            assert!(UNITS.iter().any(|(u, _)| *u == unit), "{}: unit '{unit}' missing from UNITS", v.name);
        }
        match v.causality {
            Causality::Parameter | Causality::Input => {
                assert!(v.start.is_some(), "{}: parameters and inputs need a start value", v.name)
            }
            Causality::Output => assert!(v.start.is_none(), "{}: outputs are calculated", v.name),
        }
        for dep in v.depends_on {
            let d = &info.variables[index_of(info, dep) - 1];
            assert!(d.causality == Causality::Input, "{}: output dependency {dep} must be an input", v.name);
        }
        for dep in v.initial_depends_on {
            let d = &info.variables[index_of(info, dep) - 1];
            assert!(d.causality != Causality::Output, "{}: initial dependency {dep} must not be an output", v.name);
        }
    }
}

fn format_real(x: f64) -> String {
    // Debug formatting round-trips exactly and is valid xs:double ("0.246", "1e-10").
    format!("{x:?}")
}

fn format_start(v: &Variable, x: f64) -> String {
    match v.var_type {
        VarType::Real => format_real(x),
        VarType::Integer => format!("{}", x as i64),
    }
}

fn dependency_list(info: &ModelInfo, names: &[&str]) -> String {
    let mut indices: Vec<usize> = names.iter().map(|n| index_of(info, n)).collect();
    indices.sort_unstable();
    indices.dedup();
    indices.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusError", "Errors: misuse of the FMI API, invalid values, failed steps"),
    ("logStatusWarning", "Warnings: accepted calls that deserve attention"),
    ("logEvents", "Lifecycle events: instantiate, initialise, terminate, reset"),
    ("logAll", "Everything, including per-call debug messages"),
];

fn write_description(info: &ModelInfo, guid: &str) -> std::io::Result<String> {
    let mut w = Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let n_vars = info.variables.len();
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", "2.0"),
            ("modelName", info.model_name),
            ("guid", guid),
            ("description", info.description),
            ("generationTool", concat!("frictionfmu ", env!("CARGO_PKG_VERSION"))),
            ("variableNamingConvention", "flat"),
            ("numberOfEventIndicators", "0"),
        ])
        .write_inner_content(|w| {
            w.create_element("CoSimulation")
                .with_attributes([
                    ("modelIdentifier", info.model_identifier),
                    ("needsExecutionTool", "false"),
                    ("canHandleVariableCommunicationStepSize", "true"),
                    ("canInterpolateInputs", "false"),
                    ("maxOutputDerivativeOrder", "0"),
                    ("canRunAsynchronuously", "false"),
                    ("canBeInstantiatedOnlyOncePerProcess", "false"),
                    ("canNotUseMemoryManagementFunctions", "true"),
                    ("canGetAndSetFMUstate", "true"),
                    ("canSerializeFMUstate", "true"),
                    ("providesDirectionalDerivative", "false"),
                ])
                .write_empty()?;
            w.create_element("UnitDefinitions").write_inner_content(|w| {
                for (name, exponents) in UNITS {
                    if !info.variables.iter().any(|v| v.unit == Some(*name)) {
                        continue;
                    }
                    w.create_element("Unit").with_attribute(("name", *name)).write_inner_content(|w| {
                        let labels = ["kg", "m", "s", "rad"];
                        let values: Vec<String> = exponents.iter().map(|e| e.to_string()).collect();
                        let attrs = labels
                            .iter()
                            .zip(values.iter())
                            .zip(exponents.iter())
                            .filter(|(_, e)| **e != 0)
                            .map(|((l, v), _)| (*l, v.as_str()));
                        w.create_element("BaseUnit").with_attributes(attrs).write_empty()?;
                        Ok(())
                    })?;
                }
                Ok(())
            })?;
            w.create_element("LogCategories").write_inner_content(|w| {
                for (name, description) in LOG_CATEGORIES {
                    w.create_element("Category")
                        .with_attributes([("name", *name), ("description", *description)])
                        .write_empty()?;
                }
                Ok(())
            })?;
            w.create_element("DefaultExperiment")
                .with_attributes([("startTime", "0"), ("stopTime", "20"), ("stepSize", "0.004")])
                .write_empty()?;
            w.create_element("ModelVariables").write_inner_content(|w| {
                for (i, v) in info.variables.iter().enumerate() {
                    w.write_event(Event::Comment(quick_xml::events::BytesText::new(&format!(" index {} ", i + 1))))?;
                    let vr = v.value_reference.to_string();
                    let mut attrs = vec![
                        ("name", v.name),
                        ("valueReference", vr.as_str()),
                        ("causality", causality_name(v.causality)),
                        ("variability", variability_name(v.variability)),
                    ];
                    match v.causality {
                        Causality::Parameter => attrs.push(("initial", "exact")),
                        Causality::Output => attrs.push(("initial", "calculated")),
                        Causality::Input => {}
                    }
                    if !v.description.is_empty() {
                        attrs.push(("description", v.description));
                    }
                    w.create_element("ScalarVariable").with_attributes(attrs).write_inner_content(|w| {
                        let type_name = match v.var_type {
                            VarType::Real => "Real",
                            VarType::Integer => "Integer",
                        };
                        let start = v.start.map(|s| format_start(v, s));
                        let min = v.min.map(|s| format_start(v, s));
                        let max = v.max.map(|s| format_start(v, s));
                        let mut attrs: Vec<(&str, &str)> = Vec::new();
                        if let Some(unit) = v.unit {
                            attrs.push(("unit", unit));
                        }
                        if let Some(min) = &min {
                            attrs.push(("min", min));
                        }
                        if let Some(max) = &max {
                            attrs.push(("max", max));
                        }
                        if let Some(start) = &start {
                            attrs.push(("start", start));
                        }
                        w.create_element(type_name).with_attributes(attrs).write_empty()?;
                        Ok(())
                    })?;
                }
                Ok(())
            })?;
            w.create_element("ModelStructure").write_inner_content(|w| {
                let outputs: Vec<(usize, &Variable)> = info
                    .variables
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.causality == Causality::Output)
                    .collect();
                w.create_element("Outputs").write_inner_content(|w| {
                    for (i, v) in &outputs {
                        let index = (i + 1).to_string();
                        let deps = dependency_list(info, v.depends_on);
                        w.create_element("Unknown")
                            .with_attributes([("index", index.as_str()), ("dependencies", deps.as_str())])
                            .write_empty()?;
                    }
                    Ok(())
                })?;
                w.create_element("InitialUnknowns").write_inner_content(|w| {
                    for (i, v) in &outputs {
                        let index = (i + 1).to_string();
                        let mut names: Vec<&str> = v.initial_depends_on.to_vec();
                        names.extend_from_slice(v.depends_on);
                        let deps = dependency_list(info, &names);
                        w.create_element("Unknown")
                            .with_attributes([("index", index.as_str()), ("dependencies", deps.as_str())])
                            .write_empty()?;
                    }
                    Ok(())
                })?;
                Ok(())
            })?;
            let _ = n_vars;
            Ok(())
        })?;
    let mut xml = String::from_utf8(w.into_inner().into_inner()).expect("UTF-8");
    xml.push('\n');
    Ok(xml)
}

/// 128-bit FNV-1a (two 64-bit lanes) of the text, as a GUID string.
fn guid_of(text: &str) -> String {
    let mut a: u64 = 0xcbf2_9ce4_8422_2325;
    let mut b: u64 = 0x6c62_272e_07bb_0142;
    for byte in text.bytes() {
        a = (a ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
        b = (b ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(17);
    }
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

pub fn render(info: &ModelInfo) -> Rendered {
    check_table(info);
    let template = write_description(info, GUID_PLACEHOLDER).expect("writing to memory");
    let guid = guid_of(&template);
    let xml = template.replacen(GUID_PLACEHOLDER, &guid, 1);
    Rendered { xml, guid }
}
