"""The paper's simulation study (section 3.1): three controllers x two friction cases.

`run_scenario` runs one closed loop and times it; `study` runs all six, writes the traces,
the summary table (markdown and CSV) and the figures analogous to the paper's Figs. 6-15.
`resolve_settings` turns command-line `NAME=VALUE` assignments into start values of the
plant and the controller, validated against the FMUs' model descriptions.
"""

from __future__ import annotations

import csv
import difflib
import sys
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from .loop import CONTROLLER_FMU, PLANT_FMU, closed_loop
from .metrics import REFERENCE_PERIOD, run_metrics

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
CASES = (1, 2)
# Inputs that the closed loop drives at every communication point: a start value is useless.
LOOP_DRIVEN = {"plant": {"u"}, "ctrl": {"q", "qdot"}}
# Chosen by --mode / --case rather than by an assignment.
RESERVED = {"ctrl": {"mode": "--mode"}}


class SettingError(ValueError):
    """A NAME=VALUE assignment that does not name a settable variable or has a bad value."""


def parse_mode(text) -> int:
    """0, 1, 2 or a name: SMC, SOB, SOB+RFNR (case-insensitive; RFNR and SOB-RFNR too)."""
    key = str(text).strip().upper().replace(" ", "")
    if key in ("0", "1", "2"):
        return int(key)
    aliases = {"SMC": 0, "SOB": 1, "SOB+RFNR": 2, "SOB-RFNR": 2, "SOB_RFNR": 2, "SOBRFNR": 2, "RFNR": 2}
    if key in aliases:
        return aliases[key]
    raise ValueError(f"unknown mode {text!r}: use 0, 1, 2 or SMC, SOB, SOB+RFNR")


def mode_slug(mode: int) -> str:
    """File-name form of a mode: smc, sob, sob_rfnr."""
    return MODES[mode].lower().replace("+", "_")


@lru_cache(maxsize=None)
def _variables(fmu_path: str) -> dict:
    return {v.name: v for v in read_model_description(fmu_path).modelVariables}


def _settable(variables: dict, prefix: str) -> dict:
    return {name: v for name, v in variables.items()
            if v.causality in ("parameter", "input") and v.variability != "constant"
            and name not in LOOP_DRIVEN[prefix]}


