"""The FMI 2.0 Co-Simulation state table (FMI 2.0.4, section 4.2.4), written down independently of
the FMU's src/fmi2/state.rs so that the two can be compared.

States that the FMUs can reach: Instantiated, InitializationMode, StepComplete, Terminated, Error.
(StepFailed needs a doStep returning fmi2Discard, StepInProgress/StepCanceled an asynchronous
step; these FMUs have neither.) "AfterReset" is Instantiated reached through fmi2Reset.
"""
INST, INIT, COMPLETE, FAILED, TERMINATED, ERROR = ("Instantiated", "InitializationMode", "StepComplete",
                                                   "StepFailed", "Terminated", "Error")
ALL = {INST, INIT, COMPLETE, FAILED, TERMINATED, ERROR}
GET = {INIT, COMPLETE, FAILED, TERMINATED, ERROR}
SET = {INST, INIT, COMPLETE}
STATUS = {COMPLETE, FAILED, TERMINATED}
STEPPING = COMPLETE  # where doStep is legal
AFTER_INIT = {COMPLETE}  # initialised, not terminated

LEGAL = {
    "fmi2SetDebugLogging": ALL,
    "fmi2FreeInstance": ALL,
    "fmi2SetupExperiment": {INST},
    "fmi2EnterInitializationMode": {INST},
    "fmi2ExitInitializationMode": {INIT},
    "fmi2Terminate": {COMPLETE, FAILED},
    "fmi2Reset": ALL,
    "fmi2GetReal": GET,
    "fmi2GetInteger": GET,
    "fmi2GetBoolean": GET,
    "fmi2GetString": GET,
    "fmi2SetReal": SET,
    "fmi2SetInteger": SET,
    "fmi2SetBoolean": SET,
    "fmi2SetString": SET,
    "fmi2GetFMUstate": ALL,
    "fmi2SetFMUstate": ALL,
    "fmi2FreeFMUstate": ALL,
    "fmi2SerializedFMUstateSize": ALL,
    "fmi2SerializeFMUstate": ALL,
    "fmi2DeSerializeFMUstate": ALL,
    "fmi2GetDirectionalDerivative": GET,
    "fmi2SetRealInputDerivatives": SET,
    "fmi2GetRealOutputDerivatives": {COMPLETE, FAILED, TERMINATED, ERROR},
    "fmi2DoStep": {COMPLETE},
    "fmi2CancelStep": set(),  # StepInProgress only
    "fmi2GetStatus": STATUS,
    "fmi2GetRealStatus": STATUS,
    "fmi2GetIntegerStatus": STATUS,
    "fmi2GetBooleanStatus": STATUS,
    "fmi2GetStringStatus": STATUS,
}

# State after a successful (non-Error) call; None = unchanged.
TRANSITION = {
    "fmi2EnterInitializationMode": INIT,
    "fmi2ExitInitializationMode": COMPLETE,
    "fmi2Terminate": TERMINATED,
    "fmi2Reset": INST,
    "fmi2DoStep": COMPLETE,
}


# Which variables fmi2SetReal/fmi2SetInteger may set, per state (FMI 2.0.4, table of section 4.2.4 and
# its footnotes): parameters with variability fixed before the end of initialisation only; tunable
# parameters also in StepComplete (between doSteps, effective from the next step); inputs in every
# set state. Terminated, Error and StepFailed refuse every set (not in SET).
SETTABLE = {
    ("input", None): {INST, INIT, COMPLETE},
    ("parameter", "fixed"): {INST, INIT},
    ("parameter", "tunable"): {INST, INIT, COMPLETE},
}


def settable(variable, state):
    """Whether the standard allows setting `variable` (an fmpy ScalarVariable) in `state`."""
    key = ("input", None) if variable.causality == "input" else (variable.causality, variable.variability)
    return fmi_state(state) in SETTABLE.get(key, set())


def fmi_state(probe_state):
    return INST if probe_state == "AfterReset" else probe_state


def legal(function, state, event_mode_used=False):
    """Whether `function` may be called in `state` (event_mode_used: for table3.legal's signature)."""
    return fmi_state(state) in LEGAL[function]


def next_state(function, state, event_mode_used=False):
    """The state after a successful call of `function` in `state`."""
    return TRANSITION.get(function) or fmi_state(state)
