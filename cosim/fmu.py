"""The one fmpy-based FMU wrapper of the package and of its tests.

- `Archive`: one .fmu, its model description and extracted directory (`unpack(path)` extracts
  an archive once per process).
- `Log`: the messages one instance logged, as the FMU passed them. FMI 2.0: fmpy's native logger
  proxy formats the variadic message, as a C master's printf-style logger would; FMI 3.0: the
  non-variadic logMessage callback.
- `instantiate(fmu, name, ...)`: an instantiated fmpy FMU2Slave / FMU3Slave (or, with
  kind="me", FMU2Model / FMU3Model) with its own `log`, and on top of fmpy's API: set/get by
  variable name, `set_values`, `initialize`, `step`, `reals` (preallocated ctypes buffers for the
  per-step calls), `raw*` calls that return the status instead of raising (for the error tests),
  `close`. Reset and FMU state are fmpy's own methods (reset, getFMUstate / getFMUState, ...).
- `Slave(fmu, name, start_values)`: an instantiated and initialized Co-Simulation instance.
- `declared(model)`: the committed modelDescription of "LuGreBallScrew" or "FrictionController"
  (rendered from the Rust variable declaration, kept current by a test), for the defaults, units
  and default experiment without an FMU at hand; `DEFAULT_STEP` is its communication step;
  `study_case(fmu, "case2")` the parameter factors of a case the description's annotation names.
"""

from __future__ import annotations

import itertools
import tempfile
import weakref
import xml.etree.ElementTree as ET
from ctypes import byref, c_bool, c_double, c_int, c_int32, c_uint, c_uint32
from functools import lru_cache
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.logging import addLoggerProxy

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


# ---------------------------------------------------------------- archives
class Archive:
    """One FMU archive: `md` its parsed description, `unzipdir` where it is extracted."""

    def __init__(self, md, unzipdir, path=None):
        self.md, self.unzipdir, self.path = md, str(unzipdir), None if path is None else str(path)
        self.vars = {v.name: v for v in md.modelVariables}

    @property
    def fmi_version(self) -> int:
        return int(self.md.fmiVersion.split(".")[0])

    def instantiate(self, name="instance", **options) -> "Instance":
        return instantiate(self, name, **options)

    def start_values(self) -> dict:
        """Declared start values of the parameters, by name."""
        return {v.name: float(v.start) for v in self.md.modelVariables
                if v.causality == "parameter" and v.start is not None}


# The descriptions build.rs renders from the variable declarations (tests/model_descriptions.rs
# checks that these copies are the ones the build embeds).
DESCRIPTIONS = Path(__file__).resolve().parent.parent / "modelDescription"


@lru_cache(maxsize=None)
def declared(model: str) -> Archive:
    """The declared description of `model` ("LuGreBallScrew", "FrictionController"), not extracted."""
    path = DESCRIPTIONS / f"{model}.xml"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the committed model descriptions are not there (a checkout of "
                                "the repository has them)")
    return Archive(read_model_description(str(path)), DESCRIPTIONS, path)


def declared_units(model: str) -> dict:
    """The unit of each of `model`'s variables that has one, by name."""
    return {v.name: v.unit for v in declared(model).md.modelVariables if v.unit}


def study_case(fmu, name: str) -> dict:
    """{parameter: factor} of the parameter set `name` ("case2") that the FMU's FMI 2.0 description
    declares in its vendor annotation (`<StudyCase name=... factor=... parameters=...>`). An FMI
    3.0 FMU's description has none (an importer, the fmi crate, refuses annotation elements): the
    committed FMI 2.0 description of the same model, from the same declaration, answers."""
    archive = unpack(fmu)
    own = Path(archive.path) if archive.path and archive.path.endswith(".xml") else Path(archive.unzipdir) / "modelDescription.xml"
    paths = [own] if archive.fmi_version == 2 else [DESCRIPTIONS / f"{archive.md.modelName}.xml"]
    for path in paths:
        for case in ET.parse(path).getroot().iter("StudyCase"):
            if case.get("name") == name:
                return {parameter: float(case.get("factor")) for parameter in case.get("parameters").split()}
    raise KeyError(f"{paths[0]} declares no study case {name!r}")


