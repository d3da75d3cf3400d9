"""The two figures of a sweep (matplotlib Agg): the distribution of RMS e per mode, and the
success rate (cosim.spec.success_mask) against the friction scale and the sample period."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .spec import ALL_MODES, success_mask  # noqa: E402

COLORS = {0: "tab:red", 1: "tab:blue", 2: "tab:green", 3: "tab:orange", 4: "tab:purple", 5: "tab:brown"}
DPI = 110


def friction_column(checked):
    """The column of the factor that scales plant.T_c (friction_scale in the default spec)."""
    for d in checked.dimensions:
        if "plant.T_c" in d.scales:
            return d.name
    return "plant.T_c" if any(d.name == "plant.T_c" for d in checked.dimensions) else None


def rms_by_mode(res, checked, modes, path: Path) -> Path:
    s = checked.success
    ok = res["status"] == "ok"
    e = res["rms_e"]
    fig, ax = plt.subplots(figsize=(9, 4.8))
    finite = e[ok & np.isfinite(e) & (e > 0)]
    if finite.size:
        bins = np.logspace(np.log10(finite.min()) - 0.05, np.log10(finite.max()) + 0.05, 50)
    else:
        bins = np.logspace(-8, -1, 50)
    good = success_mask(res, s)
    for m in modes:
        sel = (res["mode"] == m)
        x = e[sel & ok & (e > 0)]
        n = int(sel.sum())
        rate = 100 * np.sum(good & sel) / n if n else 0.0
        ax.hist(x, bins=bins, histtype="step", lw=1.6, color=COLORS[m],
                label=f"{ALL_MODES[m]}: {n} runs, {n - int(np.sum(sel & ok))} failed, success {rate:.0f} %")
    ax.axvline(s["rms_e_max"], color="k", ls="--", lw=1, label=f"success threshold {s['rms_e_max']:g} rad")
    ax.set_xscale("log")
    ax.set_xlabel("RMS e = RMS(q_d - q) over the run [rad] (log)")
    ax.set_ylabel("runs")
    ax.set_title("Distribution of RMS tracking error per mode over the sweep's draws", fontsize=11)
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8, loc="upper left")
    fig.subplots_adjust(left=0.09, right=0.98, top=0.92, bottom=0.12)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _rate_panel(ax, res, good, column, modes, label, scale=1.0, bins=8):
    if column is None or column not in res:
        ax.text(0.5, 0.5, f"{label}: not varied in this spec", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(label)
        return
    x = res[column].astype(float) * scale
    edges = np.linspace(np.nanmin(x), np.nanmax(x), bins + 1)
    if edges[0] == edges[-1]:
        edges = np.array([edges[0] - 0.5, edges[0] + 0.5])
    centres = 0.5 * (edges[1:] + edges[:-1])
    which = np.clip(np.digitize(x, edges[1:-1]), 0, len(centres) - 1)
    for m in modes:
        rate = []
        for b in range(len(centres)):
            sel = (res["mode"] == m) & (which == b)
            rate.append(100 * np.sum(good & sel) / sel.sum() if sel.sum() else np.nan)
        ax.plot(centres, rate, "o-", color=COLORS[m], label=ALL_MODES[m])
    ax.set_xlabel(label)
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(-3, 103)
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8, loc="best")


def success_rate(res, checked, modes, path: Path) -> Path:
    s = checked.success
    good = success_mask(res, s)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    fig.suptitle(f"Success rate (finished, RMS e < {s['rms_e_max']:g} rad, no chattering: at most "
                 f"{100 * s['chatter_fraction_max']:g} % of samples with |du| > {s['du_chatter']:g} N.m), "
                 "binned", fontsize=10)
    _rate_panel(a1, res, good, friction_column(checked), modes, "friction scale (plant T_c, T_s, sigmas / nominal)")
    _rate_panel(a2, res, good, "ctrl.sample_period", modes, "controller sample period [ms]", scale=1e3)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.88, bottom=0.13, wspace=0.08)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def write_sweep_figures(res, checked, modes, directory) -> list[Path]:
    d = Path(directory)
    return [rms_by_mode(res, checked, modes, d / "rms_e_by_mode.png"),
            success_rate(res, checked, modes, d / "success_rate.png")]
