"""Raw ctypes access to an FMI 3.0 Co-Simulation binary (dist/fmi3/*.fmu), for hostile-caller
probes: the FMI 3.0 twin of fmi.py.

All 75 functions of fmi3Functions.h are declared with `c_void_p` for their pointer arguments, so a
probe can pass NULL (None), a ctypes array, `byref(...)` or a raw address. The log callback is the
non-variadic fmi3LogMessageCallback; messages are collected per instance, dispatched by
instanceEnvironment, as (instance name, status, category, message) like fmi.py's records.

Model keys: "plant3" and "ctrl3" (fmi.py keeps "plant" and "ctrl" for FMI 2.0). Works on the
copies that fmi.extract_all unpacks under ROOT/fmi3/<identifier>.
"""
import itertools
import pathlib
from ctypes import (CDLL, CFUNCTYPE, byref, c_bool, c_char_p, c_double, c_int, c_int32, c_size_t, c_uint32,
                    c_uint8, c_void_p)

from fmpy import read_model_description

from .fmi import OK, WARNING, DISCARD, ERROR, FATAL, VALID_STATUSES, sname  # noqa: F401

MODELS3 = {"plant3": "LuGreBallScrew", "ctrl3": "FrictionController"}
# The FMI 2.0 key of the same model (for the foreign-blob probes).
FMI2_KEY = {"plant3": "plant", "ctrl3": "ctrl"}

V, I, D, Z, B, U = c_void_p, c_int, c_double, c_size_t, c_bool, c_uint32
VALUE_TYPES = ["Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
               "Boolean", "String"]
SIGNATURES = {
    "fmi3GetVersion": (c_char_p, []),
    "fmi3SetDebugLogging": (I, [V, B, Z, V]),
    "fmi3InstantiateModelExchange": (V, [c_char_p, c_char_p, c_char_p, B, B, V, V]),
    "fmi3InstantiateCoSimulation": (V, [c_char_p, c_char_p, c_char_p, B, B, B, B, V, Z, V, V, V]),
    "fmi3InstantiateScheduledExecution": (V, [c_char_p, c_char_p, c_char_p, B, B, V, V, V, V, V]),
    "fmi3FreeInstance": (None, [V]),
    "fmi3EnterInitializationMode": (I, [V, B, D, D, B, D]),
    "fmi3ExitInitializationMode": (I, [V]),
    "fmi3EnterEventMode": (I, [V]),
    "fmi3Terminate": (I, [V]),
    "fmi3Reset": (I, [V]),
    **{f"fmi3Get{t}": (I, [V, V, Z, V, Z]) for t in VALUE_TYPES},
    **{f"fmi3Set{t}": (I, [V, V, Z, V, Z]) for t in VALUE_TYPES},
    "fmi3GetBinary": (I, [V, V, Z, V, V, Z]),
    "fmi3SetBinary": (I, [V, V, Z, V, V, Z]),
    "fmi3GetClock": (I, [V, V, Z, V]),
    "fmi3SetClock": (I, [V, V, Z, V]),
    "fmi3GetNumberOfVariableDependencies": (I, [V, U, V]),
    "fmi3GetVariableDependencies": (I, [V, U, V, V, V, V, Z]),
    "fmi3GetFMUState": (I, [V, V]),
    "fmi3SetFMUState": (I, [V, V]),
    "fmi3FreeFMUState": (I, [V, V]),
    "fmi3SerializedFMUStateSize": (I, [V, V, V]),
    "fmi3SerializeFMUState": (I, [V, V, V, Z]),
    "fmi3DeserializeFMUState": (I, [V, V, Z, V]),
    "fmi3GetDirectionalDerivative": (I, [V, V, Z, V, Z, V, Z, V, Z]),
    "fmi3GetAdjointDerivative": (I, [V, V, Z, V, Z, V, Z, V, Z]),
    "fmi3EnterConfigurationMode": (I, [V]),
    "fmi3ExitConfigurationMode": (I, [V]),
    "fmi3GetIntervalDecimal": (I, [V, V, Z, V, V]),
    "fmi3GetIntervalFraction": (I, [V, V, Z, V, V, V]),
    "fmi3GetShiftDecimal": (I, [V, V, Z, V]),
    "fmi3GetShiftFraction": (I, [V, V, Z, V, V]),
    "fmi3SetIntervalDecimal": (I, [V, V, Z, V]),
    "fmi3SetIntervalFraction": (I, [V, V, Z, V, V]),
    "fmi3SetShiftDecimal": (I, [V, V, Z, V]),
    "fmi3SetShiftFraction": (I, [V, V, Z, V, V]),
    "fmi3EvaluateDiscreteStates": (I, [V]),
    "fmi3UpdateDiscreteStates": (I, [V, V, V, V, V, V, V]),
    "fmi3EnterContinuousTimeMode": (I, [V]),
    "fmi3CompletedIntegratorStep": (I, [V, B, V, V]),
    "fmi3SetTime": (I, [V, D]),
    "fmi3SetContinuousStates": (I, [V, V, Z]),
    "fmi3GetContinuousStateDerivatives": (I, [V, V, Z]),
    "fmi3GetEventIndicators": (I, [V, V, Z]),
    "fmi3GetContinuousStates": (I, [V, V, Z]),
    "fmi3GetNominalsOfContinuousStates": (I, [V, V, Z]),
    "fmi3GetNumberOfEventIndicators": (I, [V, V]),
    "fmi3GetNumberOfContinuousStates": (I, [V, V]),
    "fmi3EnterStepMode": (I, [V]),
    "fmi3GetOutputDerivatives": (I, [V, V, Z, V, V, Z]),
    "fmi3DoStep": (I, [V, D, D, B, V, V, V, V]),
    "fmi3ActivateModelPartition": (I, [V, U, D]),
}
assert len(SIGNATURES) == 75
INSTANTIATE = ("fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation", "fmi3InstantiateScheduledExecution")
# The functions taking an instance (all but fmi3GetVersion and the three fmi3Instantiate*).
INSTANCE_FUNCTIONS = [n for n in SIGNATURES if n != "fmi3GetVersion" and n not in INSTANTIATE]

