"""Logs for the identification: reading, checking, and what is estimated from q alone
(the encoder's count, smoothed position, velocity and acceleration)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MIN_PERIOD, MAX_PERIOD = 0.5e-3, 10e-3


@dataclass
class Log:
    time: np.ndarray
    u: np.ndarray
    q: np.ndarray
    qdot: np.ndarray | None = None

    @property
    def h(self) -> float:
        return float(np.median(np.diff(self.time)))

    def as_dict(self) -> dict:
        out = {"time": self.time, "u": self.u, "q": self.q}
        if self.qdot is not None:
            out["qdot"] = self.qdot
        return out

    def slice(self, a: int, b: int) -> "Log":
        return Log(self.time[a:b], self.u[a:b], self.q[a:b], None if self.qdot is None else self.qdot[a:b])


def as_log(log) -> Log:
    if isinstance(log, Log):
        return log
    qdot = log.get("qdot")
    return check(Log(np.asarray(log["time"], dtype=float), np.asarray(log["u"], dtype=float),
                     np.asarray(log["q"], dtype=float), None if qdot is None else np.asarray(qdot, dtype=float)))


def check(log: Log, name: str = "log") -> Log:
    """A constant sample period within 0.5-10 ms (1 % jitter allowed), finite values, >= 50 samples."""
    t = log.time
    if len(t) < 50:
        raise ValueError(f"{name}: at least 50 samples needed, got {len(t)}")
    for c in ("time", "u", "q", "qdot"):
        x = getattr(log, c)
        if x is not None and not np.all(np.isfinite(x)):
            raise ValueError(f"{name}: column {c} has non-finite values")
    d = np.diff(t)
    if not np.all(d > 0):
        raise ValueError(f"{name}: time must increase")
    h = float(np.median(d))
    if not MIN_PERIOD * 0.999 <= h <= MAX_PERIOD * 1.001:
        raise ValueError(f"{name}: sample period {h * 1e3:.4g} ms is outside 0.5-10 ms")
    if np.max(np.abs(d - h)) > 0.01 * h:
        raise ValueError(f"{name}: the sample period is not constant (steps from {d.min() * 1e3:.4g} "
                         f"to {d.max() * 1e3:.4g} ms); resample the log first")
    return log


def read_log(path) -> Log:
    """A CSV with a header naming time,u,q (and optionally qdot), any column order."""
    path = Path(path)
    with open(path) as f:
        header = [h.strip() for h in f.readline().strip().split(",")]
    missing = [c for c in ("time", "u", "q") if c not in header]
    if missing:
        raise ValueError(f"{path}: the log needs columns time,u,q; missing {', '.join(missing)}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    col = {c: data[:, header.index(c)] for c in ("time", "u", "q", "qdot") if c in header}
    return check(Log(col["time"], col["u"], col["q"], col.get("qdot")), str(path))


def write_log(path, log) -> Path:
    log = log if isinstance(log, Log) else Log(np.asarray(log["time"]), np.asarray(log["u"]), np.asarray(log["q"]))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write("time,u,q\n")
        f.write("\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in
                          zip(log.time.tolist(), log.u.tolist(), log.q.tolist())))
        f.write("\n")
    return path


def encoder_resolution(q) -> float:
    """The encoder's count estimated from the log: the smallest nonzero step of q between
    samples when (almost) every step is a whole number of it, else 0 (an ideal sensor)."""
    d = np.abs(np.diff(np.asarray(q, dtype=float)))
    d = d[d > 1e-15 * max(1.0, float(np.max(np.abs(q))))]
    if d.size < 10:
        return 0.0
    smallest = float(np.min(d))
    counts = d / smallest
    if np.mean(np.abs(counts - np.round(counts)) < 1e-6 * np.maximum(counts, 1.0)) > 0.99:
        return smallest
    return 0.0


def smooth_span(h: float) -> int:
    """Savitzky-Golay window (odd, samples): 40 ms, at least 7 samples."""
    n = max(7, int(round(0.04 / h)))
    return n | 1


def derivatives(log: Log) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qdot, qddot) smoothed by a quadratic Savitzky-Golay filter over 40 ms: the encoder's
    quantisation averages out, no count is differenced. A logged qdot replaces the velocity."""
    from scipy.signal import savgol_filter
    h, n = log.h, smooth_span(log.h)
    q = savgol_filter(log.q, n, 2, mode="interp")
    v = savgol_filter(log.q, n, 2, deriv=1, delta=h, mode="interp") if log.qdot is None else log.qdot
    a = savgol_filter(log.q, n + 2 * (n // 2) | 1, 2, deriv=2, delta=h, mode="interp")
    return q, v, a
