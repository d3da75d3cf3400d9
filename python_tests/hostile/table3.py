"""The FMI 3.0 Co-Simulation state table (FMI 3.0.2, sections 2.3 and 4.2), written down
independently of the FMU's src/fmi3/state.rs so that the two can be compared.

States the FMUs can reach: Instantiated, InitializationMode, EventMode (only with eventModeUsed =
true), StepMode, Terminated, and "Error": the state after an fmi3DoStep that failed (fmi3Error
from the model, not a refused call). The standard says an instance that returned fmi3Error is in
Terminated (section 2.3, FMU State Settable); these FMUs keep Terminated's allowed calls there
(get for diagnostics, the FMU-state functions, reset, free) and name it Error in messages.
Refused calls (illegal state, invalid argument) return fmi3Error and change nothing, so the table
is also the prediction after a refusal. ConfigurationMode, ReconfigurationMode, Clock Activation
and Intermediate Update Mode are never entered: the FMUs have no structural parameters, clocks or
intermediate updates. "AfterReset" is Instantiated reached through fmi3Reset;
"StepMode(eventModeUsed)" is StepMode of an instance created with eventModeUsed = true.
"""
VALUE_TYPES = ["Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
               "Boolean", "String"]

INST, INIT, EVENT, STEP, TERMINATED, ERROR = ("Instantiated", "InitializationMode", "EventMode", "StepMode",
                                              "Terminated", "Error")
ALL = {INST, INIT, EVENT, STEP, TERMINATED, ERROR}
GET = {INST, INIT, EVENT, STEP, TERMINATED, ERROR}  # Instantiated: start values (section 2.3.2)
SET = {INST, INIT, EVENT, STEP}
STEPPING = STEP  # where doStep is legal
AFTER_INIT = {EVENT, STEP}  # initialised, not terminated
NONE = set()

LEGAL = {
    "fmi3SetDebugLogging": ALL,
    "fmi3FreeInstance": ALL,
    "fmi3Reset": ALL,
    "fmi3EnterInitializationMode": {INST},
    "fmi3ExitInitializationMode": {INIT},
    "fmi3EnterEventMode": {STEP},  # and only with eventModeUsed = true (EVENT_MODE_ONLY)
    "fmi3EnterStepMode": {EVENT},
    "fmi3UpdateDiscreteStates": {EVENT},
    "fmi3Terminate": {EVENT, STEP},
    "fmi3DoStep": {STEP},
    **{f"fmi3Get{t}": GET for t in VALUE_TYPES + ["Binary"]},
    **{f"fmi3Set{t}": SET for t in VALUE_TYPES + ["Binary"]},
    "fmi3GetNumberOfVariableDependencies": ALL,
    "fmi3GetVariableDependencies": ALL,
    "fmi3GetFMUState": ALL,
    "fmi3SetFMUState": ALL,
    "fmi3FreeFMUState": ALL,
    "fmi3SerializedFMUStateSize": ALL,
    "fmi3SerializeFMUState": ALL,
    "fmi3DeserializeFMUState": ALL,
    # Provided by neither FMU (capability false, no clocks, no structural parameters, Model
    # Exchange / Scheduled Execution only): fmi3Error with a message in every state.
    "fmi3GetDirectionalDerivative": NONE,
    "fmi3GetAdjointDerivative": NONE,
    "fmi3GetOutputDerivatives": NONE,
    "fmi3EvaluateDiscreteStates": NONE,
    "fmi3EnterConfigurationMode": NONE,
    "fmi3ExitConfigurationMode": NONE,
    "fmi3GetClock": NONE, "fmi3SetClock": NONE,
    "fmi3GetIntervalDecimal": NONE, "fmi3GetIntervalFraction": NONE,
    "fmi3GetShiftDecimal": NONE, "fmi3GetShiftFraction": NONE,
    "fmi3SetIntervalDecimal": NONE, "fmi3SetIntervalFraction": NONE,
    "fmi3SetShiftDecimal": NONE, "fmi3SetShiftFraction": NONE,
    "fmi3EnterContinuousTimeMode": NONE, "fmi3CompletedIntegratorStep": NONE, "fmi3SetTime": NONE,
    "fmi3SetContinuousStates": NONE, "fmi3GetContinuousStateDerivatives": NONE, "fmi3GetEventIndicators": NONE,
    "fmi3GetContinuousStates": NONE, "fmi3GetNominalsOfContinuousStates": NONE,
    "fmi3GetNumberOfEventIndicators": NONE, "fmi3GetNumberOfContinuousStates": NONE,
    "fmi3ActivateModelPartition": NONE,
}
UNSUPPORTED = {f for f, states in LEGAL.items() if not states}

