"""Raw ctypes access to the FMI 2.0 and FMI 3.0 Co-Simulation binaries, for hostile-caller probes
and the fuzzer, written once: `Fmu` and `Instance` speak the neutral names of versions.py, and
each version's binding (fmi2.py, fmi3.py) fills in its C signatures and the few calls whose
arguments differ.

Every exported function is declared with `c_void_p` for its pointer arguments, so a probe can
pass NULL (None), a ctypes array, `byref(...)` or a raw address. Log messages are collected per
instance as (instance name, status, category, message), dispatched by the environment pointer.

Model keys: "plant", "ctrl" (FMI 2.0, dist/*.fmu) and "plant3", "ctrl3" (FMI 3.0,
dist/fmi3/*.fmu). This module never touches the FMU tree: it works on an extracted copy (see
`extract_all`).
"""
import itertools
import pathlib
import tempfile
import zipfile
from ctypes import CDLL, byref, c_double, c_int32, c_size_t, c_uint32, c_uint8, c_void_p

from fmpy import read_model_description

from . import versions
from .versions import MODELS, KEYS  # noqa: F401

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
DIST = ROOT / "dist"

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = 0, 1, 2, 3, 4, 5
STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
VALID_STATUSES = {OK, WARNING, DISCARD, ERROR}


def sname(status):
    return STATUS_NAMES.get(status, f"undefined({status})")


def all_ok(statuses):
    return all(s == OK for s in statuses)


def archive(ident, version):
    return DIST / versions.fact(version, "archive_dir") / f"{ident}.fmu"


def extract_all(dest=None):
    """Unzip the FMI 2.0 and FMI 3.0 archives of both models into dest/<dir>/<identifier> (a fresh
    temporary directory by default); returns dest."""
    dest = pathlib.Path(dest or tempfile.mkdtemp(prefix="hostile_fmu_"))
    for ident in MODELS.values():
        for version in (2, 3):
            target = dest / versions.fact(version, "archive_dir") / ident
            target.mkdir(parents=True, exist_ok=True)
            with zipfile.ZipFile(archive(ident, version)) as z:
                z.extractall(target)
    return dest


def load(root, key):
    """The Fmu of a model key (see versions.KEYS)."""
    _, version = KEYS[key]
    if version == 2:
        from .fmi2 import Fmu2
        return Fmu2(root, key)
    from .fmi3 import Fmu3
    return Fmu3(root, key)


def other_model(key):
    """The key of the other model in the same version."""
    model, version = KEYS[key]
    return versions.key("ctrl" if model == "plant" else "plant", version)


def other_version(key):
    """The key of the same model in the other version."""
    model, version = KEYS[key]
    return versions.key(model, 5 - version)


# ------------------------------------------------------------------ arrays
def uints(values):
    return (c_uint32 * max(len(values), 1))(*[v & 0xFFFFFFFF for v in values])


def doubles(values):
    return (c_double * max(len(values), 1))(*values)


def ints(values):
    return (c_int32 * max(len(values), 1))(*values)


BYTE = c_uint8  # fmi2Byte (char) and fmi3Byte alike: one byte

# ------------------------------------------------------------------ logging
_captures = {}
_names = {}
_ids = itertools.count(1)


def new_environment(name=b""):
    """(environment id, record list) of a new instance; `dispatch` appends to the list."""
    env = next(_ids)
    records = []
    _captures[env] = records
    _names[env] = name or b""
    return env, records


def dispatch(env, instance_name, status, category, message):
    capture = _captures.get(env)
    if capture is not None:
        name = _names.get(env, b"") if instance_name is None else instance_name
        capture.append((name, status, category or b"", message or b""))


