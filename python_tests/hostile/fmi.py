"""Raw ctypes access to an FMI 2.0 Co-Simulation binary, for hostile-caller probes.

Every exported function is declared with `c_void_p` for its pointer arguments, so a probe can
pass NULL (None), a ctypes array, `byref(...)` or a raw address. Log messages are formatted by
fmpy's native logger proxy (the message a printf-style C master would print) and collected per
instance, dispatched by componentEnvironment.

This module never touches the FMU tree: it works on an extracted copy (see `extract_all`).
"""
import itertools
import pathlib
import tempfile
import zipfile
from ctypes import (CDLL, POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p, cast)

from fmpy import calloc, free, read_model_description
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
DIST = ROOT / "dist"

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = 0, 1, 2, 3, 4, 5
STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
VALID_STATUSES = {OK, WARNING, DISCARD, ERROR}

# fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED_KIND = 0, 1, 2, 3

MODELS = {"plant": "LuGreBallScrew", "ctrl": "FrictionController"}


def sname(status):
    return STATUS_NAMES.get(status, f"undefined({status})")


# ------------------------------------------------------------------ binding
V, I, D, Z = c_void_p, c_int, c_double, c_size_t
SIGNATURES = {
    # name: (restype, argtypes) -- component first where there is one
    "fmi2GetTypesPlatform": (c_char_p, []),
    "fmi2GetVersion": (c_char_p, []),
    "fmi2SetDebugLogging": (I, [V, I, Z, V]),
    "fmi2Instantiate": (V, [c_char_p, I, c_char_p, c_char_p, V, I, I]),
    "fmi2FreeInstance": (None, [V]),
    "fmi2SetupExperiment": (I, [V, I, D, D, I, D]),
    "fmi2EnterInitializationMode": (I, [V]),
    "fmi2ExitInitializationMode": (I, [V]),
    "fmi2Terminate": (I, [V]),
    "fmi2Reset": (I, [V]),
    "fmi2GetReal": (I, [V, V, Z, V]),
    "fmi2GetInteger": (I, [V, V, Z, V]),
    "fmi2GetBoolean": (I, [V, V, Z, V]),
    "fmi2GetString": (I, [V, V, Z, V]),
    "fmi2SetReal": (I, [V, V, Z, V]),
    "fmi2SetInteger": (I, [V, V, Z, V]),
    "fmi2SetBoolean": (I, [V, V, Z, V]),
    "fmi2SetString": (I, [V, V, Z, V]),
    "fmi2GetFMUstate": (I, [V, V]),
    "fmi2SetFMUstate": (I, [V, V]),
    "fmi2FreeFMUstate": (I, [V, V]),
    "fmi2SerializedFMUstateSize": (I, [V, V, V]),
    "fmi2SerializeFMUstate": (I, [V, V, V, Z]),
    "fmi2DeSerializeFMUstate": (I, [V, V, Z, V]),
    "fmi2GetDirectionalDerivative": (I, [V, V, Z, V, Z, V, V]),
    "fmi2SetRealInputDerivatives": (I, [V, V, Z, V, V]),
    "fmi2GetRealOutputDerivatives": (I, [V, V, Z, V, V]),
    "fmi2DoStep": (I, [V, D, D, I]),
    "fmi2CancelStep": (I, [V]),
    "fmi2GetStatus": (I, [V, I, V]),
    "fmi2GetRealStatus": (I, [V, I, V]),
    "fmi2GetIntegerStatus": (I, [V, I, V]),
    "fmi2GetBooleanStatus": (I, [V, I, V]),
    "fmi2GetStringStatus": (I, [V, I, V]),
}
# The functions taking a component (all but the two string getters and fmi2Instantiate).
COMPONENT_FUNCTIONS = [n for n in SIGNATURES if n not in ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate")]


def extract_all(dest=None):
    """Unzip both FMUs of dist/ into dest (a fresh temporary directory by default) and both FMI 3.0
    archives of dist/fmi3/ into dest/fmi3 (for fmi3.py); returns dest."""
    dest = pathlib.Path(dest or tempfile.mkdtemp(prefix="hostile_fmu_"))
    for key, ident in MODELS.items():
        for archive, target in ((DIST / f"{ident}.fmu", dest / ident), (DIST / "fmi3" / f"{ident}.fmu", dest / "fmi3" / ident)):
            target.mkdir(parents=True, exist_ok=True)
            with zipfile.ZipFile(archive) as z:
                z.extractall(target)
    return dest


def load(root, key):
    """The FMU of a probe's model key: fmi.Fmu for "plant"/"ctrl", fmi3.Fmu3 for "plant3"/"ctrl3"."""
    if key.endswith("3"):
        from . import fmi3
        return fmi3.Fmu3(root, key)
    return Fmu(root, key)


class Fmu:
    """One FMU binary loaded with ctypes plus its model description."""

    def __init__(self, root, key):
        self.key = key
        self.ident = MODELS[key]
        self.dir = pathlib.Path(root) / self.ident
        self.md = read_model_description(str(self.dir / "modelDescription.xml"))
        self.guid = self.md.guid
        self.lib = CDLL(str(self.dir / "binaries" / "linux64" / f"{self.ident}.so"))
        for name, (restype, argtypes) in SIGNATURES.items():
            f = getattr(self.lib, name)
            f.restype = restype
            f.argtypes = argtypes
        cs = self.md.coSimulation
        self.can_get_set_state = bool(cs.canGetAndSetFMUstate)
        self.can_serialize = bool(cs.canSerializeFMUstate)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.by_vr = {v.valueReference: v for v in self.md.modelVariables}
        self.n_vr = len(self.md.modelVariables)
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.params = [v for v in self.md.modelVariables if v.causality == "parameter"]
        self.real_inputs = [v.valueReference for v in self.inputs if v.type == "Real"]
        self.real_outputs = [v.valueReference for v in self.outputs if v.type == "Real"]
        self.fixed_real_params = [v for v in self.params if v.type == "Real" and v.variability == "fixed"]
        self.int_params = [v for v in self.params if v.type == "Integer"]
        self.tunable = [v for v in self.params if v.variability == "tunable"]
        self.tunable_real_params = [v for v in self.tunable if v.type == "Real"]
        self.real_params = [v for v in self.params if v.type == "Real"]  # fixed and tunable
        de = self.md.defaultExperiment
        self.step = float(de.stepSize) if de is not None and de.stepSize else 0.004

    def start(self, v):
        if v.start is None:
            return None
        return int(v.start) if v.type == "Integer" else float(v.start)

    def tuned(self, v, factor):
        """A valid value of the tunable Real parameter `v`: its start value times `factor`, except
        that T_c only goes down and T_s only up (so that T_c <= T_s holds whatever is tuned), and a
        parameter starting at 0 (k1 of the controller) becomes 0.1 * factor."""
        start = self.start(v)
        if start == 0.0:
            return 0.1 * factor
        if v.name == "T_c":
            factor = min(factor, 1.0 / factor)
        elif v.name == "T_s":
            factor = max(factor, 1.0 / factor)
        return start * factor


# ------------------------------------------------------------------ logging
_captures = {}
_ids = itertools.count(1)


def _dispatch(env, instance_name, status, category, message):
    capture = _captures.get(env)
    if capture is not None:
        capture.append((instance_name, status, category, message))


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)  # alive for the whole process
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def make_callbacks(logger="proxy"):
    """(callbacks struct, env id, record list). logger: 'proxy' | 'null' (a NULL logger pointer)."""
    env = next(_ids)
    records = []
    cb = fmi2CallbackFunctions()
    cb.allocateMemory = _ALLOC
    cb.freeMemory = _FREE
    cb.componentEnvironment = env
    if logger == "proxy":
        _captures[env] = records
        cb.logger = _LOGGER
        addLoggerProxy(byref(cb))  # formats the variadic message, then calls _LOGGER
    elif logger == "null":
        cb.logger = fmi2CallbackLoggerTYPE()  # NULL function pointer
    else:
        raise ValueError(logger)
    return cb, env, records


