"""PNG figures of the study, matplotlib Agg.

`write_figures(runs, directory)` takes {(mode, case): traces of cosim.closed_loop} and writes
the figures analogous to the paper's Figs. 6-15 (section 3.1), one PNG each; each title says
which of the paper's figures it mirrors. `masters_figure` compares the masters and
computation delays, `friction_step_figure` shows the friction step. The error plotted is
the true tracking error q_d - q (metrics.tracking_error).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .metrics import REFERENCE_PERIOD, last_period, tracking_error  # noqa: E402

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
CASE_TEXT = {1: "case 1 (nominal friction)", 2: "case 2 (plant friction doubled)"}
COLORS = {0: "tab:red", 1: "tab:blue", 2: "tab:green"}
DPI = 110


def _figure(nrows: int, title: str, sharex: bool = True):
    fig, axes = plt.subplots(nrows, 1, figsize=(9, 3.0 + 2.4 * nrows), sharex=sharex, squeeze=False)
    fig.suptitle(title, fontsize=11)
    return fig, axes[:, 0]


def _finish(fig, axes, path: Path, top: float = 0.5) -> Path:
    """Grid, legends (where none is placed yet), margins (`top` in inches), then the PNG."""
    for ax in axes:
        ax.grid(True, which="major", alpha=0.4)
        if ax.get_legend() is None and ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    # Fixed margins in inches rather than tight_layout, which costs a third of the drawing time.
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=0.95 / w, right=1 - 0.2 / w, top=1 - top / h, bottom=0.55 / h, hspace=0.55 / (h / len(axes)))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _abs_for_log(x):
    a = np.abs(np.asarray(x, dtype=float))
    return np.where(a > 0, a, np.nan)  # log axis: exact zeros (t = 0) are left out


def tracking(traces, mode, case, paper_fig, path):
    t = traces["time"]
    fig, (ax1, ax2) = _figure(2, f"Mirrors paper Fig. {paper_fig}: {MODES[mode]} tracking response, "
                                 f"{CASE_TEXT[case]}")
    ax1.plot(t, traces["ctrl.q_d"], "k--", lw=1.2, label="reference q_d")
    ax1.plot(t, traces["plant.q"], color=COLORS[mode], lw=1.0, label=f"position q ({MODES[mode]})")
    ax1.set_ylabel("position [rad]")
    ax2.plot(t, tracking_error(traces), color=COLORS[mode], lw=0.8, label="e = q_d - q")
    ax2.set_ylabel("tracking error e [rad]")
    return _finish(fig, (ax1, ax2), path)


def friction_state(traces, mode, case, paper_fig, path):
    t = traces["time"]
    z, z_hat = traces["plant.z"], traces["ctrl.z_hat"]
    fig, (ax1, ax2) = _figure(2, f"Mirrors paper Fig. {paper_fig}: {MODES[mode]} friction state z and "
                                 f"estimate z_hat, {CASE_TEXT[case]}")
    ax1.plot(t, z, "k-", lw=1.4, label="z (plant)")
    ax1.plot(t, z_hat, color=COLORS[mode], ls="--", lw=1.0, label="z_hat (observer)")
    ax1.set_ylabel("bristle deflection [rad]")
    ax2.plot(t, z - z_hat, color=COLORS[mode], lw=0.8, label="z - z_hat")
    ax2.set_ylabel("estimation error [rad]")
    return _finish(fig, (ax1, ax2), path)


def errors(runs_by_mode, case, paper_fig, path, modes, title, period):
    fig, (ax1, ax2) = _figure(2, f"Mirrors paper Fig. {paper_fig}: {title}, {CASE_TEXT[case]}")
    for mode in modes:
        r = runs_by_mode[mode]
        e = tracking_error(r)
        ax1.plot(r["time"], e, color=COLORS[mode], lw=0.8, label=f"e, {MODES[mode]}")
        ax2.plot(r["time"], _abs_for_log(e), color=COLORS[mode], lw=0.6, label=f"|e|, {MODES[mode]}")
    ax1.set_ylabel("tracking error e [rad]")
    ax2.set_yscale("log")
    ax2.set_ylabel("|e| [rad] (log)")
    _shade_last_period(ax2, runs_by_mode[modes[0]]["time"], period)
    return _finish(fig, (ax1, ax2), path)


def control_input(runs_by_mode, case, paper_fig, path):
    a, b = runs_by_mode[1], runs_by_mode[2]
    fig, (ax1, ax2) = _figure(2, f"Mirrors paper Fig. {paper_fig}: control input of SOB and SOB+RFNR, "
                                 f"{CASE_TEXT[case]}")
    ax1.plot(a["time"], a["ctrl.u"], color=COLORS[1], lw=1.4, label="u, SOB")
    ax1.plot(b["time"], b["ctrl.u"], color=COLORS[2], ls="--", lw=1.0, label="u, SOB+RFNR")
    ax1.set_ylabel("torque u [N.m]")
    ax2.plot(a["time"], a["ctrl.u"] - b["ctrl.u"], color="tab:purple", lw=0.8,
             label="u(SOB) - u(SOB+RFNR)")
    ax2.set_ylabel("difference [N.m]")
    return _finish(fig, (ax1, ax2), path)


def _shade_last_period(ax, t, period):
    late = last_period(t, period)
    if 0 < late.sum() < len(t):
        ax.axvspan(t[late][0], t[-1], color="0.85", alpha=0.5, lw=0, label="last period (metrics)")


def comparison(runs_by_mode, case, path, period):
    fig, (ax,) = _figure(1, f"|e| of all modes (log scale), {CASE_TEXT[case]} - not in the paper")
    for mode in sorted(runs_by_mode):
        r = runs_by_mode[mode]
        ax.plot(r["time"], _abs_for_log(tracking_error(r)), color=COLORS[mode], lw=0.6, label=MODES[mode])
    ax.set_yscale("log")
    ax.set_ylabel("|e| = |q_d - q| [rad] (log)")
    _shade_last_period(ax, next(iter(runs_by_mode.values()))["time"], period)
    return _finish(fig, (ax,), path)


def write_figures(runs: dict, directory, period: float = REFERENCE_PERIOD) -> list[Path]:
    """runs: {(mode, case): traces}. Writes the figures whose runs are present; returns the paths."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    by_case = {c: {m: tr for (m, cc), tr in runs.items() if cc == c} for c in (1, 2)}
    c1, c2 = by_case[1], by_case[2]
    out = []
    if 0 in c1:
        out.append(tracking(c1[0], 0, 1, 6, d / "fig06_case1_smc_tracking.png"))
    if 1 in c1:
        out.append(tracking(c1[1], 1, 1, 7, d / "fig07_case1_sob_tracking.png"))
        out.append(friction_state(c1[1], 1, 1, 8, d / "fig08_case1_sob_z.png"))
    if 2 in c1:
        out.append(tracking(c1[2], 2, 1, 9, d / "fig09_case1_sob_rfnr_tracking.png"))
        out.append(friction_state(c1[2], 2, 1, 10, d / "fig10_case1_sob_rfnr_z.png"))
        out.append(errors(c1, 1, 11, d / "fig11_case1_sob_rfnr_errors.png", [2],
                          "SOB+RFNR tracking error", period))
    if 1 in c2:
        out.append(friction_state(c2[1], 1, 2, 12, d / "fig12_case2_sob_z.png"))
    if 2 in c2:
        out.append(friction_state(c2[2], 2, 2, 13, d / "fig13_case2_sob_rfnr_z.png"))
    if 1 in c2 and 2 in c2:
        out.append(errors(c2, 2, 14, d / "fig14_case2_sob_vs_sob_rfnr_errors.png", [1, 2],
                          "tracking errors of SOB and SOB+RFNR", period))
        out.append(control_input(c2, 2, 15, d / "fig15_case2_control_input.png"))
    for case, group in by_case.items():
        if group:
            out.append(comparison(group, case, d / f"compare_case{case}_abs_error_log.png", period))
    return out


