//! Opening an FMU archive with the `fmi` crate: its FMI version from modelDescription.xml, the
//! import, and the variables by name.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi3::import::Fmi3Import;
use fmi::traits::FmiImport;
use std::io::{Cursor, Read};
use std::path::Path;

/// How the master sets and reads a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// FMI 2.0 Real, FMI 3.0 Float64
    Real,
    /// FMI 2.0 Integer, FMI 3.0 Int32
    Integer,
    /// any other type: named in errors, never set
    Other,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Input,
    Output,
    Parameter,
    Other,
}

#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
}

pub enum Import {
    Fmi2(Fmi2Import),
    Fmi3(Fmi3Import),
}

/// An imported archive and its variables in modelDescription.xml order.
pub struct Archive {
    pub import: Import,
    pub model_name: String,
    pub variables: Vec<Variable>,
}

impl Archive {
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(|v| v.causality == Causality::Output && v.kind == Kind::Real)
    }
}

fn read_description(bytes: &[u8]) -> Result<String, String> {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| format!("not an FMU archive (zip): {e}"))?;
    let mut entry = zip
        .by_name("modelDescription.xml")
        .map_err(|_| "not an FMU archive: no modelDescription.xml".to_string())?;
    let mut xml = String::new();
    entry.read_to_string(&mut xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    Ok(xml)
}

/// The value of attribute `name` of the first element `element` of `xml` (no XML parser: the
/// version is needed before the crate's typed parse, which differs between 2.0 and 3.0).
fn attribute(xml: &str, element: &str, name: &str) -> Option<String> {
    let start = xml.find(&format!("<{element}"))?;
    let tag = &xml[start..start + xml[start..].find('>')?];
    let key = format!("{name}=\"");
    let at = tag.find(&format!(" {key}")).or_else(|| tag.find(&format!("\n{key}")))? + 1 + key.len();
    Some(tag[at..at + tag[at..].find('"')?].to_string())
}

/// fmi 0.8.0 (fmi-schema 0.8.0) parses FMI 3.0 variables with `strict(unknown_attribute)` and
/// lacks some attributes that fmi3Variable.xsd allows (Float64 `unit`, `nominal`, ...): the
/// import fails with `unknown field "unit" in element "FmiFloat64"`. This names such a field.
fn unknown_field(error: &str) -> Option<String> {
    let rest = &error[error.find("unknown field \"")? + 15..];
    Some(rest[..rest.find('"')?].to_string())
}

/// `xml` without the attribute `field="..."` wherever it appears.
fn without_attribute(xml: &str, field: &str) -> String {
    let key = format!(" {field}=\"");
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(i) = rest.find(&key) {
        out.push_str(&rest[..i]);
        let after = &rest[i + key.len()..];
        rest = after.find('"').map_or("", |end| &after[end + 1..]);
    }
    out.push_str(rest);
    out
}

