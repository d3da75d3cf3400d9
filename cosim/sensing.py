"""Sensing beyond the paper: the loop closed on the encoder reading plant.q_meas (q floored to
whole counts of res = 2*pi/encoder_counts) instead of plant.q, with the controller's velocity
from a backward difference of it (velocity_source = 1) or from its model-based observer
(velocity_source = 2); the qdot input is then ignored. e = q_d - q is the plant's true error.

The quantisation floor: a loop with integral action drives the *measured* error
q_d - q_meas to zero mean, and q - q_meas is the position within the count, in [0, res) and
about uniform along the trajectory; so a controller that takes the reading as the position
keeps a mean error of -res/2 and RMS(q_d - q) >= res/2 even if otherwise perfect
(tests/sensing.rs). The controller here is told the encoder (its q_encoder_counts = the
plant's encoder_counts): it takes the middle of the count (src/control/encoder.rs), which removes that mean;
the floor res/2 = pi/counts stays the column the ratios are taken to (issue 18's unit).

Also the paper's RFNN where it does learn: case 2 without U_hat (eta = 0), its inputs
normalised to the errors reached and premise learning rates of 1e4/s (tests/rfnn_learning.rs),
against the same run with the premises (centres, widths, recurrent weights) frozen.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from . import scenarios as S
from .metrics import REFERENCE_PERIOD, rms, tracking_error, window
from .fmu import DEFAULT_STEP

ALL_MODES = S.ALL_MODES
ENCODERS = (0, 40_000, 10_000, 4_000)
SOURCES = (1, 2)
SOURCE_TEXT = {0: "qdot input", 1: "difference", 2: "observer"}
# (case, mode, encoder_counts, velocity_source) of the rows the default study shows.
STUDY_ROWS = [(1, 1, 40_000, 1), (1, 1, 40_000, 2), (1, 2, 40_000, 1), (1, 2, 40_000, 2),
              (2, 2, 40_000, 1), (2, 2, 40_000, 2)]
# The RFNN learning setting of tests/rfnn_learning.rs (case 2).
RFNN_LEARNING = {"eta": 0.0, "rfnn_e_scale": 3e-4, "rfnn_edot_scale": 3e-3, "rfnn_lr_w": 1e2,
                 "rfnn_lr_m": 1e4, "rfnn_lr_sigma": 1e4, "rfnn_lr_r": 1e4}
PREMISES_FROZEN = {"rfnn_lr_m": 0.0, "rfnn_lr_sigma": 0.0, "rfnn_lr_r": 0.0}


def quantisation_floor(counts: int) -> float:
    """res/2 = pi/counts (rad): the least RMS(q_d - q) of a loop that takes q_meas as the position
    (0 for an ideal sensor); told the encoder, the controller goes below it."""
    return math.pi / counts if counts else 0.0


def run_sensing(case: int, mode: int, counts: int, source: int, stop: float = 40.0, step: float = DEFAULT_STEP,
                controller_values: dict | None = None) -> S.Run:
    """One loop on plant.q_meas with encoder_counts and velocity_source."""
    return S.run_scenario(mode, case, stop=stop, step=step, plant_values={"encoder_counts": counts},
                          controller_values={"velocity_source": source, "q_encoder_counts": counts,
                                             **(controller_values or {})},
                          position_output="q_meas")


def sensing_row(case, mode, counts, source, run: S.Run) -> dict:
    m = run.metrics
    floor = quantisation_floor(counts)
    return {"case": case, "mode": mode, "counts": counts, "source": source, "rms_e": m["rms_e"],
            "rms_e_last": m["rms_e_last"], "peak_du_after_1s": m["peak_du_after_1s"], "floor": floor,
            "ratio": m["rms_e"] / floor if floor else float("nan"), "wall": run.wall}


def sensing_markdown(rows: list[dict], stop: float) -> str:
    intro = (f"Sensing: the loop closed on plant.q_meas (encoder_counts per revolution; 0 = ideal), 0-{stop:g} s, "
             f"Gauss-Seidel, computation_delay 0; velocity from the difference of q_meas (velocity_source 1) or "
             f"the observer (2); the controller is told the encoder (q_encoder_counts) and takes the middle of the count. "
             f"e = q_d - q of the plant. floor = res/2 = pi/counts, the least RMS e of a loop that takes the reading "
             f"as the position; ratio = RMS e / floor. max abs(du) after 1 s: above about 0.05 N.m the torque "
             f"carries the quantisation noise, near 6 N.m it chatters.")
    rows_text = [[str(r["case"]), ALL_MODES[r["mode"]], str(r["counts"]), SOURCE_TEXT[r["source"]],
                  f"{r['rms_e']:.3e}", f"{r['rms_e_last']:.3e}", f"{r['floor']:.3e}",
                  "" if math.isnan(r["ratio"]) else f"{r['ratio']:.2f}", f"{r['peak_du_after_1s']:.2e}"]
                 for r in rows]
    table = S.markdown_table(["case", "mode", "counts", "velocity", "RMS e [rad]", "RMS e, last period [rad]",
                              "floor [rad]", "ratio", "max abs(du) after 1 s [N.m]"], rows_text, text_columns=4)
    return intro + "\n\n" + table


def write_sensing_csv(path, rows: list[dict]) -> Path:
    path = Path(path)
    keys = ["case", "mode", "counts", "source", "rms_e", "rms_e_last", "floor", "ratio", "peak_du_after_1s", "wall"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "mode", "encoder_counts", "velocity_source", "rms_e_rad", "rms_e_last_period_rad",
                    "floor_rad", "rms_e_over_floor", "max_abs_du_after_1s_Nm", "wall_time_s"])
        for r in rows:
            w.writerow([r[k] if isinstance(r[k], int) else repr(float(r[k])) for k in keys])
    return path


def rfnn_learning_runs(stop: float = 40.0, step: float = DEFAULT_STEP) -> dict:
    """Case 2, SOB+RFNR in the learning setting, and with its premises frozen."""
    return {"learning": S.run_scenario(2, 2, stop=stop, step=step, controller_values=RFNN_LEARNING),
            "premises frozen": S.run_scenario(2, 2, stop=stop, step=step,
                                              controller_values={**RFNN_LEARNING, **PREMISES_FROZEN})}


def rfnn_learning_markdown(runs: dict, stop: float, period: float = REFERENCE_PERIOD) -> str:
    def per_period(run):
        t, e = run.traces["time"], tracking_error(run.traces)
        n = max(1, int(round(stop / period)))
        return [rms(e[window(t, k * period, min((k + 1) * period, stop))]) for k in range(n)]

    intro = ("The paper's RFNN where it learns: case 2, SOB+RFNR with eta = 0 (no U_hat), rfnn_e_scale = 3e-4 rad and "
             "rfnn_edot_scale = 3e-3 rad/s (the errors SOB leaves), rfnn_lr_m = rfnn_lr_sigma = rfnn_lr_r = 1e4, "
             "rfnn_lr_w = 1e2; against the same with the premises frozen (rfnn_lr_m = rfnn_lr_sigma = rfnn_lr_r = 0). "
             "RMS e per period of the reference.")
    cells = [[name] + [f"{x:.3e}" for x in per_period(run)] + [f"{run.metrics['peak_du_after_1s']:.2e}"]
             for name, run in runs.items()]
    n = len(cells[0]) - 2
    headers = ["RFNN"] + [f"RMS e, period {k + 1} [rad]" for k in range(n)] + ["max abs(du) after 1 s [N.m]"]
    return intro + "\n\n" + S.markdown_table(headers, cells, text_columns=1)


def sensing_figure(runs: dict, counts: int, path: Path, ideal=None, sob=None) -> Path:
    """|e| on a log axis for SOB+RFNR in case 1: each velocity source at `counts` (`runs`:
    {velocity_source: Run}), SOB with the observer (`sob`), the ideal loop, the floor res/2."""
    from . import figures as F
    plt = F.plt
    fig, (ax,) = F._figure(1, f"Sensing: SOB+RFNR (and SOB), case 1, {counts} counts: the loop on q_meas")
    colors = {1: "tab:orange", 2: "tab:green"}
    for source, run in runs.items():
        ax.semilogy(run.traces["time"], F._abs_for_log(tracking_error(run.traces)), color=colors[source], lw=0.6,
                    label=f"SOB+RFNR, {SOURCE_TEXT[source]} (RMS {run.metrics['rms_e']:.2e} rad)")
    if sob is not None:
        ax.semilogy(sob.traces["time"], F._abs_for_log(tracking_error(sob.traces)), color="tab:blue", lw=0.6,
                    label=f"SOB, observer (RMS {sob.metrics['rms_e']:.2e} rad)")
    if ideal is not None:
        ax.semilogy(ideal.traces["time"], F._abs_for_log(tracking_error(ideal.traces)), color="0.5", lw=0.6,
                    label=f"SOB+RFNR, ideal sensor, qdot input (RMS {ideal.metrics['rms_e']:.2e} rad)")
    ax.axhline(quantisation_floor(counts), color="k", ls="--", lw=1.0, label="floor res/2")
    ax.set_ylabel("abs(q_d - q) [rad]")
    del plt
    return F._finish(fig, [ax], path)


def sensing(stop: float = 40.0, step: float = DEFAULT_STEP, out="results", modes=tuple(ALL_MODES), encoders=ENCODERS,
            sources=SOURCES, cases=S.CASES, figures: bool = True, progress=None) -> dict:
    """The whole table (python -m cosim sensing): writes sensing.md, sensing.csv and
    figures/sensing_case1_abs_error_log.png into `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows, kept, sob = [], {}, None
    combos = [(c, m, n, s) for c in cases for m in modes for n in encoders for s in sources]
    for i, (c, m, n, s) in enumerate(combos, 1):
        run = run_sensing(c, m, n, s, stop=stop, step=step)
        rows.append(sensing_row(c, m, n, s, run))
        if (c, m, n) == (1, 2, 40_000):
            kept[s] = run
        if (c, m, n, s) == (1, 1, 40_000, 2):
            sob = run
        if progress is not None:
            print(f"sensing {i}/{len(combos)}: case {c} {ALL_MODES[m]:<8} {n:>5} counts {SOURCE_TEXT[s]:<10} "
                  f"RMS e {rows[-1]['rms_e']:.3e} ... {run.wall:.2f} s", file=progress, flush=True)
    markdown = sensing_markdown(rows, stop)
    (out / "sensing.md").write_text(markdown)
    files = [out / "sensing.md", write_sensing_csv(out / "sensing.csv", rows)]
    if figures and kept:
        (out / "figures").mkdir(exist_ok=True)
        ideal = S.run_scenario(2, 1, stop=stop, step=step)
        files.append(sensing_figure(kept, 40_000, out / "figures" / "sensing_case1_abs_error_log.png", ideal, sob))
    return {"rows": rows, "markdown": markdown, "files": files, "wall": time.perf_counter() - t0}
