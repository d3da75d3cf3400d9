//! What this FMU does not provide, with the reason in the log: other interface types (Model
//! Exchange, Scheduled Execution), variable types it has no variables of, clocks, structural
//! parameters, derivatives and fmi3EvaluateDiscreteStates (their capability flags are false).

use super::functions::Options;
use super::types::*;
use crate::instance::access;
use crate::instance::phase::Phases;
use crate::model::Model;

/// fmi3InstantiateModelExchange / fmi3InstantiateScheduledExecution: NULL, and a message if
/// there is a logger to take it.
pub fn instantiate<M: Model>(function: &str, instance_environment: Fmi3InstanceEnvironment, log_message: Fmi3LogMessageCallback) -> Fmi3Instance {
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let logger = super::logger::logger(log_message, instance_environment, false);
        logger.error(&format!("{function}: {} is a Co-Simulation FMU only (modelDescription.xml declares no other interface type)", M::INFO.model_identifier));
    }));
    std::ptr::null_mut()
}

/// A get or set of a type the model has no variables of: an empty call succeeds, any value
/// reference is an error.
pub fn no_variables<M: Model>(instance: Fmi3Instance, function: &str, allowed: Phases, n_value_references: usize) -> Fmi3Status {
    access::no_variables_of_type::<M, Options>(instance, function, allowed, n_value_references).into()
}

/// A function of a feature the FMU does not declare: an error in any state.
pub fn not_provided<M: Model>(instance: Fmi3Instance, function: &str, why: &str) -> Fmi3Status {
    access::unsupported::<M, Options>(instance, function, Phases::ANY, why).into()
}

pub const MODEL_EXCHANGE: &str = "a Model Exchange function; this FMU is Co-Simulation only";
pub const CLOCKS: &str = "the FMU has no clocks";
pub const STRUCTURAL_PARAMETERS: &str = "the FMU has no structural parameters, so there is no Configuration Mode";
pub const DIRECTIONAL: &str = "providesDirectionalDerivatives = false";
pub const ADJOINT: &str = "providesAdjointDerivatives = false";
pub const OUTPUT_DERIVATIVES: &str = "maxOutputDerivativeOrder = 0";
pub const EVALUATE_DISCRETE_STATES: &str = "providesEvaluateDiscreteStates = false";
pub const SCHEDULED_EXECUTION: &str = "a Scheduled Execution function; this FMU is Co-Simulation only";