def _setting_text(master: str, delay: int) -> str:
    return f"{master}, computation_delay = {delay}"


def masters_figure(runs_by_setting: dict, case: int, path: Path, modes=(1, 2)) -> list[Path]:
    """runs_by_setting: {(master, delay): {(mode, case): traces}}. One panel per setting that
    has the case's runs of `modes`, |e| on a shared log axis; [] when none has them."""
    settings = [s for s, group in runs_by_setting.items() if all((m, case) in group for m in modes)]
    if not settings:
        return []
    fig, axes = plt.subplots(len(settings), 1, figsize=(9, 1.5 + 2.0 * len(settings)), sharex=True,
                             sharey=True, squeeze=False)
    axes = axes[:, 0]
    fig.suptitle(f"|e| of {' and '.join(MODES[m] for m in modes)} by master and computation delay "
                 f"(log scale), {CASE_TEXT[case]}", fontsize=11)
    for ax, setting in zip(axes, settings):
        for mode in modes:
            r = runs_by_setting[setting][(mode, case)]
            ax.plot(r["time"], _abs_for_log(tracking_error(r)), color=COLORS[mode], lw=0.6, label=MODES[mode])
        ax.set_yscale("log")
        ax.set_title(_setting_text(*setting), fontsize=9)
        ax.set_ylabel("|e| [rad]")
    return [_finish(fig, axes, path, top=0.75)]


def friction_step_figure(step_runs: dict, settled_runs: dict, t_step: float, path: Path,
                         zoom: tuple = (-1.0, 6.0)) -> Path:
    """step_runs, settled_runs: {mode: traces}. Top: |e| over the whole run with the step
    marked; bottom: the seconds around the step, with each mode's settled case-2 |e|
    (friction doubled from the start) dotted for comparison."""
    fig, (ax1, ax2) = _figure(2, f"Friction step: plant T_c, T_s, sigma0, sigma1, sigma2 doubled at "
                                 f"t = {t_step:g} s (tuned during the run), |e| (log scale)", sharex=False)
    for mode in sorted(step_runs):
        r = step_runs[mode]
        ax1.plot(r["time"], _abs_for_log(tracking_error(r)), color=COLORS[mode], lw=0.6, label=MODES[mode])
        near = (r["time"] >= t_step + zoom[0]) & (r["time"] <= t_step + zoom[1])
        ax2.plot(r["time"][near], _abs_for_log(tracking_error(r)[near]), color=COLORS[mode], lw=0.8,
                 label=f"{MODES[mode]}, step")
        s = settled_runs[mode]
        ax2.plot(s["time"][near], _abs_for_log(tracking_error(s)[near]), color=COLORS[mode], lw=0.8, ls=":",
                 label=f"{MODES[mode]}, case 2 from the start")
    for ax in (ax1, ax2):
        ax.axvline(t_step, color="k", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_ylabel("|e| = |q_d - q| [rad]")
    ax2.set_xlim(t_step + zoom[0], t_step + zoom[1])
    # Room below the curves for the six-entry legend.
    ax2.set_ylim(bottom=ax2.get_ylim()[0] * 1e-2)
    ax2.legend(loc="lower center", ncol=3, fontsize=7)
    return _finish(fig, (ax1, ax2), path)
