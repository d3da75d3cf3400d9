// What the FMI 2.0 and FMI 3.0 modelDescription.xml have in common: the checks of the
// variable table, number formats, units, log categories, the default experiment and the
// GUID / instantiationToken (a hash of the description). Included by build.rs.

use std::io::Cursor;

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

use crate::variables::{Causality, ModelInfo, VarType, Variability, Variable, UNITS};

pub type XmlWriter = Writer<Cursor<Vec<u8>>>;

/// Placeholder replaced by the GUID once the rest of the description is hashed.
pub const GUID_PLACEHOLDER: &str = "@GUID@";

pub struct Rendered {
    pub xml: String,
    pub guid: String,
}

/// The variable named `name` and its position in the table.
pub fn position_of(info: &ModelInfo, name: &str) -> usize {
    match info.variables.iter().position(|v| v.name == name) {
        Some(i) => i,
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
            Causality::Output | Causality::Local => assert!(v.start.is_none(), "{}: outputs and locals are calculated", v.name),
        }
        // The knowns of Model Exchange and Co-Simulation (FMI 2.0 2.2.8, FMI 3.0 2.4.8): inputs and
        // continuous states.
        for dep in v.depends_on {
            let d = &info.variables[position_of(info, dep)];
            assert!(d.causality == Causality::Input || info.is_state(d), "{}: dependency {dep} must be an input or a state", v.name);
        }
        if let Some(state) = v.derivative_of {
            let s = &info.variables[position_of(info, state)];
            assert!(s.var_type == VarType::Real && v.var_type == VarType::Real, "{}: derivative of {state}: both must be Real", v.name);
        }
        for dep in v.initial_depends_on {
            let d = &info.variables[position_of(info, dep)];
            assert!(d.causality != Causality::Output, "{}: initial dependency {dep} must not be an output", v.name);
        }
    }
}

/// A number as the XML writes it: Integer variables as integers, Real ones so that they
/// round-trip exactly (Debug formatting is valid xs:double: "0.246", "1e-10").
pub fn format_number(v: &Variable, x: f64) -> String {
    match v.var_type {
        VarType::Real => format!("{x:?}"),
        VarType::Integer => format!("{}", x as i64),
    }
}

/// `unit`, `min`, `max`, `start` as present, in that order.
pub fn value_attributes(v: &Variable) -> Vec<(&'static str, String)> {
    let mut attrs = Vec::new();
    if let Some(unit) = v.unit {
        attrs.push(("unit", unit.to_string()));
    }
    for (key, value) in [("min", v.min), ("max", v.max), ("start", v.start)] {
        if let Some(x) = value {
            attrs.push((key, format_number(v, x)));
        }
    }
    attrs
}

/// `derivative` (FMI 2.0: the state's 1-based index; FMI 3.0: its value reference), if `v` is
/// a state derivative.
pub fn derivative_attribute(info: &ModelInfo, v: &Variable, number: impl Fn(usize) -> usize) -> Option<(&'static str, String)> {
    v.derivative_of.map(|state| ("derivative", number(position_of(info, state)).to_string()))
}

/// Space-separated numbers of the named variables, sorted, each once.
pub fn dependency_list(info: &ModelInfo, names: &[&str], number: impl Fn(usize) -> usize) -> String {
    let mut numbers: Vec<usize> = names.iter().map(|n| number(position_of(info, n))).collect();
    numbers.sort_unstable();
    numbers.dedup();
    numbers.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
}

/// The outputs with their position in the table.
pub fn outputs(info: &ModelInfo) -> Vec<(usize, &'static Variable)> {
    info.variables.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).collect()
}

/// The state derivatives with their position in the table, in the order of the state vector.
pub fn state_derivatives(info: &ModelInfo) -> Vec<(usize, &'static Variable)> {
    info.variables.iter().enumerate().filter(|(_, v)| v.derivative_of.is_some()).collect()
}

/// The initial unknowns (FMI 2.0 2.2.8, FMI 3.0 2.4.8.3): the outputs and the state derivatives,
/// all calculated (the states are outputs here), in table order.
pub fn initial_unknowns(info: &ModelInfo) -> Vec<(usize, &'static Variable)> {
    let listed = |v: &Variable| v.causality == Causality::Output || v.derivative_of.is_some();
    info.variables.iter().enumerate().filter(|(_, v)| listed(v)).collect()
}

/// What an unknown depends on during initialisation: its initial dependencies and the inputs
/// among its direct ones (the states are calculated then, so they are no knowns).
pub fn initial_dependencies(info: &ModelInfo, v: &Variable) -> Vec<&'static str> {
    let mut names: Vec<&str> = v.initial_depends_on.to_vec();
    let is_input = |name: &str| info.variables[position_of(info, name)].causality == Causality::Input;
    names.extend(v.depends_on.iter().copied().filter(|name| is_input(name)));
    names
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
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

/// name, valueReference, causality, variability, initial (where stated) and description (if any),
/// the same in both versions.
pub fn variable_attributes<'a>(v: &Variable, vr: &'a str) -> Vec<(&'static str, &'a str)> {
    let mut attrs = vec![
        ("name", v.name),
        ("valueReference", vr),
        ("causality", causality_name(v.causality)),
        ("variability", variability_name(v.variability)),
    ];
    if let Some(initial) = initial_name(v.causality) {
        attrs.push(("initial", initial));
    }
    if !v.description.is_empty() {
        attrs.push(("description", v.description));
    }
    attrs
}

/// `initial` where the description states it: parameters exact, outputs calculated; inputs
/// take the default (exact).
fn initial_name(c: Causality) -> Option<&'static str> {
    match c {
        Causality::Parameter => Some("exact"),
        Causality::Output | Causality::Local => Some("calculated"),
        Causality::Input => None,
    }
}

pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusError", "Errors: misuse of the FMI API, invalid values, failed steps"),
    ("logStatusWarning", "Warnings: accepted calls that deserve attention"),
    ("logEvents", "Lifecycle events: instantiate, initialise, terminate, reset"),
    ("logAll", "Everything, including per-call debug messages"),
];

pub fn start_document() -> std::io::Result<XmlWriter> {
    let mut w = Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    Ok(w)
}

pub fn finish_document(w: XmlWriter) -> String {
    let mut xml = String::from_utf8(w.into_inner().into_inner()).expect("UTF-8");
    xml.push('\n');
    xml
}

/// `<UnitDefinitions>` of the units the variables use, and of `extra` ones.
pub fn write_units(w: &mut XmlWriter, info: &ModelInfo, extra: &[&str]) -> std::io::Result<()> {
    w.create_element("UnitDefinitions").write_inner_content(|w| {
        for (name, exponents) in UNITS {
            if !info.variables.iter().any(|v| v.unit == Some(*name)) && !extra.contains(name) {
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
    Ok(())
}

/// `<LogCategories>` and `<DefaultExperiment>`, the same in both versions.
pub fn write_log_categories_and_experiment(w: &mut XmlWriter) -> std::io::Result<()> {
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
    Ok(())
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

/// Checks the table, writes the description with `write` and puts its hash in as the GUID.
pub fn render(info: &ModelInfo, write: fn(&ModelInfo, &str) -> std::io::Result<String>) -> Rendered {
    check_table(info);
    let template = write(info, GUID_PLACEHOLDER).expect("writing to memory");
    let guid = guid_of(&template);
    let xml = template.replacen(GUID_PLACEHOLDER, &guid, 1);
    Rendered { xml, guid }
}