# ------------------------------------------------------------------ the FMU
class Fmu:
    """One FMU binary loaded with ctypes plus its model description. A binding sets VERSION,
    SIGNATURES, TABLE (its state table module) and STATES (the states drive_to reaches)."""
    VERSION = None
    SIGNATURES = {}
    TABLE = None
    STATES = []

    def __init__(self, root, key):
        self.key = key
        self.model, version = KEYS[key]
        assert version == self.VERSION, (key, self.VERSION)
        self.version = version
        self.ident = MODELS[self.model]
        self.dir = pathlib.Path(root) / versions.fact(version, "archive_dir") / self.ident
        self.md = read_model_description(str(self.dir / "modelDescription.xml"))
        self.token = self.md.guid  # fmpy's name for the FMI 3.0 instantiationToken too
        self.lib = CDLL(str(self.dir / "binaries" / versions.fact(version, "platform") / f"{self.ident}.so"))
        for name, (restype, argtypes) in self.SIGNATURES.items():
            f = getattr(self.lib, name)
            f.restype = restype
            f.argtypes = argtypes
        self.table = self.TABLE
        self.states = list(self.STATES)
        cs = self.md.coSimulation
        self.can_get_set_state = bool(getattr(cs, "canGetAndSetFMUstate", False))
        self.can_serialize = bool(getattr(cs, "canSerializeFMUstate", False))
        ft, it = versions.fact(version, "float_type"), versions.fact(version, "int_type")
        self.variables = list(self.md.modelVariables)
        self.vars = {v.name: v for v in self.variables}
        self.by_vr = {v.valueReference: v for v in self.variables}
        self.max_vr = max(self.by_vr)
        self.first_unknown_vr = self.max_vr + 1
        self.independent = [v for v in self.variables if v.causality == "independent"]
        self.inputs = [v for v in self.variables if v.causality == "input"]
        self.outputs = [v for v in self.variables if v.causality == "output"]
        self.params = [v for v in self.variables if v.causality == "parameter"]
        self.float_inputs = [v.valueReference for v in self.inputs if v.type == ft]
        self.float_outputs = [v.valueReference for v in self.outputs if v.type == ft]
        self.floats = [v.valueReference for v in self.variables if v.type == ft]
        self.int_params = [v for v in self.params if v.type == it]
        self.float_params = [v for v in self.params if v.type == ft]  # fixed and tunable
        self.fixed_float_params = [v for v in self.float_params if v.variability == "fixed"]
        self.tunable = [v for v in self.params if v.variability == "tunable"]
        self.tunable_float_params = [v for v in self.tunable if v.type == ft]
        self.instance_functions = [n for n in self.SIGNATURES if n not in self.NO_INSTANCE]
        de = self.md.defaultExperiment
        self.step = float(de.stepSize) if de is not None and de.stepSize else 0.004

    NO_INSTANCE = ()  # the functions that take no instance (set by the binding)

    def fn(self, name):
        """This version's function of a neutral name (versions.CALLS)."""
        return versions.call(self.version, name)

    def is_int(self, v):
        return v.type == versions.fact(self.version, "int_type")

    def start(self, v):
        if v.start is None:
            return None
        return int(v.start) if self.is_int(v) else float(v.start)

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


# ------------------------------------------------------------------ an instance
class Instance:
    """An instance of `fmu` (c is NULL if instantiation refused). The binding implements
    _instantiate, enter, step, array_call and track_time."""
    step_out = None  # FMI 3.0: the out-arguments of the last doStep

    # (label, keywords of fmu, whether refused: True, False, or "silent": NULL with no logger to tell)
    REFUSED_INSTANTIATIONS = []

    def __init__(self, fmu, name=b"hostile", token=None, logging_on=False, logger="proxy", resource=None,
                 event_mode_used=False, null_token=False, null_resource=False, **version_kw):
        """token, resource None: the FMU's own (null_token, null_resource: pass NULL instead)."""
        self.fmu = fmu
        self.lib = fmu.lib
        self.logger = logger
        self.event_mode_used = event_mode_used
        self.env, self.records = new_environment(name)
        token = None if null_token else fmu.token.encode() if token is None else token
        self.null_resource = null_resource
        self.c = self._instantiate(name, token, logging_on, logger, resource, **version_kw)
        self.freed = False

    # -- log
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

    def op(self, name, *args):
        """Call the function of a neutral name."""
        return self.call(self.fmu.fn(name), *args)

    def exit(self):
        return self.op("exit")

    def init(self, start=0.0, stop=None):
        """Into the stepping state (StepComplete, Step Mode): the statuses of every call made."""
        st = [*self.enter_statuses(start, stop), self.exit()]
        if self.event_mode_used:
            st += self.leave_event_mode()
        return st

    def terminate(self):
        return self.op("terminate")

    def reset(self):
        return self.op("reset")

    def free(self):
        if not self.freed and self.c:
            self.op("free")
        self.freed = True

    def _get(self, name, array, vrs, n_values):
        out = array([0] * len(vrs))
        s = self.array_call(name, uints(vrs), len(vrs), out, len(vrs) if n_values is None else n_values)
        return s, list(out)[:len(vrs)]

    def _set(self, name, array, vrs, values, n_values):
        return self.array_call(name, uints(vrs), len(vrs), array(values), len(values) if n_values is None else n_values)

    def get_float(self, vrs, n_values=None):
        """(status, values) of the Real/Float64 variables `vrs` (n_values: FMI 3.0's nValues)."""
        return self._get("get_float", doubles, vrs, n_values)

    def set_float(self, vrs, values, n_values=None):
        return self._set("set_float", doubles, vrs, values, n_values)

    def get_int(self, vrs, n_values=None):
        return self._get("get_int", ints, vrs, n_values)

    def set_int(self, vrs, values, n_values=None):
        return self._set("set_int", ints, vrs, values, n_values)

    def read_back(self, v):
        """(status, value) of the variable `v`."""
        s, vals = self.get_int([v.valueReference]) if self.fmu.is_int(v) else self.get_float([v.valueReference])
        return s, vals[0]

    def set_one(self, v, value):
        return self.set_int([v.valueReference], [value]) if self.fmu.is_int(v) else self.set_float([v.valueReference], [value])

    # -- FMU state
    def get_fmu_state(self, holder=None):
        holder = holder if holder is not None else c_void_p()
        return self.op("get_state", byref(holder)), holder

    def set_fmu_state(self, holder):
        return self.op("set_state", holder)

    def free_fmu_state(self, holder):
        return self.op("free_state", byref(holder))

    def serialize(self, holder):
        """(status, bytes or None)"""
        size = c_size_t(0)
        s = self.op("state_size", holder, byref(size))
        if s != OK:
            return s, None
        buf = (BYTE * max(size.value, 1))()
        s = self.op("serialize", holder, buf, size.value)
        return s, bytes(buf)[:size.value]

    def deserialize(self, blob):
        holder = c_void_p()
        buf = (BYTE * max(len(blob), 1)).from_buffer_copy(blob if blob else b"\0")
        s = self.op("deserialize", buf, len(blob), byref(holder))
        return s, holder

    # -- what the binding provides
    def _instantiate(self, name, token, logging_on, logger, resource, **version_kw):
        raise NotImplementedError

    def enter_statuses(self, start=0.0, stop=None, tol=None):
        """Into Initialization Mode with this experiment: the statuses of every call made."""
        raise NotImplementedError

    def enter_mode(self):
        """The enterInitializationMode function alone (FMI 2.0: without fmi2SetupExperiment)."""
        raise NotImplementedError

    def refusal(self, fn, state, legal):
        """Why a call of `fn` with valid arguments in `state` must be refused: None if it must not;
        else (why, Discard allowed, a check of the message or None, check usability even when the
        refusal was not as expected)."""
        raise NotImplementedError

    def call_other(self, fn, t, state, extra):
        """Call a function that has no neutral name with valid (well-formed) arguments: its status."""
        raise NotImplementedError

    def enter(self, start=0.0, stop=None, tol=None):
        """Into Initialization Mode: the first status that is not OK, or OK."""
        return next((s for s in self.enter_statuses(start, stop, tol) if s != OK), OK)

    def leave_event_mode(self):
        raise NotImplementedError

    def step(self, t, h, no_set_prior=True):
        raise NotImplementedError

    def array_call(self, name, vrs, n_vrs, values, n_values):
        raise NotImplementedError

    def track_time(self):
        """(status, the time the instance has reached)."""
        raise NotImplementedError