# The default experiment's communication step: the controller's sample period.
DEFAULT_STEP = float(declared("FrictionController").md.defaultExperiment.stepSize)


_EXTRACTED = tempfile.TemporaryDirectory(prefix="cosim-")  # removed at interpreter exit


@lru_cache(maxsize=None)
def _unpack(path: str) -> Archive:
    md = read_model_description(path)
    return Archive(md, extract(path, unzipdir=tempfile.mkdtemp(dir=_EXTRACTED.name)), path)


def unpack(fmu) -> Archive:
    """An Archive as it is, or the .fmu at a path extracted once per process."""
    return fmu if isinstance(fmu, Archive) else _unpack(str(fmu))


def start_values(fmu) -> dict:
    """Declared start values of an FMU's parameters, by name."""
    return unpack(fmu).start_values()


# ---------------------------------------------------------------- logging
# fmpy's native FMI 2.0 logger proxy keeps one Python logger for the whole process (the one
# given last), so every instance gets that same logger and a key as its componentEnvironment,
# which the FMU passes back with each message: the key says whose Log it goes to.
_FMI2_LOGS: "weakref.WeakValueDictionary[int, Log]" = weakref.WeakValueDictionary()
_NEXT_KEY = itertools.count(1)


def _fmi2_dispatch(env, instance_name, status, category, message):
    log = _FMI2_LOGS.get(env or 0)
    if log is not None:
        log.records.append((instance_name, status, category, message))


_FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_dispatch)  # kept alive for the whole process
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


class Log:
    """What one instance logged: `records` of (instance name, status, category, message), the
    texts as bytes exactly as the FMU passed them."""

    def __init__(self):
        self.records: list[tuple[bytes, int, bytes, bytes]] = []
        self._fmi2 = None

    def fmi2_callbacks(self) -> fmi2CallbackFunctions:
        """The fmi2CallbackFunctions of this log (one struct per log, kept with it)."""
        if self._fmi2 is None:
            key = next(_NEXT_KEY)
            _FMI2_LOGS[key] = self
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = _FMI2_LOGGER
            callbacks.allocateMemory = _ALLOC
            callbacks.freeMemory = _FREE
            callbacks.stepFinished = fmi2StepFinishedTYPE(0)
            callbacks.componentEnvironment = key
            # ctypes cannot read the variadic arguments: fmpy's native proxy formats them
            # before calling the Python logger. It replaces callbacks.logger, so it is applied
            # once to this fresh struct.
            addLoggerProxy(byref(callbacks))
            self._fmi2 = callbacks
        return self._fmi2

    def fmi3_callback(self, instance_name: str):
        """A logMessage function for fmpy's FMU3 instantiate (FMI 3.0 passes no instance name)."""
        name = instance_name.encode()

        def log_message(_env, status, category, message):
            self.records.append((name, status, category, message))

        return log_message

    def messages(self, min_status=OK) -> list[str]:
        return [m.decode("utf-8", "replace") for _, s, _, m in self.records if s >= min_status]

    def errors(self) -> list[str]:
        return self.messages(ERROR)

    def entries(self) -> list[tuple[int, str, str]]:
        """(status, category, message), decoded."""
        return [(s, (c or b"").decode("utf-8", "replace"), (m or b"").decode("utf-8", "replace"))
                for _, s, c, m in self.records]

    def clear(self) -> None:
        self.records.clear()

    def dump(self) -> str:
        return "\n".join(f"[{STATUS_NAMES[s]}] {c.decode()}: {m.decode('utf-8', 'replace')}"
                         for _, s, c, m in self.records)


