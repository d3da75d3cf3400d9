// Renders modelDescription.xml (FMI 3.0: Co-Simulation, and Model Exchange where the model
// declares it) from the same variable table as the FMI 2.0 one: the same names, value
// references, units, start values and bounds, plus the independent variable `time` that FMI 3.0
// requires (section 2.4.7.4). Included by build.rs.

use crate::description_parts::*;
use crate::variables::{ModelInfo, VarType};

/// Where the FMU serves its time: the value reference after the model's variables.
pub fn time_value_reference(info: &ModelInfo) -> usize {
    info.variables.len()
}

fn write_description(info: &ModelInfo, token: &str) -> std::io::Result<String> {
    let mut w = start_document()?;
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", "3.0"),
            ("modelName", info.model_name),
            ("instantiationToken", token),
            ("description", info.description),
            ("generationTool", concat!("frictionfmu ", env!("CARGO_PKG_VERSION"))),
            ("variableNamingConvention", "flat"),
        ])
        .write_inner_content(|w| {
            // The attributes both interface types share (sections 2.4.1, 3.4, 4.4.1); only the
            // plant provides directional derivatives, and only for Model Exchange.
            let shared = |directional: &'static str| {
                [
                    ("modelIdentifier", info.model_identifier),
                    ("needsExecutionTool", "false"),
                    ("canBeInstantiatedOnlyOncePerProcess", "false"),
                    ("canGetAndSetFMUState", "true"),
                    ("canSerializeFMUState", "true"),
                    ("providesDirectionalDerivatives", directional),
                    ("providesAdjointDerivatives", "false"),
                    ("providesPerElementDependencies", "true"),
                ]
            };
            // Section 3.4: Model Exchange in the same archive, over the same binary; no events, so
            // fmi3CompletedIntegratorStep is not needed.
            if info.model_exchange {
                let flags = [("needsCompletedIntegratorStep", "false"), ("providesEvaluateDiscreteStates", "false")];
                w.create_element("ModelExchange").with_attributes(shared("true").into_iter().chain(flags)).write_empty()?;
            }
            // Section 4.4.1: the capability flags. Event Mode is offered (hasEventMode) although the
            // models have no events, so that masters which use it can; early return never happens.
            let flags = [
                ("canHandleVariableCommunicationStepSize", "true"),
                ("maxOutputDerivativeOrder", "0"),
                ("providesIntermediateUpdate", "false"),
                ("mightReturnEarlyFromDoStep", "false"),
                ("canReturnEarlyAfterIntermediateUpdate", "false"),
                ("hasEventMode", "true"),
                ("providesEvaluateDiscreteStates", "false"),
            ];
            w.create_element("CoSimulation").with_attributes(shared("false").into_iter().chain(flags)).write_empty()?;
            write_units(w, info, &["s"])?;
            write_log_categories_and_experiment(w, info)?;
            let time_vr = time_value_reference(info).to_string();
            // Section 2.4.8 and `derivative`: variables are referred to by value reference.
            let vr_of = |vr: u32| vr;
            w.create_element("ModelVariables").write_inner_content(|w| {
                w.create_element("Float64")
                    .with_attributes([
                        ("name", "time"),
                        ("valueReference", time_vr.as_str()),
                        ("causality", "independent"),
                        ("variability", "continuous"),
                        ("description", "Simulation time"),
                        ("unit", "s"),
                    ])
                    .write_empty()?;
                for v in info.variables {
                    let vr = v.value_reference.to_string();
                    let mut attrs = variable_attributes(v, &vr);
                    let mut values = value_attributes(v);
                    values.extend(derivative_attribute(v, vr_of));
                    attrs.extend(values.iter().map(|(k, x)| (*k, x.as_str())));
                    let type_name = match v.var_type {
                        VarType::Real => "Float64",
                        VarType::Integer => "Int32",
                    };
                    w.create_element(type_name).with_attributes(attrs).write_empty()?;
                }
                Ok(())
            })?;
            // Section 2.4.8: Output, ContinuousStateDerivative (in the order of the state vector),
            // InitialUnknown.
            w.create_element("ModelStructure").write_inner_content(|w| {
                for (_, element, unknowns) in model_structure(info) {
                    for (v, dependencies) in &unknowns {
                        let vr = v.value_reference.to_string();
                        let deps = dependency_list(dependencies, vr_of);
                        w.create_element(element)
                            .with_attributes([("valueReference", vr.as_str()), ("dependencies", deps.as_str())])
                            .write_empty()?;
                    }
                }
                Ok(())
            })?;
            // No StudyCase annotation here: the fmi crate 0.8 (an FMI 3.0 importer) refuses elements
            // inside <Annotation>; the FMI 2.0 description of the same declaration carries it.
            Ok(())
        })?;
    Ok(finish_document(w))
}

pub fn render(info: &ModelInfo) -> Rendered {
    crate::description_parts::render(info, write_description)
}
