"""Logs for the identification tests from an independent simulator: the LuGre equations of
lugre_reference.Plant integrated by scipy's LSODA (odeint, rtol 1e-9) per sample interval,
NOT the plant FMU and NOT cosim.lugre_sim (the model the fit simulates).

A log is what a user records: time, u (the commanded torque), q (the encoder: floor of q to
2*pi/counts, or to `resolution`). The plant sees u + T_offset + a white torque noise held per
sample, neither of which is in the log. Closed loop: a PD position controller with
acceleration feedforward (nominal inertia), velocity from a first-order filtered difference
of the encoder, tracking cosim.excitation.closed_loop_design; optional cogging torque
amplitude*sin(periods*q) (a model error the LuGre fit cannot explain)."""

import math

import numpy as np
from scipy.integrate import odeint

from lugre_reference import Plant

from cosim import excitation as X

# Three sets spanning friction 0.5-3x the paper's (T_c 0.088, T_s 0.11, sigma2 0.05) and
# sigma0 60-300.
SETS = {
    "light": dict(T_c=0.044, T_s=0.06, qdot_s=0.08, stribeck_exponent=2.0, sigma2=0.025, sigma0=60.0, sigma1=2.5,
                  J=0.246, T_offset=0.01),
    "paper2x": dict(T_c=0.176, T_s=0.23, qdot_s=0.04, stribeck_exponent=1.5, sigma2=0.1, sigma0=150.0, sigma1=6.0,
                    J=0.3, T_offset=-0.02),
    "heavy": dict(T_c=0.264, T_s=0.36, qdot_s=0.02, stribeck_exponent=1.0, sigma2=0.15, sigma0=300.0, sigma1=12.0,
                  J=0.2, T_offset=0.05),
}
FRICTION = ("T_c", "T_s", "qdot_s", "stribeck_exponent", "sigma2", "sigma0", "sigma1")


def closed_loop_log(params: dict, sample_period: float = 0.004, counts: int = 40_000, noise: float = 0.002,
                    seed: int = 0, cogging: tuple | None = None, resolution: float | None = None,
                    bandwidth: float = 40.0, design: dict | None = None, stop: float | None = None) -> dict:
    """{"time", "u", "q", "q_true"} of the closed-loop design on the independent plant."""
    h = sample_period
    d = design if design is not None else X.closed_loop_design(h)
    n = len(d["time"]) if stop is None else min(len(d["time"]), int(round(stop / h)) + 1)
    plant = Plant(**{k: params[k] for k in ("J", *FRICTION)})
    res = resolution if resolution is not None else 2 * math.pi / counts
    rng = np.random.default_rng(seed)
    w = noise * rng.standard_normal(n)
    J = params["J"]
    kp, kd = J * bandwidth ** 2, 2 * 0.9 * J * bandwidth
    tau = 0.004
    amp, periods = cogging if cogging else (0.0, 1.0)

    def rhs(y, t, u):
        f = plant.rhs(y, u)
        if amp:
            f[1] -= amp * math.sin(periods * y[0]) / J
        return f

    x = np.zeros(3)
    q_meas = np.empty(n)
    q_true = np.empty(n)
    states = np.empty((n, 3))
    u_log = np.empty(n)
    v_f, q_prev = 0.0, 0.0
    for k in range(n):
        q_true[k] = x[0]
        states[k] = x
        q_meas[k] = math.floor(x[0] / res) * res
        if k > 0:
            a = h / (tau + h)
            v_f += a * ((q_meas[k] - q_prev) / h - v_f)
        q_prev = q_meas[k]
        e = d["q_ref"][k] - q_meas[k]
        edot = d["qdot_ref"][k] - v_f
        u_log[k] = J * d["qddot_ref"][k] + kp * e + kd * edot
        if k == n - 1:
            break
        utot = u_log[k] + params.get("T_offset", 0.0) + w[k]
        sol = odeint(rhs, x, [0.0, h], args=(utot,), rtol=1e-9, atol=1e-13, mxstep=100000)
        x = sol[-1]
    return {"time": d["time"][:n].copy(), "u": u_log, "q": q_meas, "q_true": q_true, "states": states,
            "noise": w}