# ---------------------------------------------------------------- instances
class Instance:
    """What the FMI 2.0 and 3.0 wrappers share; mixed into fmpy's classes, so every fmpy method
    (setReal, doStep, getFMUstate, reset, ...) is there too."""

    archive: Archive
    log: Log
    time: float = 0.0
    _REAL: str
    _INTEGER: str

    @property
    def variables(self) -> dict:
        return self.archive.vars

    @property
    def description(self):
        return self.archive.md

    @property
    def messages(self) -> list[tuple[int, str, str]]:
        """The log as (status, category, message)."""
        return self.log.entries()

    def vr(self, name: str) -> int:
        try:
            return self.archive.vars[name].valueReference
        except KeyError:
            raise KeyError(f"{self.archive.md.modelName} has no variable {name!r}") from None

    def _variable(self, name):
        try:
            return self.archive.vars[name]
        except KeyError:
            raise KeyError(f"{self.archive.md.modelName} has no variable {name!r}") from None

    def set(self, name: str, value) -> None:
        """Sets one variable by name, as its declared type (Integer / Int32, else Real / Float64),
        through fmpy's set<Type> of this version (setReal, setFloat64, ...)."""
        v = self._variable(name)
        integer = v.type == self._INTEGER
        setter = getattr(self, "set" + (self._INTEGER if integer else self._REAL))
        setter([v.valueReference], [int(value) if integer else float(value)])

    def get(self, name: str):
        v = self._variable(name)
        getter = getattr(self, "get" + (self._INTEGER if v.type == self._INTEGER else self._REAL))
        return getter([v.valueReference])[0]

    def set_values(self, values: dict) -> None:
        """Sets variables by name, one call each, in the given order."""
        for name, value in values.items():
            self.set(name, value)

    def reals(self, names: list[str]) -> "RealBuffer":
        """A reusable buffer for getting or setting these Real variables in one call."""
        return RealBuffer(self, names)

    def raw(self, function: str, *args) -> int:
        """Status of <function>(instance, *args), the ctypes function fmpy wraps, unchecked
        (so fmpy does not raise on an error status)."""
        return self._functions[function](self.component, *args)

    def step(self, h: float) -> None:
        self.doStep(self.time, h)
        self.time = self.time + h

    def free(self) -> None:
        """Terminates and frees the instance (fmpy raises if the FMU refuses the termination)."""
        try:
            self.terminate()
        finally:
            self.freeInstance()

    def close(self) -> None:
        """Frees the instance whatever state it is in (terminate errors are ignored)."""
        try:
            self.terminate()
        except Exception:
            pass
        self.freeInstance()


class _FMI2(Instance):
    _REAL, _INTEGER = "Real", "Integer"

    def _instantiate(self, logging, options):
        self.instantiate(callbacks=self.log.fmi2_callbacks(), loggingOn=logging, **options)

    def initialize(self, start_values: dict | None = None, start_time: float = 0.0,
                   stop_time: float | None = None) -> None:
        """setupExperiment, enterInitializationMode, the start values, exitInitializationMode."""
        self.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.enterInitializationMode()
        self.set_values(start_values or {})
        self.exitInitializationMode()
        self.time = start_time

    def _raw_set(self, function, c_type, vrs, values) -> int:
        n = len(vrs)
        return self.raw(function, (c_uint * n)(*vrs), n, (c_type * n)(*values))

    def _raw_get(self, function, c_type, vrs):
        """(status, values)"""
        n = len(vrs)
        out = (c_type * n)()
        status = self.raw(function, (c_uint * n)(*vrs), n, out)
        return status, list(out)

    def raw_set_real(self, vrs, values) -> int:
        return self._raw_set("fmi2SetReal", c_double, vrs, values)

    def raw_get_real(self, vrs):
        """(status, values)"""
        return self._raw_get("fmi2GetReal", c_double, vrs)

    def raw_set_integer(self, vrs, values) -> int:
        return self._raw_set("fmi2SetInteger", c_int, vrs, values)

    def raw_get_integer(self, vrs):
        """(status, values)"""
        return self._raw_get("fmi2GetInteger", c_int, vrs)

    def raw_do_step(self, t, h) -> int:
        return self.raw("fmi2DoStep", c_double(t), c_double(h), 1)