# ------------------------------------------------------------------ logging
LOG_MESSAGE = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
_captures = {}
_names = {}
_ids = itertools.count(1)


def _dispatch(env, status, category, message):
    capture = _captures.get(env)
    if capture is not None:
        capture.append((_names.get(env, b""), status, category or b"", message or b""))


_LOGGER = LOG_MESSAGE(_dispatch)  # alive for the whole process
NULL_LOGGER = LOG_MESSAGE()


def new_environment(name=b""):
    env = next(_ids)
    records = []
    _captures[env] = records
    _names[env] = name or b""
    return env, records


# ------------------------------------------------------------------ arrays
def uints(values):
    return (c_uint32 * max(len(values), 1))(*[v & 0xFFFFFFFF for v in values])


def doubles(values):
    return (c_double * max(len(values), 1))(*values)


def int32s(values):
    return (c_int32 * max(len(values), 1))(*values)


class Fmu3:
    """One FMI 3.0 FMU binary loaded with ctypes plus its model description."""

    def __init__(self, root, key):
        self.key = key
        self.ident = MODELS3[key]
        self.fmi_version = 3
        self.dir = pathlib.Path(root) / "fmi3" / self.ident
        self.md = read_model_description(str(self.dir / "modelDescription.xml"))
        self.token = self.md.guid  # fmpy's name for the instantiationToken
        self.lib = CDLL(str(self.dir / "binaries" / "x86_64-linux" / f"{self.ident}.so"))
        for name, (restype, argtypes) in SIGNATURES.items():
            f = getattr(self.lib, name)
            f.restype = restype
            f.argtypes = argtypes
        cs = self.md.coSimulation
        self.can_get_set_state = bool(cs.canGetAndSetFMUstate)
        self.can_serialize = bool(cs.canSerializeFMUstate)
        self.has_event_mode = bool(cs.hasEventMode)
        self.variables = list(self.md.modelVariables)
        self.vars = {v.name: v for v in self.variables}
        self.by_vr = {v.valueReference: v for v in self.variables}
        self.max_vr = max(self.by_vr)
        self.independent = [v for v in self.variables if v.causality == "independent"]
        self.inputs = [v for v in self.variables if v.causality == "input"]
        self.outputs = [v for v in self.variables if v.causality == "output"]
        self.params = [v for v in self.variables if v.causality == "parameter"]
        self.float_inputs = [v.valueReference for v in self.inputs if v.type == "Float64"]
        self.float_outputs = [v.valueReference for v in self.outputs if v.type == "Float64"]
        self.floats = [v.valueReference for v in self.variables if v.type == "Float64"]
        self.int_params = [v for v in self.params if v.type == "Int32"]
        self.float_params = [v for v in self.params if v.type == "Float64"]
        self.tunable_float_params = [v for v in self.float_params if v.variability == "tunable"]
        self.fixed_float_params = [v for v in self.float_params if v.variability == "fixed"]
        de = self.md.defaultExperiment
        self.step = float(de.stepSize) if de is not None and de.stepSize else 0.004

    def start(self, v):
        if v.start is None:
            return None
        return int(v.start) if v.type == "Int32" else float(v.start)


