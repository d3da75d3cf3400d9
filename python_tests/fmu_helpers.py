"""Low-level helpers around fmpy's FMU2Slave for the LuGreBallScrew and FrictionController tests.

- `LogCapture`: collects the FMU's log messages (formatted by fmpy's native logger proxy,
  so a message is exactly what a C master's printf-style logger would print).
- `new_slave` / `Slave`: an instantiated FMU2Slave with its own capture.
- `raw(...)`: call an fmi2 function and get its status code, without fmpy raising.
- `run_steps(...)`: drive the plant step by step with held inputs.
- `run_inputs(...)`: drive any FMU with per-step input traces (set, read, step).
- `FMU_NAMES`, `SPECIFIC`: the two packaged FMUs and what the FMU-generic tests need per FMU.
"""
import math
import pathlib
import zipfile
from ctypes import byref, c_double, c_int, c_uint

import numpy as np
from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_PATH = ROOT / "dist" / "LuGreBallScrew.fmu"
COMMITTED_XML = ROOT / "modelDescription" / "LuGreBallScrew.xml"
BUILD_HINT = "build it with: cd /work/main && cargo run --release --bin package"

FMU_NAMES = ("LuGreBallScrew", "FrictionController")
CTRL_PATH = ROOT / "dist" / "FrictionController.fmu"


def fmu_file(name):
    return ROOT / "dist" / f"{name}.fmu"


def committed_xml(name):
    return ROOT / "modelDescription" / f"{name}.xml"


class FMU:
    """One packaged FMU as the tests see it: path, parsed description, extracted directory."""

    def __init__(self, name, path, md, unzipdir):
        self.name, self.path, self.md, self.unzipdir = name, path, md, unzipdir
        self.committed_xml = committed_xml(name)
        self.vars = {v.name: v for v in md.modelVariables}
        self.spec = SPECIFIC[name]

    def __repr__(self):
        return f"FMU({self.name})"


# What the FMU-generic tests need to know about each FMU.
SPECIFIC = {
    "LuGreBallScrew": {
        "real_param": "J",            # a fixed Real parameter
        "int_param": "encoder_counts",  # a fixed Integer parameter
        # valid values different from the start values, where start*1.5 + 0.0625 (Real) or
        # start + 4096 (Integer) would not do
        "new_values": {"integrator_tolerance": 1e-9, "T_s": 0.25},
    },
    "FrictionController": {
        "real_param": "J",
        "int_param": "mode",
        "new_values": {"mode": 1, "reference": 0, "rfnn_learning_signal": 1, "computation_delay": 1,
                       "velocity_source": 2},
    },
}

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


def fmu_xml_bytes(fmu_path=FMU_PATH):
    with zipfile.ZipFile(fmu_path) as z:
        return z.read("modelDescription.xml")


# ---------------------------------------------------------------- logging
_captures = {}  # componentEnvironment id -> LogCapture
_next_id = [1]


def _dispatch(env, instance_name, status, category, message):
    capture = _captures.get(env)
    if capture is not None:
        capture.records.append((instance_name, status, category, message))


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)  # kept alive for the whole process
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


class LogCapture:
    """One fmi2CallbackFunctions struct per instance; messages dispatched by componentEnvironment."""

    def __init__(self):
        self.id = _next_id[0]
        _next_id[0] += 1
        _captures[self.id] = self
        self.records = []  # (instanceName bytes, status, category bytes, message bytes)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _LOGGER
        self.callbacks.allocateMemory = _ALLOC
        self.callbacks.freeMemory = _FREE
        self.callbacks.componentEnvironment = self.id
        # fmpy's native proxy formats the variadic message before calling the Python logger;
        # it replaces callbacks.logger, so it must be applied to a fresh struct each time.
        addLoggerProxy(byref(self.callbacks))

    def messages(self, min_status=OK):
        return [m.decode("utf-8", "replace") for _, s, _, m in self.records if s >= min_status]

    def errors(self):
        return self.messages(ERROR)

    def clear(self):
        self.records.clear()

    def dump(self):
        return "\n".join(f"[{STATUS_NAMES[s]}] {c.decode()}: {m.decode('utf-8', 'replace')}"
                         for _, s, c, m in self.records)