class _FMI3(Instance):
    _REAL, _INTEGER = "Float64", "Int32"

    def _instantiate(self, logging, options):
        self.instantiate(loggingOn=logging, logMessage=self.log.fmi3_callback(self.instanceName), **options)

    def initialize(self, start_values: dict | None = None, start_time: float = 0.0,
                   stop_time: float | None = None) -> None:
        """enterInitializationMode, the start values, exitInitializationMode."""
        self.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        self.set_values(start_values or {})
        self.exitInitializationMode()
        self.time = start_time

    def raw_get_float64(self, vrs, n_values=None):
        """(status, values); `n_values` other than len(vrs) to test the FMU's check."""
        n = len(vrs)
        out = (c_double * max(n, 1))()
        status = self.raw("fmi3GetFloat64", (c_uint32 * n)(*vrs), n, out, n if n_values is None else n_values)
        return status, list(out)[:n]

    def raw_set_float64(self, vrs, values, n_values=None) -> int:
        n = len(vrs)
        return self.raw("fmi3SetFloat64", (c_uint32 * n)(*vrs), n, (c_double * n)(*values),
                        n if n_values is None else n_values)

    def raw_get_int32(self, vrs):
        """(status, values)"""
        n = len(vrs)
        out = (c_int32 * n)()
        return self.raw("fmi3GetInt32", (c_uint32 * n)(*vrs), n, out, n), list(out)

    def raw_do_step(self, t, h):
        """(status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
        flags = [c_bool(True), c_bool(True), c_bool(True)]
        last = c_double(float("nan"))
        status = self.raw("fmi3DoStep", c_double(t), c_double(h), c_bool(True), *(byref(f) for f in flags), byref(last))
        return (status, *(f.value for f in flags), last.value)


# fmpy binds the C functions by class name (FMU2... -> fmi2*, else fmi3*): keep the prefix.
class FMU2Instance(_FMI2, FMU2Slave):
    """FMI 2.0 Co-Simulation."""


class FMU2ModelInstance(_FMI2, FMU2Model):
    """FMI 2.0 Model Exchange."""


class FMU3Instance(_FMI3, FMU3Slave):
    """FMI 3.0 Co-Simulation."""


class FMU3ModelInstance(_FMI3, FMU3Model):
    """FMI 3.0 Model Exchange."""


_CLASSES = {(2, "cs"): FMU2Instance, (2, "me"): FMU2ModelInstance, (3, "cs"): FMU3Instance,
            (3, "me"): FMU3ModelInstance}


def instantiate(fmu, name: str = "instance", *, kind: str = "cs", guid: str | None = None,
                logging: bool = False, log: Log | None = None, **options) -> Instance:
    """An instantiated instance of `fmu` (an Archive or a path to a .fmu) with its own Log
    (`log`, or a new one; it keeps what the FMU logged even if instantiation fails).
    `guid`: another GUID / instantiation token than the description's; `options`: fmpy's
    instantiate options (FMI 3.0: eventModeUsed, earlyReturnAllowed, ...)."""
    archive = unpack(fmu)
    md = archive.md
    cls = _CLASSES[(archive.fmi_version, kind)]
    interface = md.coSimulation if kind == "cs" else md.modelExchange
    instance = cls(guid=md.guid if guid is None else guid, unzipDirectory=archive.unzipdir,
                   modelIdentifier=interface.modelIdentifier, instanceName=name)
    instance.archive = archive
    instance.log = Log() if log is None else log
    instance._instantiate(logging, options)
    return instance


def Slave(fmu, name: str = "instance", start_values: dict | None = None, start_time: float = 0.0,
          stop_time: float | None = None, logging: bool = False) -> Instance:
    """A Co-Simulation instance of `fmu` (path or Archive), instantiated and initialized with
    `start_values` set in initialization mode; `messages` collects its log."""
    instance = instantiate(fmu, name, logging=logging)
    try:
        instance.initialize(start_values, start_time=start_time, stop_time=stop_time)
    except BaseException:
        instance.close()
        raise
    return instance


class RealBuffer:
    """Value references and a ctypes array for repeated get/set of Real (Float64) variables in
    one call through fmpy's checked function (it raises on an error status)."""

    def __init__(self, instance: Instance, names: list[str]):
        self.instance = instance
        self.names = list(names)
        n = len(self.names)
        self.vr = (c_uint32 * n)(*[instance.vr(x) for x in self.names])
        self.values = (c_double * n)()
        self.n = n
        c = instance.component
        if isinstance(instance, _FMI3):
            self._get, self._set = instance.fmi3GetFloat64, instance.fmi3SetFloat64
            self._args = (c, self.vr, n, self.values, n)
        else:
            self._get, self._set = instance.fmi2GetReal, instance.fmi2SetReal
            self._args = (c, self.vr, n, self.values)

    def read(self):
        self._get(*self._args)
        return self.values

    def write(self, values) -> None:
        self.values[:] = values
        self._set(*self._args)
