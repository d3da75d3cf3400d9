"""fmpy's FMU3Slave over the FMI 3.0 archives in dist/fmi3/, for test_fmi3.py.

- `Instance`: an instantiated FMU3Slave with its own log (the non-variadic FMI 3.0 logger).
- `instance.raw(name, *args)`: the status of an fmi3 function, without fmpy raising.
- `closed_loop_fmi3(...)`: the Gauss-Seidel loop of cosim/loop.py over FMI 3.0.
"""
import pathlib
from ctypes import byref, c_bool, c_double, c_int32, c_uint32

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_NAMES = ("LuGreBallScrew", "FrictionController")
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4

PLANT_OUTPUTS = ["q", "qdot", "z", "T_f", "q_meas"]
CONTROLLER_OUTPUTS = ["u", "q_d", "e", "s", "z_hat", "T_z_hat", "T_d_hat", "U_hat"]


def fmu3_path(name):
    return ROOT / "dist" / "fmi3" / f"{name}.fmu"


def committed_xml3(name):
    return ROOT / "modelDescription" / "fmi3" / f"{name}.xml"


_unpacked = {}


def unpacked(name):
    """(model description, extracted directory) of dist/fmi3/<name>.fmu, once per process."""
    if name not in _unpacked:
        path = str(fmu3_path(name))
        _unpacked[name] = (read_model_description(path), extract(path))
    return _unpacked[name]


class Instance:
    """An FMU3Slave of one FMI 3.0 archive; `messages` collects (status, category, message)."""

    def __init__(self, name, instance_name="instance", event_mode_used=False, token=None):
        self.md, directory = unpacked(name)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages = []

        def log(_env, status, category, message):
            self.messages.append((status, category.decode(), message.decode(errors="replace")))

        self._log = fmi3LogMessageCallback(log)  # kept alive with the instance
        self.fmu = FMU3Slave(guid=self.md.guid if token is None else token, unzipDirectory=directory,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(eventModeUsed=event_mode_used, logMessage=self._log)

    def raw(self, function, *args):
        """Status of fmi3<function>(instance, *args): the ctypes function fmpy wraps, unchecked."""
        return self.fmu._functions[function](self.fmu.component, *args)

    def errors(self):
        return [m for s, _, m in self.messages if s >= ERROR]

    def vr(self, name):
        return self.vars[name].valueReference

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Int32":
            self.fmu.setInt32([v.valueReference], [int(value)])
        else:
            self.fmu.setFloat64([v.valueReference], [float(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Int32":
            return self.fmu.getInt32([v.valueReference])[0]
        return self.fmu.getFloat64([v.valueReference])[0]

    def initialize(self, start_values=None, stop_time=None):
        self.fmu.enterInitializationMode(startTime=0.0, stopTime=stop_time)
        for key, value in (start_values or {}).items():
            self.set(key, value)
        self.fmu.exitInitializationMode()

    def free(self):
        self.fmu.freeInstance()


def raw_get_float64(inst, vrs, n_values=None):
    n = len(vrs)
    out = (c_double * max(n, 1))()
    status = inst.raw("fmi3GetFloat64", (c_uint32 * n)(*vrs), n, out, n if n_values is None else n_values)
    return status, list(out)[:n]


def raw_set_float64(inst, vrs, values, n_values=None):
    n = len(vrs)
    return inst.raw("fmi3SetFloat64", (c_uint32 * n)(*vrs), n, (c_double * n)(*values), n if n_values is None else n_values)


def raw_get_int32(inst, vrs):
    n = len(vrs)
    out = (c_int32 * n)()
    return inst.raw("fmi3GetInt32", (c_uint32 * n)(*vrs), n, out, n), list(out)


def raw_do_step(inst, t, h):
    """(status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
    flags = [c_bool(True), c_bool(True), c_bool(True)]
    last = c_double(float("nan"))
    status = inst.raw("fmi3DoStep", c_double(t), c_double(h), c_bool(True), *(byref(f) for f in flags), byref(last))
    return (status, *(f.value for f in flags), last.value)


def closed_loop_fmi3(stop=40.0, step=0.004, mode=2, controller_values=None):
    """cosim.closed_loop(scheme="gauss-seidel") over FMI 3.0: at t_k read the plant's outputs,
    set q, qdot on the controller, read its outputs, set u on the plant, step both.
    Returns the same keys ("time", "plant.q", ..., "ctrl.u", ...)."""
    plant = Instance("LuGreBallScrew", "plant")
    ctrl = Instance("FrictionController", "controller")
    try:
        plant.initialize(stop_time=stop)
        ctrl.initialize({"mode": mode, **(controller_values or {})}, stop_time=stop)
        n = int(np.floor(stop / step + 1e-9))
        vr_plant = [plant.vr(x) for x in PLANT_OUTPUTS]
        vr_ctrl = [ctrl.vr(x) for x in CONTROLLER_OUTPUTS]
        vr_ctrl_in, vr_u = [ctrl.vr("q"), ctrl.vr("qdot")], [plant.vr("u")]
        iq, iqd, iu = PLANT_OUTPUTS.index("q"), PLANT_OUTPUTS.index("qdot"), CONTROLLER_OUTPUTS.index("u")
        traces = np.empty((n + 1, 1 + len(PLANT_OUTPUTS) + len(CONTROLLER_OUTPUTS)))
        for k in range(n + 1):
            t = k * step
            y = plant.fmu.getFloat64(vr_plant)
            ctrl.fmu.setFloat64(vr_ctrl_in, [y[iq], y[iqd]])
            c = ctrl.fmu.getFloat64(vr_ctrl)
            plant.fmu.setFloat64(vr_u, [c[iu]])
            traces[k] = [t, *y, *c]
            if k < n:
                ctrl.fmu.doStep(t, step)
                plant.fmu.doStep(t, step)
        result = {"time": traces[:, 0]}
        for i, name in enumerate(PLANT_OUTPUTS):
            result[f"plant.{name}"] = traces[:, 1 + i]
        for i, name in enumerate(CONTROLLER_OUTPUTS):
            result[f"ctrl.{name}"] = traces[:, 1 + len(PLANT_OUTPUTS) + i]
        return result
    finally:
        plant.free()
        ctrl.free()
