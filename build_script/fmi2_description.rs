// Renders modelDescription.xml (FMI 2.0: Co-Simulation, and Model Exchange where the model declares
// it) from a model's variable table.
// Included by build.rs; the rendered text is embedded in the library, so the XML and
// the binary come from the same declaration.

use quick_xml::events::{BytesText, Event};

use crate::description_parts::*;
use crate::variables::{ModelInfo, VarType};

fn write_description(info: &ModelInfo, guid: &str) -> std::io::Result<String> {
    let mut w = start_document()?;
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
            // FMI 2.0 section 3.3: Model Exchange in the same archive, over the same binary.
            if info.model_exchange {
                w.create_element("ModelExchange")
                    .with_attributes([
                        ("modelIdentifier", info.model_identifier),
                        ("needsExecutionTool", "false"),
                        ("completedIntegratorStepNotNeeded", "true"),
                        ("canBeInstantiatedOnlyOncePerProcess", "false"),
                        ("canNotUseMemoryManagementFunctions", "true"),
                        ("canGetAndSetFMUstate", "true"),
                        ("canSerializeFMUstate", "true"),
                        ("providesDirectionalDerivative", "true"),
                    ])
                    .write_empty()?;
            }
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
            write_units(w, info, &[])?;
            write_log_categories_and_experiment(w, info)?;
            if !info.study_cases.is_empty() {
                w.create_element("VendorAnnotations").write_inner_content(|w| {
                    w.create_element("Tool")
                        .with_attribute(("name", ANNOTATION_TOOL))
                        .write_inner_content(|w| write_study_cases(w, info))?;
                    Ok(())
                })?;
            }
            // ModelStructure and `derivative` refer to variables by their 1-based index in
            // ModelVariables, which lists them in value-reference order.
            let index = |vr: u32| vr + 1;
            w.create_element("ModelVariables").write_inner_content(|w| {
                for (i, v) in info.variables.iter().enumerate() {
                    w.write_event(Event::Comment(BytesText::new(&format!(" index {} ", i + 1))))?;
                    let vr = v.value_reference.to_string();
                    let attrs = variable_attributes(v, &vr);
                    w.create_element("ScalarVariable").with_attributes(attrs).write_inner_content(|w| {
                        let type_name = match v.var_type {
                            VarType::Real => "Real",
                            VarType::Integer => "Integer",
                        };
                        let mut values = value_attributes(v);
                        values.extend(derivative_attribute(v, index));
                        let attrs = values.iter().map(|(k, x)| (*k, x.as_str()));
                        w.create_element(type_name).with_attributes(attrs).write_empty()?;
                        Ok(())
                    })?;
                }
                Ok(())
            })?;
            // Section 2.2.8: Outputs, Derivatives (their order is the order of the state vector),
            // InitialUnknowns.
            w.create_element("ModelStructure").write_inner_content(|w| {
                for (element, _, unknowns) in model_structure(info) {
                    if unknowns.is_empty() {
                        continue;
                    }
                    w.create_element(element).write_inner_content(|w| {
                        for (v, dependencies) in &unknowns {
                            let at = index(v.value_reference).to_string();
                            let deps = dependency_list(dependencies, index);
                            w.create_element("Unknown")
                                .with_attributes([("index", at.as_str()), ("dependencies", deps.as_str())])
                                .write_empty()?;
                        }
                        Ok(())
                    })?;
                }
                Ok(())
            })?;
            Ok(())
        })?;
    Ok(finish_document(w))
}

pub fn render(info: &ModelInfo) -> Rendered {
    crate::description_parts::render(info, write_description)
}
