"""What differs between FMI 2.0 and FMI 3.0 for the hostile suite and the fuzzer, in one table.

Probes and the fuzzer are written once against the neutral names on the left; each version's
binding (fmi2.py, fmi3.py) calls the function named in its column. Beyond names, the bindings
differ only where the C signatures do (fmi3's nValues, fmi3DoStep's out-pointers, the loggers,
fmi3EnterInitializationMode taking the experiment that FMI 2.0 gives to fmi2SetupExperiment).
"""

# neutral name        FMI 2.0                         FMI 3.0
CALLS = {
    "get_version":    ("fmi2GetVersion",              "fmi3GetVersion"),
    "instantiate":    ("fmi2Instantiate",             "fmi3InstantiateCoSimulation"),
    "free":           ("fmi2FreeInstance",            "fmi3FreeInstance"),
    "debug_logging":  ("fmi2SetDebugLogging",         "fmi3SetDebugLogging"),
    "enter":          ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    "exit":           ("fmi2ExitInitializationMode",  "fmi3ExitInitializationMode"),
    "terminate":      ("fmi2Terminate",               "fmi3Terminate"),
    "reset":          ("fmi2Reset",                   "fmi3Reset"),
    "step":           ("fmi2DoStep",                  "fmi3DoStep"),
    "get_float":      ("fmi2GetReal",                 "fmi3GetFloat64"),
    "set_float":      ("fmi2SetReal",                 "fmi3SetFloat64"),
    "get_int":        ("fmi2GetInteger",              "fmi3GetInt32"),
    "set_int":        ("fmi2SetInteger",              "fmi3SetInt32"),
    "get_bool":       ("fmi2GetBoolean",              "fmi3GetBoolean"),
    "set_bool":       ("fmi2SetBoolean",              "fmi3SetBoolean"),
    "get_string":     ("fmi2GetString",               "fmi3GetString"),
    "set_string":     ("fmi2SetString",               "fmi3SetString"),
    "get_state":      ("fmi2GetFMUstate",             "fmi3GetFMUState"),
    "set_state":      ("fmi2SetFMUstate",             "fmi3SetFMUState"),
    "free_state":     ("fmi2FreeFMUstate",            "fmi3FreeFMUState"),
    "state_size":     ("fmi2SerializedFMUstateSize",  "fmi3SerializedFMUStateSize"),
    "serialize":      ("fmi2SerializeFMUstate",       "fmi3SerializeFMUState"),
    "deserialize":    ("fmi2DeSerializeFMUstate",     "fmi3DeserializeFMUState"),
}

# fact                 FMI 2.0           FMI 3.0
FACTS = {
    "version_string": (b"2.0",          b"3.0"),
    "float_type":     ("Real",          "Float64"),
    "int_type":       ("Integer",       "Int32"),
    "archive_dir":    ("",              "fmi3"),          # under dist/ and the extraction root
    "platform":       ("linux64",       "x86_64-linux"),  # binaries/<platform>/<id>.so
    "model_suffix":   ("",              "3"),             # model keys plant, ctrl / plant3, ctrl3
    "token_name":     ("GUID",          "instantiationToken"),
    "n_values":       (False,           True),            # get/set take nValues
    "event_mode":     (False,           True),            # Event Mode in Co-Simulation (eventModeUsed)
    "experiment_at_enter": (False,      True),            # enterInitializationMode takes start, stop
}


def column(version):
    return {2: 0, 3: 1}[version]


def call(version, name):
    return CALLS[name][column(version)]


def fact(version, name):
    return FACTS[name][column(version)]


MODELS = {"plant": "LuGreBallScrew", "ctrl": "FrictionController"}
# Every model key: the model and its version.
KEYS = {model + fact(v, "model_suffix"): (model, v) for v in (2, 3) for model in MODELS}


def key(model, version):
    return model + fact(version, "model_suffix")