class Instance3:
    """An fmi3Instance of `fmu` (or NULL if fmi3InstantiateCoSimulation refused)."""

    def __init__(self, fmu, name=b"hostile3", token=None, logging_on=False, event_mode_used=False,
                 early_return_allowed=False, logger="proxy", resource=None, required=None):
        self.fmu = fmu
        self.lib = fmu.lib
        self.event_mode_used = event_mode_used
        self.logger = logger
        self.env, self.records = new_environment(name)
        token = fmu.token.encode() if token is None else token
        if resource is None:
            resource = (str(fmu.dir / "resources") + "/").encode()
        log = _LOGGER if logger == "proxy" else NULL_LOGGER
        req = uints(required) if required else None
        self.c = self.lib.fmi3InstantiateCoSimulation(name, token, resource, False, logging_on, event_mode_used,
                                                     early_return_allowed, req, len(required or []), self.env, log,
                                                     None)
        self.freed = False

    # -- log (as fmi.Instance)
    def messages(self, min_status=OK):
        return [m.decode("utf-8", "replace") for _, s, _, m in self.records if s >= min_status]

    def errors(self):
        return self.messages(ERROR)

    def clear_log(self):
        self.records.clear()

    def dump(self, last=6):
        return " | ".join(f"[{sname(s)}] {m.decode('utf-8', 'replace')}" for _, s, _, m in self.records[-last:])

    # -- calls
    def call(self, name, *args):
        return getattr(self.lib, name)(self.c, *args)

    def enter(self, start=0.0, stop=None, tol=None):
        return self.call("fmi3EnterInitializationMode", tol is not None, tol or 0.0, start, stop is not None,
                         0.0 if stop is None else stop)

    def exit(self):
        return self.call("fmi3ExitInitializationMode")

    def init(self, start=0.0, stop=None):
        """enter + exit (+ updateDiscreteStates + enterStepMode with eventModeUsed): to Step Mode."""
        st = [self.enter(start, stop), self.exit()]
        if self.event_mode_used:
            st += [self.update_discrete_states()[0], self.call("fmi3EnterStepMode")]
        return st

    def terminate(self):
        return self.call("fmi3Terminate")

    def reset(self):
        return self.call("fmi3Reset")

    def step(self, t, h, no_set_prior=True):
        """(status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)"""
        flags = [c_bool(True), c_bool(True), c_bool(True)]
        last = c_double(-12345.0)
        s = self.call("fmi3DoStep", t, h, no_set_prior, *(byref(f) for f in flags), byref(last))
        return (s, *(f.value for f in flags), last.value)

    def st(self, t, h):
        """The status of fmi3DoStep only."""
        return self.step(t, h)[0]

    def update_discrete_states(self):
        flags = [c_bool(True) for _ in range(5)]
        nxt = c_double(-1.0)
        s = self.call("fmi3UpdateDiscreteStates", *(byref(f) for f in flags), byref(nxt))
        return (s, *(f.value for f in flags), nxt.value)

    def free(self):
        if not self.freed and self.c:
            self.lib.fmi3FreeInstance(self.c)
        self.freed = True

    def get_float64(self, vrs, n_values=None):
        out = doubles([0.0] * len(vrs))
        s = self.call("fmi3GetFloat64", uints(vrs), len(vrs), out, len(vrs) if n_values is None else n_values)
        return s, list(out)[:len(vrs)]

    def set_float64(self, vrs, values, n_values=None):
        return self.call("fmi3SetFloat64", uints(vrs), len(vrs), doubles(values),
                         len(values) if n_values is None else n_values)

    def get_int32(self, vrs, n_values=None):
        out = int32s([0] * len(vrs))
        s = self.call("fmi3GetInt32", uints(vrs), len(vrs), out, len(vrs) if n_values is None else n_values)
        return s, list(out)[:len(vrs)]

    def set_int32(self, vrs, values, n_values=None):
        return self.call("fmi3SetInt32", uints(vrs), len(vrs), int32s(values),
                         len(values) if n_values is None else n_values)

    def get_fmu_state(self, holder=None):
        holder = holder if holder is not None else c_void_p()
        return self.call("fmi3GetFMUState", byref(holder)), holder

    def set_fmu_state(self, holder):
        return self.call("fmi3SetFMUState", holder)

    def free_fmu_state(self, holder):
        return self.call("fmi3FreeFMUState", byref(holder))

    def serialize(self, holder):
        """(status, bytes or None)"""
        size = c_size_t(0)
        s = self.call("fmi3SerializedFMUStateSize", holder, byref(size))
        if s != OK:
            return s, None
        buf = (c_uint8 * max(size.value, 1))()
        s = self.call("fmi3SerializeFMUState", holder, buf, size.value)
        return s, bytes(buf)[:size.value]

    def deserialize(self, blob):
        holder = c_void_p()
        buf = (c_uint8 * max(len(blob), 1)).from_buffer_copy(blob if blob else b"\0")
        s = self.call("fmi3DeserializeFMUState", buf, len(blob), byref(holder))
        return s, holder