# ------------------------------------------------------------------ arrays
def uints(values):
    return (c_uint * max(len(values), 1))(*[v & 0xFFFFFFFF for v in values])


def doubles(values):
    return (c_double * max(len(values), 1))(*values)


def ints(values):
    return (c_int * max(len(values), 1))(*values)


class Instance:
    """An fmi2Component of `fmu` (or NULL if fmi2Instantiate refused)."""

    def __init__(self, fmu, name=b"hostile", guid=None, fmu_type=1, logging_on=0, logger="proxy",
                 callbacks="struct", resource=None):
        self.fmu = fmu
        self.lib = fmu.lib
        self.logger = logger
        self.cb, self.env, self.records = make_callbacks(logger)
        guid = fmu.guid.encode() if guid is None else guid
        if resource is None:
            resource = (fmu.dir / "resources").as_uri().encode()
        cbp = byref(self.cb) if callbacks == "struct" else None
        self.c = self.lib.fmi2Instantiate(name, fmu_type, guid, resource, cbp, 0, logging_on)
        self.freed = False

    # -- log
    def messages(self, min_status=OK):
        return [m.decode("utf-8", "replace") for _, s, _, m in self.records if s >= min_status]

    def errors(self):
        return self.messages(ERROR)

    def clear_log(self):
        self.records.clear()

    def take_log(self):
        out = list(self.records)
        self.records.clear()
        return out

    def dump(self, last=6):
        return " | ".join(f"[{sname(s)}] {m.decode('utf-8', 'replace')}" for _, s, _, m in self.records[-last:])

    # -- calls
    def call(self, name, *args):
        return getattr(self.lib, name)(self.c, *args)

    def setup(self, start=0.0, stop=None, tol=None):
        return self.call("fmi2SetupExperiment", int(tol is not None), tol or 0.0, start,
                         int(stop is not None), 0.0 if stop is None else stop)

    def enter(self):
        return self.call("fmi2EnterInitializationMode")

    def exit(self):
        return self.call("fmi2ExitInitializationMode")

    def terminate(self):
        return self.call("fmi2Terminate")

    def reset(self):
        return self.call("fmi2Reset")

    def step(self, t, h, no_set_prior=1):
        return self.call("fmi2DoStep", t, h, no_set_prior)

    def free(self):
        if not self.freed and self.c:
            self.lib.fmi2FreeInstance(self.c)
        self.freed = True

    def get_real(self, vrs):
        out = doubles([0.0] * len(vrs))
        status = self.call("fmi2GetReal", uints(vrs), len(vrs), out)
        return status, list(out)[:len(vrs)]

    def set_real(self, vrs, values):
        return self.call("fmi2SetReal", uints(vrs), len(vrs), doubles(values))

    def get_int(self, vrs):
        out = ints([0] * len(vrs))
        status = self.call("fmi2GetInteger", uints(vrs), len(vrs), out)
        return status, list(out)[:len(vrs)]

    def set_int(self, vrs, values):
        return self.call("fmi2SetInteger", uints(vrs), len(vrs), ints(values))

    def init(self, start=0.0, stop=None):
        """setupExperiment + enter + exit; returns the list of statuses."""
        return [self.setup(start, stop), self.enter(), self.exit()]

    def real_status(self, kind=LAST_SUCCESSFUL_TIME):
        v = c_double(-12345.0)
        return self.call("fmi2GetRealStatus", kind, byref(v)), v.value

    def bool_status(self, kind=TERMINATED_KIND):
        v = c_int(-7)
        return self.call("fmi2GetBooleanStatus", kind, byref(v)), v.value

    def status_status(self, kind=DO_STEP_STATUS):
        v = c_int(-7)
        return self.call("fmi2GetStatus", kind, byref(v)), v.value

    def get_fmu_state(self, holder=None):
        holder = holder if holder is not None else c_void_p()
        return self.call("fmi2GetFMUstate", byref(holder)), holder

    def free_fmu_state(self, holder):
        return self.call("fmi2FreeFMUstate", byref(holder))

    def serialize(self, holder):
        """(status, bytes or None)"""
        size = c_size_t(0)
        s = self.call("fmi2SerializedFMUstateSize", holder, byref(size))
        if s != OK:
            return s, None
        buf = (ctypes_char * max(size.value, 1))()
        s = self.call("fmi2SerializeFMUstate", holder, buf, size.value)
        return s, bytes(buf)[:size.value]

    def deserialize(self, blob):
        holder = c_void_p()
        buf = (ctypes_char * max(len(blob), 1)).from_buffer_copy(blob if blob else b"\0")
        s = self.call("fmi2DeSerializeFMUstate", buf, len(blob), byref(holder))
        return s, holder