def _parse_value(qualified: str, var, text: str):
    if var.type == "Integer":
        try:
            value = float(text)
        except ValueError:
            raise SettingError(f"{qualified} is an Integer: {text!r} is not a number") from None
        if not value.is_integer():
            raise SettingError(f"{qualified} is an Integer: {text!r} is not a whole number")
        return int(value)
    if var.type == "Boolean":
        low = text.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise SettingError(f"{qualified} is a Boolean: use true/false or 1/0, not {text!r}")
    try:
        value = float(text)
    except ValueError:
        raise SettingError(f"{qualified} is a Real: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise SettingError(f"{qualified} must be finite, not {text!r}")
    return value


def resolve_settings(assignments, plant_fmu=PLANT_FMU, controller_fmu=CONTROLLER_FMU):
    """Splits `["plant.T_c=0.176", "beta=40", ...]` into (plant_values, controller_values).

    A name is `plant.NAME`, `ctrl.NAME` (or `controller.NAME`), or a plain NAME that only
    one of the two FMUs has. Only parameters and the inputs the loop does not drive can be
    set. Raises SettingError with a message that names close matches.
    """
    fmus = {"plant": _variables(str(plant_fmu)), "ctrl": _variables(str(controller_fmu))}
    settable = {p: _settable(v, p) for p, v in fmus.items()}
    qualified_names = [f"{p}.{n}" for p in settable for n in settable[p]]
    values = {"plant": {}, "ctrl": {}}
    for item in assignments or ():
        if "=" not in item:
            raise SettingError(f"--set {item!r}: expected NAME=VALUE")
        name, text = (s.strip() for s in item.split("=", 1))
        prefix, _, bare = name.rpartition(".")
        if prefix == "controller":
            prefix = "ctrl"
        if prefix and prefix not in fmus:
            raise SettingError(f"--set {item!r}: prefix {prefix!r} is neither 'plant.' nor 'ctrl.'")
        if not prefix:
            owners = [p for p in fmus if bare in fmus[p]]
            if len(owners) > 1:
                raise SettingError(
                    f"--set {item!r}: {bare!r} exists in both FMUs; write plant.{bare}=... "
                    f"(LuGreBallScrew) or ctrl.{bare}=... (FrictionController)")
            prefix = owners[0] if owners else ""
        if not prefix or bare not in fmus[prefix]:
            close = difflib.get_close_matches(name, qualified_names + [q.split(".", 1)[1] for q in qualified_names],
                                              n=5, cutoff=0.6)
            hint = f"; close matches: {', '.join(dict.fromkeys(close))}" if close else ""
            where = {"plant": "LuGreBallScrew", "ctrl": "FrictionController"}.get(prefix, "either FMU")
            raise SettingError(f"--set {item!r}: no variable {bare!r} in {where}{hint}")
        qualified = f"{prefix}.{bare}"
        if bare in RESERVED.get(prefix, {}):
            raise SettingError(f"--set {item!r}: use {RESERVED[prefix][bare]} to choose {qualified}")
        if bare in LOOP_DRIVEN[prefix]:
            raise SettingError(f"--set {item!r}: {qualified} is driven by the closed loop at every step")
        var = fmus[prefix][bare]
        if bare not in settable[prefix]:
            raise SettingError(f"--set {item!r}: {qualified} is an {var.causality}, not a parameter or input")
        values[prefix][bare] = _parse_value(qualified, var, text)
    return values["plant"], values["ctrl"]


@dataclass
class Run:
    mode: int
    case: int
    traces: dict
    wall: float
    metrics: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return MODES[self.mode]


def run_scenario(mode: int, case: int, stop: float = 40.0, step: float = 0.004,
                 plant_values: dict | None = None, controller_values: dict | None = None,
                 period: float = REFERENCE_PERIOD, **loop_kwargs) -> Run:
    """One closed loop of `cosim.closed_loop`, timed, with its metrics."""
    t0 = time.perf_counter()
    traces = closed_loop(stop=stop, step=step, mode=mode, case=case, plant_values=plant_values,
                         controller_values=controller_values, **loop_kwargs)
    wall = time.perf_counter() - t0
    return Run(mode, case, traces, wall, run_metrics(traces, period))


def trace_columns(traces: dict) -> list[str]:
    """time, then plant.*, then ctrl.* in the loop's order."""
    return ["time"] + [k for k in traces if k.startswith("plant.")] + [k for k in traces if k.startswith("ctrl.")]


def write_traces_csv(path, traces: dict) -> Path:
    """All traces as CSV with a header line; every value in the shortest form that reads
    back to the same double (Python's repr)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = trace_columns(traces)
    data = np.column_stack([np.asarray(traces[c], dtype=float) for c in columns])
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        f.write("\n".join(",".join(map(repr, row)) for row in data.tolist()))
        f.write("\n")
    return path


def read_traces_csv(path) -> dict:
    """The inverse of write_traces_csv: {column: array}."""
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


# (key, markdown header, CSV header, format)
SUMMARY_COLUMNS = [
    ("rms_e", "RMS e [rad]", "rms_e_rad", "{:.3e}"),
    ("peak_e", "peak abs(e) [rad]", "peak_abs_e_rad", "{:.3e}"),
    ("rms_e_last", "RMS e, last period [rad]", "rms_e_last_period_rad", "{:.3e}"),
    ("peak_e_last", "peak abs(e), last period [rad]", "peak_abs_e_last_period_rad", "{:.3e}"),
    ("rms_z_err", "RMS z - z_hat [rad]", "rms_z_minus_z_hat_rad", "{:.3e}"),
    ("rms_u", "RMS u [N.m]", "rms_u_Nm", "{:.4f}"),
    ("peak_u", "peak abs(u) [N.m]", "peak_abs_u_Nm", "{:.4f}"),
    ("peak_du", "peak abs(du) per sample [N.m]", "peak_abs_du_Nm", "{:.3e}"),
    ("wall", "wall time [s]", "wall_time_s", "{:.2f}"),
]


def _row(run: Run) -> dict:
    return {**run.metrics, "wall": run.wall}


def summary_markdown(runs: list[Run], stop: float, step: float, period: float = REFERENCE_PERIOD) -> str:
    last = f"{max(0.0, stop - period):g}-{stop:g} s" if stop > period else f"0-{stop:g} s"
    lines = [
        f"Closed loop of LuGreBallScrew.fmu and FrictionController.fmu (fmpy, Gauss-Seidel), "
        f"0-{stop:g} s, communication step {step * 1e3:g} ms. Case 1: nominal plant; case 2: plant "
        f"T_c, T_s, sigma0, sigma1, sigma2 doubled, controller nominal. Last period: {last}. "
        f"du: change of u between consecutive samples.",
        "",
        "| case | mode | " + " | ".join(c[1] for c in SUMMARY_COLUMNS) + " |",
        "|---|---|" + "---:|" * len(SUMMARY_COLUMNS),
    ]
    for run in runs:
        row = _row(run)
        lines.append(f"| {run.case} | {run.label} | "
                     + " | ".join(fmt.format(row[key]) for key, _, _, fmt in SUMMARY_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def write_summary_csv(path, runs: list[Run]) -> Path:
    path = Path(path)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "mode", "mode_name"] + [c[2] for c in SUMMARY_COLUMNS])
        for run in runs:
            row = _row(run)
            w.writerow([run.case, run.mode, run.label] + [repr(float(row[key])) for key, *_ in SUMMARY_COLUMNS])
    return path


def study(stop: float = 40.0, step: float = 0.004, out="results", figures: bool = True,
          traces_csv: bool = True, progress=sys.stderr, period: float = REFERENCE_PERIOD,
          plant_values: dict | None = None, controller_values: dict | None = None) -> dict:
    """3 modes x 2 cases. Writes into `out`: summary.md, summary.csv, runs/case<C>_<mode>.csv
    and figures/*.png. Returns {"runs": [...], "markdown": str, "timing": {...}, "files": [...]}.
    Progress lines go to `progress` (None: silent)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    def say(msg):
        if progress is not None:
            print(msg, file=progress, flush=True)

    runs: list[Run] = []
    files: list[Path] = []
    combos = [(case, mode) for case in CASES for mode in MODES]
    t_csv = 0.0
    for i, (case, mode) in enumerate(combos, 1):
        run = run_scenario(mode, case, stop=stop, step=step, plant_values=plant_values,
                           controller_values=controller_values, period=period)
        runs.append(run)
        msg = f"[{i}/{len(combos)}] case {case} {run.label:<8} ... {run.wall:.2f} s"
        if traces_csv:
            t0 = time.perf_counter()
            files.append(write_traces_csv(out / "runs" / f"case{case}_{mode_slug(mode)}.csv", run.traces))
            dt = time.perf_counter() - t0
            t_csv += dt
            msg += f" (+ CSV {dt:.2f} s)"
        say(msg)
    t_runs = sum(r.wall for r in runs)

    markdown = summary_markdown(runs, stop, step, period)
    (out / "summary.md").write_text(markdown)
    files += [out / "summary.md", write_summary_csv(out / "summary.csv", runs)]

    t_fig = 0.0
    if figures:
        t0 = time.perf_counter()
        from .figures import write_figures  # matplotlib is imported only when figures are drawn
        figs = write_figures({(r.mode, r.case): r.traces for r in runs}, out / "figures", period=period)
        t_fig = time.perf_counter() - t0
        files += figs
        say(f"figures: {len(figs)} PNG in {out / 'figures'} ... {t_fig:.2f} s")
    total = time.perf_counter() - t_start
    timing = {"runs": t_runs, "csv": t_csv, "figures": t_fig, "total": total}
    say(f"study: {total:.2f} s (closed loops {t_runs:.2f} s, trace CSVs {t_csv:.2f} s, figures {t_fig:.2f} s)")
    return {"runs": runs, "markdown": markdown, "timing": timing, "files": files}
