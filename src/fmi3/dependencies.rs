//! fmi3GetNumberOfVariableDependencies / fmi3GetVariableDependencies (section 2.2.10): the
//! dependencies that ModelStructure declares, from the same functions of the variable table
//! ([`ModelInfo::initial_dependencies`](crate::variables::ModelInfo::initial_dependencies),
//! [`ModelInfo::runtime_dependencies`](crate::variables::ModelInfo::runtime_dependencies)).
//! Before fmi3ExitInitializationMode they are the InitialUnknown ones, afterwards the Output and
//! ContinuousStateDerivative ones. Inputs, parameters and time depend on nothing.

use super::functions::{call, Instance};
use super::state;
use super::types::*;
use crate::instance::handle::slice_mut;
use crate::instance::phase::Phase;
use crate::instance::status::Status;
use crate::model::Model;
use crate::variables::ModelInfo;

/// The value references `dependent` depends on now, sorted; None if it does not exist.
fn dependencies<M: Model>(instance: &Instance<M>, dependent: u32) -> Option<Vec<u32>> {
    let info = &M::INFO;
    if instance.core.time_value_reference() == Some(dependent) {
        return Some(Vec::new());
    }
    let v = info.variables.get(dependent as usize)?;
    if !ModelInfo::is_initial_unknown(v) {
        // Neither an output nor a state derivative: a known.
        return Some(Vec::new());
    }
    let initial = matches!(instance.core.phase(), Phase::Instantiated | Phase::Initialization);
    Some(if initial { info.initial_dependencies(v) } else { info.runtime_dependencies(v) })
}

fn unknown(instance: &Instance<impl Model>, function: &str, vr: u32) -> Status {
    instance.core.refuse(function, &format!("value reference {vr} does not exist"))
}

/// # Safety
/// `n` null or valid for one write.
pub unsafe fn get_number_of_variable_dependencies<M: Model>(instance: Fmi3Instance, vr: u32, n: *mut usize) -> Fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    call::<M>(instance, F, state::ANY, |i| {
        if n.is_null() {
            return i.core.refuse(F, "nDependencies is NULL");
        }
        match dependencies(i, vr) {
            Some(vrs) => {
                *n = vrs.len();
                Status::Ok
            }
            None => unknown(i, F, vr),
        }
    })
}

/// The output arrays of fmi3GetVariableDependencies.
pub struct DependencyArrays {
    pub element_indices_of_dependent: *mut usize,
    pub independents: *mut u32,
    pub element_indices_of_independents: *mut usize,
    pub dependency_kinds: *mut i32,
}

/// # Safety
/// The arrays null or valid for `n` writes.
pub unsafe fn get_variable_dependencies<M: Model>(instance: Fmi3Instance, dependent: u32, out: DependencyArrays, n: usize) -> Fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    call::<M>(instance, F, state::ANY, |i| {
        let Some(vrs) = dependencies(i, dependent) else { return unknown(i, F, dependent) };
        if n != vrs.len() {
            return i.core.refuse(F, &format!("nDependencies = {n}, but value reference {dependent} has {} (fmi3GetNumberOfVariableDependencies)", vrs.len()));
        }
        let core = &i.core;
        let arrays = (
            slice_mut(core, F, "elementIndicesOfDependent", "nDependencies", out.element_indices_of_dependent, n),
            slice_mut(core, F, "independents", "nDependencies", out.independents, n),
            slice_mut(core, F, "elementIndicesOfIndependents", "nDependencies", out.element_indices_of_independents, n),
            slice_mut(core, F, "dependencyKinds", "nDependencies", out.dependency_kinds, n),
        );
        let (Ok(dependent_elements), Ok(independents), Ok(independent_elements), Ok(kinds)) = arrays else {
            return Status::Error;
        };
        // Element index 0: the whole (scalar) variable.
        for (k, &vr) in vrs.iter().enumerate() {
            dependent_elements[k] = 0;
            independents[k] = vr;
            independent_elements[k] = 0;
            kinds[k] = FMI3_DEPENDENT;
        }
        Status::Ok
    })
}