def missing_archives():
    """The FMU archives of dist/ that are not there (both models, both versions)."""
    return [a for ident in MODELS.values() for a in (archive(ident, 2), archive(ident, 3)) if not a.is_file()]


def new(fmu, **kw):
    """A new instance of `fmu` (of its version's Instance class)."""
    return fmu.INSTANCE(fmu, **kw)


def stepping(fmu):
    """The state in which doStep is legal: StepComplete (FMI 2.0), StepMode (FMI 3.0)."""
    return fmu.table.STEPPING


def drive_to(fmu, state, **kw):
    """A fresh instance in `state` (one of fmu.states). Returns (instance, problem or None).
    FMI 3.0: EventMode and StepMode(eventModeUsed) use eventModeUsed = true, the others false."""
    inst = fmu.INSTANCE(fmu, event_mode_used=state in ("EventMode", "StepMode(eventModeUsed)"), **kw)
    if not inst.c:
        return inst, f"{fmu.fn('instantiate')} returned NULL"
    h = fmu.step

    def done(st):
        return inst, None if all_ok(st) else f"setup statuses {[sname(s) for s in st]}: {inst.dump()}"

    if state == "Instantiated":
        return inst, None
    if state == "AfterReset":
        return done(inst.init() + [inst.step(0.0, h), inst.reset()])
    if state == "InitializationMode":
        return done(inst.enter_statuses())
    if state == "EventMode":
        return done(inst.enter_statuses() + [inst.exit()])
    st = inst.init() + [inst.step(0.0, h)]
    if state in ("StepComplete", "StepMode", "StepMode(eventModeUsed)"):
        return done(st)
    if state == "Terminated":
        return done(st + [inst.terminate()])
    if state == "Error":
        s = failing_step(inst, h, h)
        return inst, None if s == ERROR else f"could not reach Error by a failing doStep (status {sname(s)})"
    raise ValueError(state)


def failing_step(inst, t, h):
    """Set finite but absurd inputs and call doStep at t; returns its status (Error expected)."""
    vrs = inst.fmu.float_inputs
    if inst.set_float(vrs, [1e308] * len(vrs)) != OK:
        return -1
    return inst.step(t, h)