/// The import of an archive extracted in part: every entry but the binaries of other
/// platforms (three platforms' binaries are most of our archives' bytes, and inflating them was
/// half of a short batch's instructions). The description is `xml` (that of the archive, or a
/// patched copy, see `import3`). Entry names that would leave the folder are refused.
fn import<Imp: FmiImport>(bytes: &[u8], xml: &str) -> Result<Imp, String> {
    let dir = tempfile::Builder::new().prefix("fmi-rs").tempdir().map_err(|e| format!("cannot make a folder to extract into: {e}"))?;
    let import = Imp::new(dir, xml).map_err(|e| e.to_string())?;
    // binaries/<this platform>/ (the crate's own choice of folder; any identifier names it).
    let host = import.shared_lib_path("x").ok().and_then(|p| p.parent().map(|f| format!("{}/", f.to_string_lossy())));
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| format!("not an FMU archive (zip): {e}"))?;
    let root = import.archive_path().to_path_buf();
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| format!("archive entry {i}: {e}"))?;
        let name = entry.name().replace('\\', "/");
        let elsewhere = name.starts_with("binaries/") && host.as_ref().is_some_and(|h| !name.starts_with(h.as_str()));
        if elsewhere {
            continue;
        }
        let relative = entry.enclosed_name().ok_or_else(|| format!("archive entry {name:?} would be extracted outside the FMU's folder"))?;
        let target = root.join(relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(|e| format!("{}: {e}", target.display()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        let mut file = std::fs::File::create(&target).map_err(|e| format!("{}: {e}", target.display()))?;
        std::io::copy(&mut entry, &mut file).map_err(|e| format!("extracting {name}: {e}"))?;
    }
    Ok(import)
}

/// Imports an FMI 3.0 archive; for the crate's unknown-attribute limitation (see
/// `unknown_field`) with a description that lacks those attributes, which only describe units
/// and scaling, never values.
fn import3(bytes: &[u8], xml: &str) -> Result<Fmi3Import, String> {
    use fmi::schema::traits::FmiModelDescription;
    let mut xml = xml.to_string();
    let mut dropped = Vec::new();
    loop {
        match fmi::fmi3::schema::Fmi3ModelDescription::deserialize(&xml) {
            Ok(_) => return import(bytes, &xml),
            Err(e) => {
                let text = e.to_string();
                match unknown_field(&text) {
                    Some(field) if !dropped.contains(&field) && dropped.len() < 16 => {
                        xml = without_attribute(&xml, &field);
                        dropped.push(field);
                    }
                    _ => return Err(text),
                }
            }
        }
    }
}

/// Position of each variable's declaration in the description, to list FMI 3.0 variables in
/// document order (the crate groups them by type).
fn document_order(xml: &str, name: &str) -> usize {
    let from = xml.find("<ModelVariables").unwrap_or(0);
    xml[from..].find(&format!(" name=\"{name}\"")).map_or(usize::MAX, |i| from + i)
}

pub fn open(path: &Path) -> Result<Archive, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let xml = read_description(&bytes)?;
    let version = attribute(&xml, "fmiModelDescription", "fmiVersion")
        .ok_or("modelDescription.xml has no fmiVersion")?;
    let model_name = attribute(&xml, "fmiModelDescription", "modelName").unwrap_or_default();
    if version.starts_with("2.") {
        if !xml.contains("<CoSimulation") {
            return Err(format!("{model_name} (FMI {version}) has no Co-Simulation interface"));
        }
        let import: Fmi2Import = import(&bytes, &xml)?;
        use fmi::fmi2::schema::{Causality as C, ScalarVariableElement as E};
        let variables = import
            .model_description()
            .get_model_variables()
            .map(|v| Variable {
                name: v.name.clone(),
                vr: v.value_reference,
                kind: match v.elem {
                    E::Real(_) => Kind::Real,
                    E::Integer(_) => Kind::Integer,
                    _ => Kind::Other,
                },
                causality: match v.causality {
                    C::Input => Causality::Input,
                    C::Output => Causality::Output,
                    C::Parameter => Causality::Parameter,
                    _ => Causality::Other,
                },
            })
            .collect();
        Ok(Archive { import: Import::Fmi2(import), model_name, variables })
    } else if version.starts_with("3.") {
        if !xml.contains("<CoSimulation") {
            return Err(format!("{model_name} (FMI {version}) has no Co-Simulation interface"));
        }
        let import = import3(&bytes, &xml)?;
        use fmi::fmi3::schema::{Causality as C, VariableType as T};
        let mut variables: Vec<Variable> = import
            .model_description()
            .model_variables
            .iter_abstract()
            .map(|v| Variable {
                name: v.name().to_string(),
                vr: v.value_reference(),
                kind: match v.data_type() {
                    T::FmiFloat64 => Kind::Real,
                    T::FmiInt32 => Kind::Integer,
                    _ => Kind::Other,
                },
                causality: match v.causality() {
                    C::Input => Causality::Input,
                    C::Output => Causality::Output,
                    C::Parameter => Causality::Parameter,
                    _ => Causality::Other,
                },
            })
            .collect();
        variables.sort_by_key(|v| document_order(&xml, &v.name));
        Ok(Archive { import: Import::Fmi3(import), model_name, variables })
    } else {
        Err(format!("{model_name}: FMI version {version} is not supported (2.0 and 3.0 are)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_and_unknown_fields_are_found() {
        let xml = "<?xml?>\n<fmiModelDescription\n  fmiVersion=\"3.0\" modelName=\"M\">";
        assert_eq!(attribute(xml, "fmiModelDescription", "fmiVersion").as_deref(), Some("3.0"));
        assert_eq!(attribute(xml, "fmiModelDescription", "modelName").as_deref(), Some("M"));
        assert_eq!(attribute(xml, "fmiModelDescription", "guid"), None);
        let e = "bad: unknown field \"unit\" in element \"FmiFloat64\"";
        assert_eq!(unknown_field(e).as_deref(), Some("unit"));
        assert_eq!(without_attribute("<a unit=\"s\" b=\"1\"/><c unit=\"m\"/>", "unit"), "<a b=\"1\"/><c/>");
    }
}