# ---------------------------------------------------------------- instances
def new_slave(unzipdir, md, name="plant", guid=None, logging_on=False, capture=None):
    """An instantiated FMU2Slave; `slave.log` is its LogCapture."""
    capture = capture or LogCapture()
    slave = FMU2Slave(guid=md.guid if guid is None else guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.log = capture
    slave.instantiate(loggingOn=logging_on, callbacks=capture.callbacks)
    return slave


def raw(slave, function, *args):
    """Status code of fmi2<function>(component, *args), without fmpy raising on errors."""
    return slave._functions[function](slave.component, *args)


def raw_set_real(slave, vrs, values):
    n = len(vrs)
    return raw(slave, "fmi2SetReal", (c_uint * n)(*vrs), n, (c_double * n)(*values))


def raw_get_real(slave, vrs):
    n = len(vrs)
    out = (c_double * n)()
    status = raw(slave, "fmi2GetReal", (c_uint * n)(*vrs), n, out)
    return status, list(out)


def raw_set_integer(slave, vrs, values):
    n = len(vrs)
    return raw(slave, "fmi2SetInteger", (c_uint * n)(*vrs), n, (c_int * n)(*values))


def raw_get_integer(slave, vrs):
    n = len(vrs)
    out = (c_int * n)()
    status = raw(slave, "fmi2GetInteger", (c_uint * n)(*vrs), n, out)
    return status, list(out)


def raw_do_step(slave, t, h):
    return raw(slave, "fmi2DoStep", c_double(t), c_double(h), 1)


def variables(md):
    return {v.name: v for v in md.modelVariables}


def set_params(slave, md, params):
    """Set parameters by name (Integer or Real, as declared)."""
    vs = variables(md)
    for name, value in params.items():
        v = vs[name]
        if v.type == "Integer":
            slave.setInteger([v.valueReference], [int(value)])
        else:
            slave.setReal([v.valueReference], [float(value)])


def initialized_slave(unzipdir, md, params=None, name="plant", start_time=0.0):
    slave = new_slave(unzipdir, md, name=name)
    set_params(slave, md, params or {})
    slave.setupExperiment(startTime=start_time)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave


def close(slave):
    try:
        slave.terminate()
    except Exception:
        pass
    slave.freeInstance()


OUTPUTS = ("q", "qdot", "z", "T_f", "q_meas")


def run_steps(slave, md, u_values, h, t_load_values=None, outputs=OUTPUTS, start_time=0.0):
    """Hold u_values[k] (and T_load) on [t_k, t_k + h); return {name: array of len(u)+1}
    with the outputs at every communication point t_0 .. t_n."""
    vs = variables(md)
    vr_u, vr_tl = vs["u"].valueReference, vs["T_load"].valueReference
    vr_out = [vs[n].valueReference for n in outputs]
    rows = [slave.getReal(vr_out)]
    t = start_time
    for k, u in enumerate(u_values):
        slave.setReal([vr_u], [float(u)])
        if t_load_values is not None:
            slave.setReal([vr_tl], [float(t_load_values[k])])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = start_time + (k + 1) * h  # computed, not accumulated, as a master would
        rows.append(slave.getReal(vr_out))
    arr = np.array(rows)
    return {n: arr[:, i] for i, n in enumerate(outputs)}


CTRL_OUTPUTS = ("u", "q_d", "e", "s", "z_hat", "T_z_hat", "T_d_hat", "U_hat")


def run_inputs(slave, md, inputs, h, outputs, start_time=0.0):
    """For k = 0 .. n-1: set inputs[name][k], read the outputs (row k, at t_k), doStep(t_k, h);
    then read the outputs once more at t_n with the last inputs held (row n).
    Returns {name: array of len n + 1}. Suits a direct-feedthrough FMU (the controller) as well
    as the plant (whose outputs at t_k do not depend on the inputs set at t_k)."""
    vs = variables(md)
    names = list(inputs)
    vr_in = [vs[n].valueReference for n in names]
    vr_out = [vs[n].valueReference for n in outputs]
    n = len(next(iter(inputs.values())))
    rows = []
    for k in range(n):
        slave.setReal(vr_in, [float(inputs[name][k]) for name in names])
        rows.append(slave.getReal(vr_out))
        slave.doStep(currentCommunicationPoint=start_time + k * h, communicationStepSize=h)
    rows.append(slave.getReal(vr_out))
    arr = np.array(rows)
    return {name: arr[:, i] for i, name in enumerate(outputs)}


def isclose_text(value):
    """Textual forms a message may use for a number."""
    if isinstance(value, float) and math.isnan(value):
        return ["nan"]
    if isinstance(value, float) and math.isinf(value):
        return ["-inf", "-infinity"] if value < 0 else ["inf", "infinity"]
    return sorted({str(value), repr(value), f"{value:g}", f"{value:e}", f"{float(value):.1f}"})