from ctypes import c_char as ctypes_char  # noqa: E402


def drive_to(fmu, state, **kw):
    """A fresh instance in `state` (one of STATES). Returns (instance, problem or None)."""
    inst = Instance(fmu, **kw)
    if not inst.c:
        return inst, "fmi2Instantiate returned NULL"
    h = fmu.step
    if state == "Instantiated":
        return inst, None
    if state == "AfterReset":
        st = inst.init() + [inst.step(0.0, h), inst.reset()]
        return inst, None if all(s == OK for s in st) else f"setup statuses {st}: {inst.dump()}"
    st = [inst.setup(0.0), inst.enter()]
    if state == "InitializationMode":
        return inst, None if st == [OK, OK] else f"setup statuses {st}: {inst.dump()}"
    st += [inst.exit(), inst.step(0.0, h)]
    if state == "StepComplete":
        return inst, None if all(s == OK for s in st) else f"setup statuses {st}: {inst.dump()}"
    if state == "Terminated":
        st.append(inst.terminate())
        return inst, None if all(s == OK for s in st) else f"setup statuses {st}: {inst.dump()}"
    if state == "Error":
        s = failing_step(inst, h, h)
        return inst, None if s == ERROR else f"could not reach Error by a failing doStep (status {sname(s)})"
    raise ValueError(state)


STATES = ["Instantiated", "InitializationMode", "StepComplete", "Terminated", "Error", "AfterReset"]


def failing_step(inst, t, h):
    """Set finite but absurd inputs and call doStep at t; returns its status (Error expected)."""
    vrs = inst.fmu.real_inputs
    s = inst.set_real(vrs, [1e308] * len(vrs))
    if s != OK:
        return -1
    return inst.step(t, h)
