"""The classic baseline of drive identification: Coulomb + viscous + offset with the inertia,
fitted by linear least squares on the sliding samples,

    u = J*qddot + F_v*qdot + F_c*sign(qdot) - T_offset        (u + T_offset drives the axis),

qdot and qddot from the Savitzky-Golay smoothed q (cosim.identify_log.derivatives). Samples
slower than `moving_speed` are left out (sign(qdot) is meaningless there). It also starts the
LuGre fit: T_c ~ F_c, sigma2 ~ F_v, J, T_offset."""

from __future__ import annotations

import numpy as np

from .identify_log import Log, derivatives, encoder_resolution, smooth_span


def moving_speed(log: Log, v: np.ndarray) -> float:
    """The speed below which a sample counts as 'not sliding': 5 counts over the smoothing span,
    at least 2 % of the 95th percentile of |qdot|."""
    res = encoder_resolution(log.q)
    return max(5 * res / (smooth_span(log.h) * log.h), 0.02 * float(np.percentile(np.abs(v), 95)), 1e-12)


def fit_baseline(log: Log, J: float | None = None) -> dict:
    """{"J", "F_v", "F_c", "T_offset"} by linear least squares (J as given when not None)."""
    _, v, a = derivatives(log)
    sel = np.abs(v) > moving_speed(log, v)
    if sel.sum() < 20:
        raise ValueError("the axis hardly moves in the log: fewer than 20 samples faster than "
                         "5 encoder counts per 40 ms; nothing to identify")
    u, v, a = log.u[sel], v[sel], a[sel]
    cols = [v, np.sign(v), -np.ones_like(v)]
    rhs = u.copy()
    if J is None:
        cols.insert(0, a)
    else:
        rhs = rhs - J * a
    A = np.column_stack(cols)
    x, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    if J is None:
        J, x = float(x[0]), x[1:]
    out = {"J": float(J), "F_v": float(x[0]), "F_c": float(x[1]), "T_offset": float(x[2])}
    return out