# The plant (model key plant3) also provides Model Exchange (same archive). Its Model Exchange
# functions exist but refuse a Co-Simulation instance with fmi3Error (never "not supported"): in a
# state where the ME state table (FMI 3.0.2, section 3.2) does not allow them, as an illegal call
# sequence; in one where it does, because the instance is a Co-Simulation one. Phases below are
# those of the ME table that a Co-Simulation instance can be in (ContinuousTimeMode is never
# reached by one, so the functions legal only there are legal in none of these).
MODEL_EXCHANGE_MODELS = {"plant3"}
ME_PHASES = {
    "fmi3EnterContinuousTimeMode": {EVENT},
    "fmi3CompletedIntegratorStep": NONE,
    "fmi3SetTime": {EVENT},
    "fmi3SetContinuousStates": NONE,
    **{f: {INIT, EVENT, TERMINATED, ERROR} for f in ("fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators",
                                                      "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates")},
    "fmi3GetNumberOfEventIndicators": ALL,
    "fmi3GetNumberOfContinuousStates": ALL,
    "fmi3GetDirectionalDerivative": {INIT, EVENT, TERMINATED},
}
assert set(ME_PHASES) <= UNSUPPORTED


def unsupported(model):
    """The functions `model` (a model key) does not provide at all: fmi3Error, 'not supported'."""
    return UNSUPPORTED - set(ME_PHASES) if model in MODEL_EXCHANGE_MODELS else UNSUPPORTED


def model_exchange_only(model, function):
    """Whether `function` is one of `model`'s Model Exchange functions (refused on a CS instance)."""
    return model in MODEL_EXCHANGE_MODELS and function in ME_PHASES
EVENT_MODE_ONLY = {"fmi3EnterEventMode"}

# State after a successful call; None = unchanged. fmi3ExitInitializationMode depends on
# eventModeUsed (see after_exit).
TRANSITION = {
    "fmi3EnterInitializationMode": INIT,
    "fmi3EnterEventMode": EVENT,
    "fmi3EnterStepMode": STEP,
    "fmi3Terminate": TERMINATED,
    "fmi3Reset": INST,
    "fmi3DoStep": STEP,
}


def after_exit(event_mode_used):
    return EVENT if event_mode_used else STEP


# Which variables fmi3Set{VariableType} may set, per state (sections 2.3.2-2.3.5, 4.2): inputs in
# every set state; fixed parameters (initial = exact) before the end of initialisation only; tunable
# parameters also in Event and Step Mode. Outputs (initial = calculated) and the independent
# variable never.
SETTABLE = {
    ("input", None): {INST, INIT, EVENT, STEP},
    ("parameter", "fixed"): {INST, INIT},
    ("parameter", "tunable"): {INST, INIT, EVENT, STEP},
}


def fmi_state(probe_state):
    return {"AfterReset": INST, "StepMode(eventModeUsed)": STEP}.get(probe_state, probe_state)


def settable(variable, state):
    key = ("input", None) if variable.causality == "input" else (variable.causality, variable.variability)
    return fmi_state(state) in SETTABLE.get(key, set())


def legal(function, state, event_mode_used=False):
    if function in EVENT_MODE_ONLY and not event_mode_used:
        return False
    return fmi_state(state) in LEGAL[function]


def next_state(function, state, event_mode_used=False):
    """The state after a successful call of `function` in `state`."""
    if function == "fmi3ExitInitializationMode":
        return after_exit(event_mode_used)
    return TRANSITION.get(function) or fmi_state(state)
