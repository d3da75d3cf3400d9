"""Test-only paths, constants and drivers for the LuGreBallScrew and FrictionController tests.
The FMU wrapper itself (instances with their own log, set/get by name, raw status-returning
calls, FMI 2.0 and 3.0) is cosim.fmu, the one the package uses.

- `FMU`: one packaged FMU (a cosim.fmu.Archive) with its committed description and specifics.
- `new_slave` / `initialized_slave`: cosim.fmu instances on an extracted FMI 2.0 archive.
- `run_steps(...)`: drive the plant step by step with held inputs.
- `run_inputs(...)`: drive any FMU with per-step input traces (set, read, step).
- `fmu3(name)`, `closed_loop_fmi3(...)`: the FMI 3.0 archives in dist/fmi3/ and the
  Gauss-Seidel loop of cosim/loop.py over them.
- `FMU_NAMES`, `SPECIFIC`: the two packaged FMUs and what the FMU-generic tests need per FMU.
"""
import math
import pathlib
import zipfile

import numpy as np

from cosim.fmu import (DISCARD, ERROR, FATAL, OK, STATUS_NAMES, WARNING, Archive,  # noqa: F401
                       DEFAULT_STEP, declared, instantiate, unpack)

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_PATH = ROOT / "dist" / "LuGreBallScrew.fmu"
COMMITTED_XML = ROOT / "modelDescription" / "LuGreBallScrew.xml"
BUILD_HINT = "build it with `cargo run --release --bin package` in the checkout"

FMU_NAMES = ("LuGreBallScrew", "FrictionController")
CTRL_PATH = ROOT / "dist" / "FrictionController.fmu"


def fmu_file(name):
    return ROOT / "dist" / f"{name}.fmu"


def committed_xml(name):
    return ROOT / "modelDescription" / f"{name}.xml"


class FMU(Archive):
    """One packaged FMU as the tests see it: a cosim.fmu.Archive (path, parsed description,
    extracted directory, `instantiate`) with its committed description and test specifics."""

    def __init__(self, name, path, md, unzipdir):
        super().__init__(md, unzipdir, path)
        self.name = name
        self.committed_xml = committed_xml(name)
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
                       "velocity_source": 2, "bandwidth_cap": 0, "input_timing": 1},
    },
}



def fmu_xml_bytes(fmu_path=FMU_PATH):
    with zipfile.ZipFile(fmu_path) as z:
        return z.read("modelDescription.xml")


# ---------------------------------------------------------------- instances (cosim.fmu)
def new_slave(unzipdir, md, name="plant", guid=None, logging_on=False, log=None):
    """cosim.fmu.instantiate on an extracted FMU: an instantiated FMU2Slave with its own
    `slave.log` (a cosim.fmu.Log, or `log`)."""
    return instantiate(Archive(md, unzipdir), name, guid=guid, logging=logging_on, log=log)


def initialized_slave(unzipdir, md, params=None, name="plant", start_time=0.0):
    """new_slave with `params` set before setupExperiment, then initialized."""
    slave = new_slave(unzipdir, md, name=name)
    slave.set_values(params or {})
    slave.initialize(start_time=start_time)
    return slave


def variables(md):
    return {v.name: v for v in md.modelVariables}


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


# ---------------------------------------------------------------- FMI 3.0 (dist/fmi3/)
def fmu3_path(name):
    return ROOT / "dist" / "fmi3" / f"{name}.fmu"


def committed_xml3(name):
    return ROOT / "modelDescription" / "fmi3" / f"{name}.xml"


def fmu3(name):
    """dist/fmi3/<name>.fmu as a cosim.fmu.Archive, extracted once per process."""
    return unpack(fmu3_path(name))


def closed_loop_fmi3(stop=40.0, step=DEFAULT_STEP, mode=2, controller_values=None):
    """cosim.closed_loop(scheme="gauss-seidel") over FMI 3.0: at t_k read the plant's outputs,
    set q, qdot on the controller, read its outputs, set u on the plant, step both.
    Returns the same keys ("time", "plant.q", ..., "ctrl.u", ...)."""
    plant = fmu3("LuGreBallScrew").instantiate("plant")
    ctrl = fmu3("FrictionController").instantiate("controller")
    try:
        plant.initialize(stop_time=stop)
        ctrl.initialize({"mode": mode, **(controller_values or {})}, stop_time=stop)
        n = int(np.floor(stop / step + 1e-9))
        vr_plant = [plant.vr(x) for x in OUTPUTS]
        vr_ctrl = [ctrl.vr(x) for x in CTRL_OUTPUTS]
        vr_ctrl_in, vr_u = [ctrl.vr("q"), ctrl.vr("qdot")], [plant.vr("u")]
        iq, iqd, iu = OUTPUTS.index("q"), OUTPUTS.index("qdot"), CTRL_OUTPUTS.index("u")
        traces = np.empty((n + 1, 1 + len(OUTPUTS) + len(CTRL_OUTPUTS)))
        for k in range(n + 1):
            t = k * step
            y = plant.getFloat64(vr_plant)
            ctrl.setFloat64(vr_ctrl_in, [y[iq], y[iqd]])
            c = ctrl.getFloat64(vr_ctrl)
            plant.setFloat64(vr_u, [c[iu]])
            traces[k] = [t, *y, *c]
            if k < n:
                ctrl.doStep(t, step)
                plant.doStep(t, step)
        result = {"time": traces[:, 0]}
        for i, name in enumerate(OUTPUTS):
            result[f"plant.{name}"] = traces[:, 1 + i]
        for i, name in enumerate(CTRL_OUTPUTS):
            result[f"ctrl.{name}"] = traces[:, 1 + len(OUTPUTS) + i]
        return result
    finally:
        plant.freeInstance()
        ctrl.freeInstance()