STATES3 = ["Instantiated", "InitializationMode", "EventMode", "StepMode", "StepMode(eventModeUsed)", "Terminated",
           "Error", "AfterReset"]


def failing_step(inst, t, h):
    """Finite but absurd inputs, then fmi3DoStep at t; its status (Error expected)."""
    vrs = inst.fmu.float_inputs
    if inst.set_float64(vrs, [1e308] * len(vrs)) != OK:
        return -1
    return inst.st(t, h)


def drive_to(fmu, state, **kw):
    """A fresh instance in `state` (one of STATES3). Returns (instance, problem or None).
    EventMode and StepMode(eventModeUsed) use eventModeUsed = true, the others false."""
    emu = state in ("EventMode", "StepMode(eventModeUsed)")
    inst = Instance3(fmu, event_mode_used=emu, **kw)
    if not inst.c:
        return inst, "fmi3InstantiateCoSimulation returned NULL"
    h = fmu.step

    def done(st):
        return inst, None if all(s == OK for s in st) else f"setup statuses {[sname(s) for s in st]}: {inst.dump()}"

    if state == "Instantiated":
        return inst, None
    if state == "AfterReset":
        return done(inst.init() + [inst.st(0.0, h), inst.reset()])
    if state == "InitializationMode":
        return done([inst.enter()])
    if state == "EventMode":
        return done([inst.enter(), inst.exit()])
    st = inst.init() + [inst.st(0.0, h)]
    if state in ("StepMode", "StepMode(eventModeUsed)"):
        return done(st)
    if state == "Terminated":
        return done(st + [inst.terminate()])
    if state == "Error":
        s = failing_step(inst, h, h)
        return inst, None if s == ERROR else f"could not reach Error by a failing fmi3DoStep (status {sname(s)})"
    raise ValueError(state)
