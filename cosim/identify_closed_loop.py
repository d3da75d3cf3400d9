"""The closed-loop experiment on the FMU pair (`identify --simulate REF.csv --closed-loop`): the
controller FMU (reference = 0: the external q_ref, qdot_ref, qddot_ref inputs, mode 0 = SMC or
4 = PID) tracks the design of cosim.excitation.closed_loop_design on the plant FMU; the log
holds time, u (ctrl.u, what the plant received) and q (plant.q_meas, the encoder).

A Gauss-Seidel master at the design's sample period, as cosim.loop.exchange, with the
reference written at every communication point (cosim.loop.closed_loop has no reference
inputs). The plant's T_load input carries the offset torque and an optional white torque
noise held per sample: neither is in the log. ctrl.qdot is the plant's qdot (velocity_source 0)."""

from __future__ import annotations

import numpy as np

from .fmu import Slave
from .loop import CONTROLLER_FMU, PLANT_FMU


def read_reference(path) -> dict:
    with open(path) as f:
        header = [h.strip() for h in f.readline().strip().split(",")]
    need = ("time", "q_ref", "qdot_ref", "qddot_ref")
    missing = [c for c in need if c not in header]
    if missing:
        raise ValueError(f"{path}: a closed-loop design needs columns {','.join(need)}; missing {', '.join(missing)}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {c: data[:, header.index(c)] for c in need}


def run_closed_loop(design: dict, plant_values: dict | None = None, controller_values: dict | None = None,
                    mode: int = 0, encoder_counts: int = 40_000, noise: float = 0.0, seed: int = 0,
                    plant_fmu=PLANT_FMU, controller_fmu=CONTROLLER_FMU) -> dict:
    """{"time", "u", "q", "q_true"} of the design tracked on the FMU pair."""
    if mode not in (0, 4):
        raise ValueError(f"closed-loop identification uses controller mode 0 (SMC) or 4 (PID), not {mode}")
    t = np.asarray(design["time"], dtype=float)
    h = float(np.median(np.diff(t)))
    values = dict(plant_values or {})
    offset = float(values.pop("T_offset", 0.0))
    n = len(t)
    w = offset + noise * np.random.default_rng(seed).standard_normal(n)
    plant = Slave(plant_fmu, "plant", {"encoder_counts": encoder_counts, **values}, stop_time=float(t[-1]))
    ctrl = Slave(controller_fmu, "controller", {"mode": mode, "reference": 0, "sample_period": h,
                                                **(controller_values or {})}, stop_time=float(t[-1]))
    try:
        out = plant.reals(["q_meas", "qdot", "q"])
        pin = plant.reals(["u", "T_load"])
        cin = ctrl.reals(["q", "qdot", "q_ref", "qdot_ref", "qddot_ref"])
        cout = ctrl.reals(["u"])
        q = np.empty(n)
        q_true = np.empty(n)
        u = np.empty(n)
        qr, vr, ar = (np.asarray(design[k], dtype=float).tolist() for k in ("q_ref", "qdot_ref", "qddot_ref"))
        for k in range(n):
            y = out.read()
            cin.write((y[0], y[1], qr[k], vr[k], ar[k]))
            u[k] = cout.read()[0]
            q[k], q_true[k] = y[0], y[2]
            pin.write((u[k], w[k]))
            if k < n - 1:
                ctrl.fmi2DoStep(ctrl.component, t[k], h, 1)
                plant.fmi2DoStep(plant.component, t[k], h, 1)
    finally:
        plant.free()
        ctrl.free()
    return {"time": t, "u": u, "q": q, "q_true": q_true}
