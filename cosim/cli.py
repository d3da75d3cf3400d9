"""Command line of the co-simulation: `python -m cosim {run,study,sensing,bench,identify,sweep} ...`.

  run    one scenario (mode x case), all traces to a CSV
  study  the paper's simulation study: 3 modes x 2 cases for each master x computation_delay,
         and the friction step; summary tables, traces, figures
  sensing  the loop on the encoder reading q_meas: modes 0-5 x encoder x velocity source x case
  bench  where the time goes: the same loop over the real and the inert FMUs, and the figures
  identify  LuGre parameters (J and an offset too) from any time,u,q log, open or closed loop,
            against a Coulomb + viscous baseline; the experiments' designs
  sweep  Monte Carlo robustness sweep on Dask (cosim/sweep.py, docs/robustness.md)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from . import study as S
from .loop import CONTROLLER_FMU, DIST, PLANT_FMU
from .metrics import REFERENCE_PERIOD

INERT_PLANT = DIST / "bench" / "InertPlant.fmu"
INERT_CONTROLLER = DIST / "bench" / "InertController.fmu"


def _positive(text):
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, not {text}")
    return value


def _mode(text):
    try:
        return S.parse_mode(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _masters(text):
    try:
        return S.parse_masters(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _delays(text):
    try:
        return S.parse_delays(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


from .loop import require_fmus as _check_fmus  # noqa: E402
from .fmu import DEFAULT_STEP


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cosim", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    fmus_help = ("folder of the FMUs (default: $FRICTIONFMU_DIST, else dist/); before or after the "
                 "subcommand; read before anything is loaded, see cosim/__main__.py")
    p.add_argument("--fmus", metavar="DIR", help=fmus_help)
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--stop", type=_positive, default=40.0, help="stop time [s] (default 40)")
        sp.add_argument("--step", type=_positive, default=DEFAULT_STEP, help=f"communication step [s] (default {DEFAULT_STEP})")

    r = sub.add_parser("run", help="one scenario, traces to CSV")
    r.add_argument("--mode", type=_mode, default=2, help="0|1|2 or SMC|SOB|SOB+RFNR (default SOB+RFNR)")
    r.add_argument("--case", type=int, choices=S.CASES, default=1,
                   help="1: nominal plant; 2: plant T_c, T_s, sigma0, sigma1, sigma2 doubled (default 1)")
    common(r)
    r.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="start value: plant.NAME=V, ctrl.NAME=V, or NAME=V if only one FMU has NAME "
                        "(repeatable; applied after --case)")
    r.add_argument("--scheme", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    r.add_argument("--out", type=Path, default=Path("results/run.csv"), help="CSV path (default results/run.csv)")

    s = sub.add_parser("study", help="3 modes x 2 cases per master and computation_delay, and the "
                                     "friction step: summary tables, traces and figures")
    common(s)
    s.add_argument("--masters", type=_masters, default=S.MASTERS, metavar="LIST",
                   help="comma-separated: gauss-seidel (gs), jacobi (default: both)")
    s.add_argument("--delays", type=_delays, default=S.DELAYS, metavar="LIST",
                   help="controller computation_delay values, comma-separated: 0, 1 (default: both)")
    s.add_argument("--no-friction-step", action="store_true",
                   help="skip the friction-step scenario (it also needs --stop >= 30)")
    s.add_argument("--out", type=Path, default=Path("results"), help="output directory (default results)")
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.add_argument("--no-traces", action="store_true", help="skip the per-run trace CSVs")
    s.add_argument("--no-sensing", action="store_true", help="skip the sensing rows and the RFNN learning rows")
    s.add_argument("--no-sample-periods", action="store_true",
                   help="skip the sample-period table (h = 1-10 ms x delay 0/1 x modes 0-5)")
    s.add_argument("--no-identification", action="store_true", help="skip the identify-then-control row")
    s.add_argument("--no-baselines", action="store_true", help="skip the modes beyond the paper (3-5)")

    q = sub.add_parser("sensing", help="the loop closed on plant.q_meas: modes 0-5 x encoder_counts x "
                                       "velocity_source 1, 2 x case 1, 2 (sensing.md, sensing.csv, a figure)")
    common(q)
    q.add_argument("--out", type=Path, default=Path("results"), help="output directory (default results)")
    q.add_argument("--no-figures", action="store_true", help="skip the figure")

    from .identify_cli import add_parser as add_identify_parser
    add_identify_parser(sub)

    b = sub.add_parser("bench", help="time the loop over the real and the inert FMUs, and the figures")
    common(b)
    b.add_argument("--repeat", type=int, default=3, help="runs per measurement, the best is kept (default 3)")

    from .sweep import add_parser as add_sweep_parser  # imports no Dask until the command runs
    add_sweep_parser(sub)
    # `python -m cosim run --fmus DIR` as well as `python -m cosim --fmus DIR run`, for every
    # subcommand. SUPPRESS: a subcommand without it keeps the value given before it.
    for subcommand in sub.choices.values():
        subcommand.add_argument("--fmus", metavar="DIR", default=argparse.SUPPRESS, help=fmus_help)
    return p


def _check_fmus_folder(args, parser):
    """The FMU paths were resolved when cosim was imported (cosim.loop.fmu_folder), from --fmus
    wherever python -m cosim found it: a folder here that is not that one (main() called from
    Python after the import, or two different --fmus) would be silently ignored."""
    if getattr(args, "fmus", None) and Path(args.fmus).resolve() != DIST.resolve():
        parser.error(f"--fmus {args.fmus}: the FMU folder in use is {DIST}; --fmus takes effect on the "
                     "command line of `python -m cosim` (given once) or as FRICTIONFMU_DIST before "
                     "cosim is imported")


def cmd_run(args, parser) -> int:
    _check_fmus(parser, PLANT_FMU, CONTROLLER_FMU)
    try:
        plant_values, controller_values = S.resolve_settings(args.set)
    except S.SettingError as exc:
        parser.error(str(exc))
    run = S.run_scenario(args.mode, args.case, stop=args.stop, step=args.step, plant_values=plant_values,
                         controller_values=controller_values, scheme=args.scheme)
    path = S.write_traces_csv(args.out, run.traces)
    m = run.metrics
    print(f"case {args.case} {run.label}, 0-{args.stop:g} s at {args.step * 1e3:g} ms: {run.wall:.2f} s wall, "
          f"{len(run.traces['time'])} samples -> {path}", file=sys.stderr)
    print(f"RMS e {m['rms_e']:.3e} rad, peak |e| {m['peak_e']:.3e} rad, RMS z-z_hat {m['rms_z_err']:.3e} rad, "
          f"RMS u {m['rms_u']:.4f} N.m, peak |du| {m['peak_du']:.3e} N.m, "
          f"after 1 s {m['peak_du_after_1s']:.3e} N.m")
    for status, category, message in run.traces["messages"]:
        print(f"FMU message ({category}, status {status}): {message}", file=sys.stderr)
    return 0


def cmd_study(args, parser) -> int:
    _check_fmus(parser, PLANT_FMU, CONTROLLER_FMU)
    result = S.study(stop=args.stop, step=args.step, out=args.out, figures=not args.no_figures,
                     traces_csv=not args.no_traces, masters=args.masters, delays=args.delays,
                     friction_step=not args.no_friction_step, sensing=not args.no_sensing, sample_periods=not args.no_sample_periods,
                     identification=not args.no_identification, baselines=not args.no_baselines)
    print(result["markdown"], end="")
    return 0


def cmd_sensing(args, parser) -> int:
    _check_fmus(parser, PLANT_FMU, CONTROLLER_FMU)
    from . import sensing as SN
    result = SN.sensing(stop=args.stop, step=args.step, out=args.out, figures=not args.no_figures,
                        progress=sys.stderr)
    print(result["markdown"], end="")
    print(f"sensing: {len(result['rows'])} runs in {result['wall']:.2f} s", file=sys.stderr)
    return 0


def cmd_bench(args, parser) -> int:
    _check_fmus(parser, PLANT_FMU, CONTROLLER_FMU, INERT_PLANT, INERT_CONTROLLER)
    from .loop import closed_loop
    n = int(args.stop / args.step + 1e-9)
    closed_loop(stop=args.step * 10, step=args.step)  # extract and load the FMUs once
    closed_loop(stop=args.step * 10, step=args.step, plant_fmu=INERT_PLANT, controller_fmu=INERT_CONTROLLER)
    # Real and inert runs interleaved, so that load from other processes hits both alike.
    combos = [(case, mode) for case in S.CASES for mode in S.MODES]
    best = {key: float("inf") for key in combos + ["inert"]}
    traces = {}
    for _ in range(max(1, args.repeat)):
        for case, mode in combos:
            t0 = time.perf_counter()
            traces[(case, mode)] = closed_loop(stop=args.stop, step=args.step, mode=mode, case=case)
            best[(case, mode)] = min(best[(case, mode)], time.perf_counter() - t0)
            t0 = time.perf_counter()
            closed_loop(stop=args.stop, step=args.step, mode=mode, case=case,
                        plant_fmu=INERT_PLANT, controller_fmu=INERT_CONTROLLER)
            best["inert"] = min(best["inert"], time.perf_counter() - t0)
    inert = best["inert"]
    print(f"closed loop 0-{args.stop:g} s at {args.step * 1e3:g} ms ({n} steps), best of {args.repeat}:")
    for case, mode in combos:
        real = best[(case, mode)]
        print(f"  case {case} {S.MODES[mode]:<8}  {real:6.3f} s  ({real / n * 1e6:5.2f} us/step)")
    print(f"  inert FMUs       {inert:6.3f} s  ({inert / n * 1e6:5.2f} us/step: Python loop + fmpy/ctypes "
          f"FMI calls, no model math)")
    total_real = sum(best[c] for c in combos)
    print(f"  6 real runs {total_real:.3f} s; 6 x inert {6 * inert:.3f} s: the model math is about "
          f"{max(0.0, total_real - 6 * inert):.3f} s of it")
    rows = [(case, mode, best[(case, mode)], traces[(case, mode)]) for case, mode in combos]
    t0 = time.perf_counter()
    from .figures import write_figures
    t_import = time.perf_counter() - t0
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        figs = write_figures({(m, c): tr for c, m, _, tr in rows}, tmp, period=REFERENCE_PERIOD)
        t_fig = time.perf_counter() - t0
        t0 = time.perf_counter()
        for c, m, _, tr in rows:
            S.write_traces_csv(Path(tmp) / f"{c}_{m}.csv", tr)
        t_csv = time.perf_counter() - t0
    print(f"figures: import matplotlib {t_import:.2f} s, {len(figs)} PNG {t_fig:.2f} s; "
          f"6 trace CSVs {t_csv:.2f} s")
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_fmus_folder(args, parser)
    sub = {a.dest: a for a in parser._actions if isinstance(a, argparse._SubParsersAction)}["command"]
    from .identify_cli import cmd_identify
    from .sweep import cmd as cmd_sweep
    return {"run": cmd_run, "study": cmd_study, "sensing": cmd_sensing, "bench": cmd_bench,
            "identify": cmd_identify, "sweep": cmd_sweep}[args.command](args, sub.choices[args.command])
