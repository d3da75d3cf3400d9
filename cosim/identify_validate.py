"""Held-out validation (issue 19, item 4): the simulation error of the identified LuGre model
and of the classic baseline on data the fit did not use, restarted from the measured state on
windows of 0.1, 0.5 and 1 s and as one free run.

"The measured state" at a window's start: q and qdot from the Savitzky-Golay smoothed encoder
(cosim.identify_log.derivatives), and for LuGre z from the quasi-static torque balance (the
bristle state is not measured; cosim.identify_fit.z_estimate). Nothing is fitted on the
validation data. The figures are RMS errors of q over every sample of every window, in units
of q."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import lugre_sim
from .identify_fit import Windows, z_estimate
from .identify_log import Log

LENGTHS = (0.1, 0.5, 1.0)


def _lugre(params, w: Windows):
    return lugre_sim.simulate(params, w.U, w.h, w.q0, w.v0, z_estimate(params, w))[0]


def _baseline(bp, w: Windows):
    return lugre_sim.simulate_cv(bp, w.U, w.h, w.q0, w.v0)


def simulation_errors(log: Log, params: dict, baseline: dict) -> tuple[dict, dict]:
    """({"windows": {"0.1": rms, "0.5": rms, "1.0": rms}, "free_run": rms, "baseline": {same keys},
    "baseline_params": {...}}, traces for the figure)."""
    out = {"windows": {}, "free_run": None, "baseline": {"windows": {}, "free_run": None},
           "baseline_params": {k: float(baseline[k]) for k in ("J", "F_v", "F_c", "T_offset")}}
    traces = {}
    duration = log.time[-1] - log.time[0]
    for length in LENGTHS + (None,):
        if length is not None and length > duration:
            continue
        w = Windows(log, duration if length is None else length)
        ql, qb = _lugre(params, w), _baseline(baseline, w)
        el = float(np.sqrt(np.mean((ql - w.Q) ** 2)))
        eb = float(np.sqrt(np.mean((qb - w.Q) ** 2)))
        if length is None:
            out["free_run"], out["baseline"]["free_run"] = el, eb
        else:
            key = f"{length:.1f}"
            out["windows"][key], out["baseline"]["windows"][key] = el, eb
        traces[length] = (log.time[w.idx], w.Q, ql, qb)
    return out, traces


def figure(log: Log, validation: dict, traces: dict, path, unit: str = "rad", title: str = "") -> Path:
    """Measured q against both models, restarted every 1 s (top) and as one free run (middle),
    and the errors of the 1 s windows (bottom)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    fig.suptitle(title or "Held-out validation: measured q against LuGre and Coulomb + viscous", fontsize=11)
    for ax, length, label in ((axes[0], 1.0, "restarted every 1 s"), (axes[1], None, "free run")):
        if length not in traces:
            continue
        t, q, ql, qb = traces[length]
        ax.plot(t.T.ravel(), q.T.ravel(), "k", lw=1.5, label="measured")
        ax.plot(t.T.ravel(), ql.T.ravel(), "tab:orange", lw=0.9, ls="--", label="LuGre (identified)")
        ax.plot(t.T.ravel(), qb.T.ravel(), "tab:blue", lw=0.9, ls=":", label="Coulomb + viscous + offset")
        ax.set_ylabel(f"q [{unit}], {label}")
        ax.legend(loc="best", fontsize=8)
    if 1.0 in traces:
        t, q, ql, qb = traces[1.0]
        axes[2].plot(t.T.ravel(), (ql - q).T.ravel(), "tab:orange", lw=0.7, label="LuGre")
        axes[2].plot(t.T.ravel(), (qb - q).T.ravel(), "tab:blue", lw=0.7, label="baseline")
        axes[2].set_ylabel(f"simulated - measured [{unit}]\n(1 s windows)")
        axes[2].legend(loc="best", fontsize=8)
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.4)
    v, b = validation, validation["baseline"]
    text = "RMS error, LuGre / baseline: " + ", ".join(
        f"{k} s {v['windows'][k]:.3g} / {b['windows'][k]:.3g}" for k in v["windows"])
    text += f", free run {v['free_run']:.3g} / {b['free_run']:.3g} {unit}"
    fig.text(0.01, 0.005, text, fontsize=7)
    fig.subplots_adjust(left=0.11, right=0.98, top=0.94, bottom=0.08, hspace=0.2)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
