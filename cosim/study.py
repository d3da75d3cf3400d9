"""The paper's simulation study (section 3.1): three controllers x two friction cases, for
each master (Gauss-Seidel, Jacobi) x computation_delay (0, 1), and the friction step.

`run_scenario` runs one closed loop and times it; `study` runs them all, writes the traces,
the summary tables (markdown and CSV) and the figures: those analogous to the paper's
Figs. 6-15 (from the paper's setting, Gauss-Seidel with delay 0), the masters compared,
and the friction step.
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

from . import friction_step as FS
from .loop import CONTROLLER_FMU, PLANT_FMU
from .metrics import REFERENCE_PERIOD, tracking_error
from .scenarios import ALL_MODES, CASES, MODES, Run, markdown_table, run_scenario
from .fmu import DEFAULT_STEP

MASTERS = ("gauss-seidel", "jacobi", "plant-first")
# What each master needs of the controller beyond computation_delay: a plant-first sequential
# master passes the plant's end-of-step outputs (input_timing = 1, docs/interface.md).
MASTER_SETTINGS = {"plant-first": {"input_timing": 1}}
DELAYS = (0, 1)
# The paper's setting (a controller without computation delay, outputs exchanged in order):
# the figures mirroring Figs. 6-15 are drawn from these runs.
PAPER_SETTING = ("gauss-seidel", 0)
# Inputs that the closed loop drives at every communication point: a start value is useless.
LOOP_DRIVEN = {"plant": {"u"}, "ctrl": {"q", "qdot"}}
# Chosen by --mode / --case rather than by an assignment.
RESERVED = {"ctrl": {"mode": "--mode"}}
MASTER_ALIASES = {"gauss-seidel": "gauss-seidel", "gs": "gauss-seidel", "gaussseidel": "gauss-seidel",
                  "jacobi": "jacobi", "plant-first": "plant-first", "pf": "plant-first"}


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


def parse_masters(text) -> tuple:
    """"gauss-seidel,jacobi" (or gs) -> ("gauss-seidel", "jacobi"), in MASTERS order."""
    names = [x.strip().lower() for x in str(text).split(",") if x.strip()]
    unknown = [x for x in names if x not in MASTER_ALIASES]
    if unknown or not names:
        raise ValueError(f"unknown master {', '.join(unknown) or repr(text)}: use gauss-seidel (gs), jacobi, plant-first (pf)")
    chosen = {MASTER_ALIASES[x] for x in names}
    return tuple(m for m in MASTERS if m in chosen)


def parse_delays(text) -> tuple:
    """"0,1" -> (0, 1), in DELAYS order."""
    names = [x.strip() for x in str(text).split(",") if x.strip()]
    unknown = [x for x in names if x not in ("0", "1")]
    if unknown or not names:
        raise ValueError(f"unknown computation_delay {', '.join(unknown) or repr(text)}: use 0, 1")
    return tuple(d for d in DELAYS if str(d) in names)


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


def traces_path(out: Path, run: Run) -> Path:
    """runs/<master>_delay<d>/case<C>_<mode>.csv"""
    return out / "runs" / f"{run.master}_delay{run.delay}" / f"case{run.case}_{mode_slug(run.mode)}.csv"


# (key, markdown header or None for the CSV only, CSV header, format)
SUMMARY_COLUMNS = [
    ("rms_e", "RMS e [rad]", "rms_e_rad", "{:.3e}"),
    ("peak_e", "peak abs(e) [rad]", "peak_abs_e_rad", "{:.3e}"),
    ("rms_e_last", "RMS e, last period [rad]", "rms_e_last_period_rad", "{:.3e}"),
    ("peak_e_last", None, "peak_abs_e_last_period_rad", "{:.3e}"),
    ("rms_z_err", None, "rms_z_minus_z_hat_rad", "{:.3e}"),
    ("rms_z_err_rel", "RMS(z - z_hat)/RMS(z)", "rms_z_minus_z_hat_over_rms_z", "{:.3e}"),
    ("rms_u", "RMS u [N.m]", "rms_u_Nm", "{:.4f}"),
    ("peak_u", None, "peak_abs_u_Nm", "{:.4f}"),
    ("peak_du", None, "peak_abs_du_Nm", "{:.3e}"),
    ("peak_du_after_1s", "max abs(du) after 1 s [N.m]", "max_abs_du_after_1s_Nm", "{:.3e}"),
    ("wall", "wall [s]", "wall_time_s", "{:.2f}"),
]


def _row(run: Run) -> dict:
    return {**run.metrics, "wall": run.wall}


def summary_markdown(runs: list[Run], stop: float, step: float, period: float = REFERENCE_PERIOD) -> str:
    last = f"{max(0.0, stop - period):g}-{stop:g} s" if stop > period else f"0-{stop:g} s"
    shown = [c for c in SUMMARY_COLUMNS if c[1] is not None]
    intro = (
        f"Closed loop of LuGreBallScrew.fmu and FrictionController.fmu (fmpy), 0-{stop:g} s, "
        f"communication step {step * 1e3:g} ms. Master gauss-seidel: the controller reads the plant's "
        f"outputs of t_k, then the plant reads u; jacobi: both read the other's outputs before the "
        f"exchange. delay: the controller's computation_delay. Case 1: nominal plant; case 2: plant "
        f"T_c, T_s, sigma0, sigma1, sigma2 doubled, controller nominal. e = q_d - q of the plant at the "
        f"same instant. Last period: {last}. du: change of u between consecutive samples. "
        f"summary.csv has these and peak abs(e) over the last period, RMS z - z_hat, peak abs(u), "
        f"peak abs(du) over the whole run.")
    rows = [[run.master, str(run.delay), str(run.case), run.label]
            + [fmt.format(_row(run)[key]) for key, _, _, fmt in shown] for run in runs]
    table = markdown_table(["master", "delay", "case", "mode"] + [c[1] for c in shown], rows, text_columns=4)
    warned = sorted({f"{r.master}, delay {r.delay}" for r in runs if r.warnings()})
    note = f"\nFMU warnings logged in: {'; '.join(warned)} (see the traces' messages).\n" if warned else ""
    return intro + "\n\n" + table + note


def write_summary_csv(path, runs: list[Run]) -> Path:
    path = Path(path)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["master", "computation_delay", "case", "mode", "mode_name"] + [c[2] for c in SUMMARY_COLUMNS])
        for run in runs:
            row = _row(run)
            w.writerow([run.master, run.delay, run.case, run.mode, run.label]
                       + [repr(float(row[key])) for key, *_ in SUMMARY_COLUMNS])
    return path


# ---- the friction step --------------------------------------------------------------------

@dataclass
class StepRun:
    run: Run            # the step scenario
    settled: Run        # case 2 from the start, same master and delay: what recovered means
    metrics: dict


def run_friction_step(mode: int, settled: Run | None, stop: float, step: float, period: float,
                      plant_values: dict | None = None, controller_values: dict | None = None) -> StepRun:
    """Case 1 with the plant's friction doubled at FS.STEP_TIME by tuning (FS.changes), under
    FS.MASTER with FS.COMPUTATION_DELAY; `settled`: that setting's case-2 run of `mode`, or
    None to run it here."""
    ctrl = {**(controller_values or {}), "computation_delay": FS.COMPUTATION_DELAY}
    run = run_scenario(mode, 1, stop=stop, step=step, plant_values=plant_values, controller_values=ctrl,
                       period=period, scheme=FS.MASTER, changes=FS.changes())
    if settled is None:
        settled = run_scenario(mode, 2, stop=stop, step=step, plant_values=plant_values,
                               controller_values=ctrl, period=period, scheme=FS.MASTER)
    m = FS.step_metrics(run.traces["time"], tracking_error(run.traces), tracking_error(settled.traces),
                        run.traces["ctrl.u"], stop)
    return StepRun(run, settled, m)


def _span(key: str, stop: float) -> str:
    a, b = FS.windows(stop)[key]
    return f"{a:g}-{b:g} s"


def step_columns(stop: float) -> list:
    """(key, markdown header, CSV header, format) of the friction-step table."""
    return [
        ("rms_e_before", f"RMS e {_span('before', stop)} [rad]", "rms_e_before_rad", "{:.3e}"),
        ("rms_e_just_after", f"RMS e {_span('just_after', stop)} [rad]", "rms_e_just_after_rad", "{:.3e}"),
        ("rms_e_settling", f"RMS e {_span('settling', stop)} [rad]", "rms_e_settling_rad", "{:.3e}"),
        ("rms_e_end", f"RMS e {_span('end', stop)} [rad]", "rms_e_end_rad", "{:.3e}"),
        ("rms_e_settled_end", f"case 2, RMS e {_span('end', stop)} [rad]", "rms_e_case2_end_rad", "{:.3e}"),
        ("end_over_settled", "ratio", "rms_e_end_over_case2", "{:.3f}"),
        ("recovery_time", "recovery time [s]", "recovery_time_s", "{:.3f}"),
        ("peak_du_step", f"max abs(du) {_span('just_after', stop)} [N.m]", "max_abs_du_just_after_Nm", "{:.3e}"),
        ("peak_du_elsewhere", "max abs(du) after 1 s, elsewhere [N.m]", "max_abs_du_elsewhere_after_1s_Nm",
         "{:.3e}"),
    ]


def friction_step_markdown(step_runs: list[StepRun], stop: float) -> str:
    applied = ", ".join(f"{name} -> {value:g}" for _, name, value in step_runs[0].run.traces["changes"])
    intro = (
        f"Friction step ({FS.MASTER}, computation_delay = {FS.COMPUTATION_DELAY}): case 1 until "
        f"t = {FS.STEP_TIME:g} s, where the plant is tuned to the friction of case 2 ({applied}, the values "
        f"the plant reports back). e = q_d - q. case 2: the same mode on the case-2 plant from the start "
        f"(settled); ratio: RMS e {_span('end', stop)} after the step over case 2's. Recovery time: seconds "
        f"after the step from which the {FS.RECOVERY_WINDOW:g} s moving RMS of e stays within "
        f"{FS.RECOVERY_FACTOR:g}x that of case 2 (same instants, so the velocity reversals count alike).")
    cols = step_columns(stop)
    rows = [[MODES[s.run.mode]] + [fmt.format(s.metrics[key]) for key, _, _, fmt in cols] for s in step_runs]
    return intro + "\n\n" + markdown_table(["mode"] + [c[1] for c in cols], rows, text_columns=1)


def write_friction_step_csv(path, step_runs: list[StepRun], stop: float) -> Path:
    path = Path(path)
    cols = step_columns(stop)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["master", "computation_delay", "mode", "mode_name"] + [c[2] for c in cols])
        for s in step_runs:
            w.writerow([s.run.master, s.run.delay, s.run.mode, s.run.label]
                       + [repr(float(s.metrics[key])) for key, *_ in cols])
    return path


# ---- the whole study ----------------------------------------------------------------------

def study(stop: float = 40.0, step: float = DEFAULT_STEP, out="results", figures: bool = True,
          traces_csv: bool = True, progress=sys.stderr, period: float = REFERENCE_PERIOD,
          plant_values: dict | None = None, controller_values: dict | None = None,
          masters=MASTERS, delays=DELAYS, friction_step: bool = True, sensing: bool = True,
          identification: bool = True, baselines: bool = True, sample_periods: bool = True) -> dict:
    """3 modes x 2 cases for each master x computation_delay, then the friction step (when
    `friction_step` and stop >= FS.shortest_stop()). Writes into `out`: summary.md,
    summary.csv, friction_step.csv, runs/<master>_delay<d>/case<C>_<mode>.csv,
    runs/friction_step/<mode>.csv and figures/*.png; with `sensing`, a few rows of the sensing
    table (cosim.sensing.STUDY_ROWS, sensing.csv) and the RFNN learning rows. Returns {"runs": [...], "step_runs":
    [...], "markdown": str, "timing": {...}, "files": [...]}. Progress lines go to
    `progress` (None: silent)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    def say(msg):
        if progress is not None:
            print(msg, file=progress, flush=True)

    files: list[Path] = []
    timing = {"csv": 0.0}

    def save_traces(path, traces) -> str:
        if not traces_csv:
            return ""
        t0 = time.perf_counter()
        files.append(write_traces_csv(path, traces))
        dt = time.perf_counter() - t0
        timing["csv"] += dt
        return f" (+ CSV {dt:.2f} s)"

    combos = [(master, delay, case, mode) for master in masters for delay in delays
              for case in CASES for mode in MODES]
    with_step = friction_step and stop >= FS.shortest_stop()
    total = len(combos) + (len(MODES) if with_step else 0)
    runs: list[Run] = []
    for i, (master, delay, case, mode) in enumerate(combos, 1):
        run = run_scenario(mode, case, stop=stop, step=step, plant_values=plant_values,
                           controller_values={**(controller_values or {}), "computation_delay": delay,
                                              **MASTER_SETTINGS.get(master, {})},
                           period=period, scheme=master)
        runs.append(run)
        warned = f" [{len(run.warnings())} FMU warning(s)]" if run.warnings() else ""
        say(f"[{i}/{total}] {master:<12} delay {delay} case {case} {run.label:<8} ... {run.wall:.2f} s"
            + save_traces(traces_path(out, run), run.traces) + warned)

    step_runs: list[StepRun] = []
    if with_step:
        settled = {r.mode: r for r in runs if r.setting == (FS.MASTER, FS.COMPUTATION_DELAY) and r.case == 2}
        for i, mode in enumerate(MODES, len(combos) + 1):
            s = run_friction_step(mode, settled.get(mode), stop, step, period, plant_values, controller_values)
            step_runs.append(s)
            say(f"[{i}/{total}] friction step {MODES[mode]:<8} ... {s.run.wall:.2f} s"
                + save_traces(out / "runs" / "friction_step" / f"{mode_slug(mode)}.csv", s.run.traces)
                + f" recovered after {s.metrics['recovery_time']:.3f} s")
    elif friction_step:
        say(f"friction step skipped: it needs --stop >= {FS.shortest_stop():g} s")
    timing["runs"] = sum(r.wall for r in runs) + sum(s.run.wall for s in step_runs)

    sensing_rows, sensing_runs, learning_runs = [], {}, {}
    if sensing:
        from . import sensing as SN
        for c, m, n, src in SN.STUDY_ROWS:
            run = SN.run_sensing(c, m, n, src, stop=stop, step=step)
            sensing_rows.append(SN.sensing_row(c, m, n, src, run))
            sensing_runs[(c, m, n, src)] = run
            say(f"sensing: case {c} {MODES[m]:<8} {n} counts, {SN.SOURCE_TEXT[src]:<10} ... {run.wall:.2f} s")
        learning_runs = SN.rfnn_learning_runs(stop=stop, step=step)
        say(f"RFNN learning: case 2, two runs ... {sum(r.wall for r in learning_runs.values()):.2f} s")
        timing["runs"] += sum(r.wall for r in sensing_runs.values()) + sum(r.wall for r in learning_runs.values())

    baseline_runs = []
    paper_runs = [r for r in runs if r.setting == PAPER_SETTING]
    if baselines and paper_runs:
        from . import baselines as B
        baseline_runs = B.run_baselines(stop, step, plant_values, controller_values, say)
        timing["runs"] += sum(r.wall for r in baseline_runs)

    period_rows = []
    if sample_periods:
        from . import sample_period as SP
        t0 = time.perf_counter()
        period_rows = SP.sample_period_table(stop, say=say)
        timing["runs"] += time.perf_counter() - t0

    identified = run_identification_row(stop, step, say) if identification else None
    if identified is not None:
        timing["runs"] += identified["fit"].wall + sum(r.wall for r in identified["runs"].values())

    markdown = summary_markdown(runs, stop, step, period)
    if step_runs:
        markdown += "\n" + friction_step_markdown(step_runs, stop)
        files.append(write_friction_step_csv(out / "friction_step.csv", step_runs, stop))
    if sensing:
        markdown += "\n" + SN.sensing_markdown(sensing_rows, stop)
        markdown += "\n" + SN.rfnn_learning_markdown(learning_runs, stop, period)
        files.append(SN.write_sensing_csv(out / "sensing.csv", sensing_rows))
    if baseline_runs:
        markdown += "\n" + B.baselines_markdown(paper_runs, baseline_runs, stop)
        files.append(B.write_baselines_csv(out / "baselines.csv", paper_runs, baseline_runs))
    if period_rows:
        markdown += "\n" + SP.sample_period_markdown(period_rows, stop)
        files.append(SP.write_csv(out / "sample_periods.csv", period_rows))
    if identified is not None:
        from . import identify as I
        markdown += "\n" + I.identify_then_control_markdown(identified, stop)
        files.append(I.write_params_json(out / "identification_case2.json", identified["fit"]))
    (out / "summary.md").write_text(markdown)
    files += [out / "summary.md", write_summary_csv(out / "summary.csv", runs)]

    timing["figures"] = 0.0
    if figures:
        t0 = time.perf_counter()
        figs = _write_figures(runs, step_runs, out / "figures", period)
        if sensing:
            ideal = next((r for r in runs if r.setting == PAPER_SETTING and (r.case, r.mode) == (1, 2)), None)
            kept = {src: sensing_runs[(1, 2, 40_000, src)] for src in (1, 2) if (1, 2, 40_000, src) in sensing_runs}
            if kept:
                figs.append(SN.sensing_figure(kept, 40_000, out / "figures" / "sensing_case1_abs_error_log.png", ideal,
                                              sensing_runs.get((1, 1, 40_000, 2))))
        if baseline_runs:
            figs.append(B.baselines_figure(paper_runs, baseline_runs, out / "figures" / "baselines_rms_e.png"))
        if identified is not None:
            figs += identification_figures(identified, out / "figures")
        if period_rows:
            figs.append(SP.sample_period_figure(period_rows, out / "figures" / "sample_periods_rms_e.png"))
        timing["figures"] = time.perf_counter() - t0
        files += figs
        say(f"figures: {len(figs)} PNG in {out / 'figures'} ... {timing['figures']:.2f} s")
    timing["total"] = time.perf_counter() - t_start
    say(f"study: {timing['total']:.2f} s (closed loops {timing['runs']:.2f} s, trace CSVs {timing['csv']:.2f} s, "
        f"figures {timing['figures']:.2f} s)")
    return {"runs": runs, "step_runs": step_runs, "baseline_runs": baseline_runs, "markdown": markdown,
            "timing": timing, "files": files}


def run_identification_row(stop: float, step: float, say) -> dict | None:
    """Identify, then control (cosim.identify.identify_then_control): the case-2 plant
    identified from the designed experiment, SOB with the identified nominal model. Needs
    stop >= one reference period."""
    if stop < REFERENCE_PERIOD:
        say(f"identify-then-control skipped: it needs --stop >= {REFERENCE_PERIOD:g} s")
        return None
    from . import identify as I
    result = I.identify_then_control(stop=stop, step=step)
    say(f"identify-then-control: case 2 identified in {result['fit'].wall:.2f} s, SOB RMS e "
        f"{result['runs']['case2_identified'].metrics['rms_e']:.3e} rad = {result['ratio']:.2f} x case 1")
    return result


def identification_figures(result: dict, directory: Path) -> list[Path]:
    from . import identify as I
    return [I.identify_then_control_figure(result, directory / "identify_then_control_case2_sob_abs_error_log.png"),
            I.validation_figure(result["log"], result["fit"], directory / "identification_case2_validation.png",
                                "Identification of the case-2 plant: measured q against the identified model")]


def _write_figures(runs: list[Run], step_runs: list[StepRun], directory: Path, period: float) -> list[Path]:
    from . import figures as F  # matplotlib is imported only when figures are drawn
    paper = {(r.mode, r.case): r.traces for r in runs if r.setting == PAPER_SETTING}
    figs = F.write_figures(paper, directory, period=period)
    by_setting = {}
    for r in runs:
        by_setting.setdefault(r.setting, {})[(r.mode, r.case)] = r.traces
    figs += F.masters_figure(by_setting, 2, directory / "masters_case2_abs_error_log.png")
    if step_runs:
        figs.append(F.friction_step_figure({s.run.mode: s.run.traces for s in step_runs},
                                           {s.run.mode: s.settled.traces for s in step_runs},
                                           FS.STEP_TIME, directory / "friction_step_abs_error.png"))
    return figs
