"""`python -m cosim identify`: the command line of cosim.identify (kept out of cli.py).

  python -m cosim identify --design design.csv [--torque-scale 0.11] [--sample-period 0.004]
  python -m cosim identify --simulate design.csv --set T_c=0.15 ... [--encoder-counts 40000] --log log.csv
  python -m cosim identify log.csv --out params.json [--J 0.246] [--plot params.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub) -> argparse.ArgumentParser:
    i = sub.add_parser("identify", help="LuGre parameters from a logged experiment (time,u,q), or --design "
                                        "the recommended torque excitation",
                       description="LuGre parameters (T_c, T_s, qdot_s, stribeck_exponent, sigma2, sigma0, sigma1) "
                                   "from a log with columns time,u,q (q may be encoder-quantised), J given. "
                                   "See docs/identification.md.")
    i.add_argument("log", nargs="?", type=Path, help="CSV log with columns time,u,q")
    i.add_argument("--out", type=Path, default=Path("results/params.json"),
                   help="parameters as JSON (default results/params.json)")
    i.add_argument("--J", type=float, default=0.246, help="known inertia [kg.m2] (default 0.246)")
    i.add_argument("--plot", type=Path, help="validation figure (default: the --out path with .png)")
    i.add_argument("--no-plot", action="store_true", help="skip the validation figure")
    i.add_argument("--design", type=Path, metavar="OUT.csv",
                   help="write the recommended torque excitation (columns time,u) and stop")
    i.add_argument("--torque-scale", type=float, default=None,
                   help="--design: rough guess of the break-away torque T_s [N.m] (default 0.11)")
    i.add_argument("--sample-period", type=float, default=0.004, help="--design: sample period [s] (default 0.004)")
    i.add_argument("--simulate", type=Path, metavar="DESIGN.csv",
                   help="run a time,u CSV on the plant FMU open loop and write the log (--log) instead of identifying")
    i.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="--simulate: plant parameter (repeatable)")
    i.add_argument("--encoder-counts", type=int, default=40_000, help="--simulate: encoder counts (default 40000)")
    i.add_argument("--log", dest="log_out", type=Path, default=Path("results/log.csv"),
                   help="--simulate: where the log goes (default results/log.csv)")
    return i


def cmd_identify(args, parser) -> int:
    from . import excitation as X
    if args.design is not None:
        scale = X.DEFAULT_TORQUE_SCALE if args.torque_scale is None else args.torque_scale
        if not scale > 0 or not args.sample_period > 0:
            parser.error("--torque-scale and --sample-period must be > 0")
        path = X.write_design_csv(args.design, scale, args.sample_period)
        t, _, _ = X.design(scale, args.sample_period)
        print(f"design: {len(t)} samples, {t[-1]:.1f} s at {args.sample_period * 1e3:g} ms, torque scale "
              f"{scale:g} N.m -> {path}", file=sys.stderr)
        return 0
    from . import identify as I
    from .loop import PLANT_FMU
    from .loop import require_fmus as _check_fmus
    _check_fmus(parser, PLANT_FMU)
    if args.simulate is not None:
        import numpy as np
        values = {}
        for item in args.set:
            name, _, text = item.partition("=")
            name = name.strip().removeprefix("plant.")
            try:
                values[name] = float(text)
            except ValueError:
                parser.error(f"--set {item!r}: expected NAME=NUMBER")
        data = np.loadtxt(args.simulate, delimiter=",", skiprows=1, ndmin=2)
        log = I.run_plant(values, data[:, 0], data[:, 1], encoder_counts=args.encoder_counts,
                          J=values.pop("J", args.J))
        print(f"log: {len(log['time'])} samples -> {I.write_log(args.log_out, log)}", file=sys.stderr)
        return 0
    if args.log is None:
        parser.error("give a LOG.csv to identify, or --design OUT.csv")
    try:
        log = I.read_log(args.log)
    except (OSError, ValueError) as exc:
        parser.error(str(exc))
    fit = I.identify(log, J=args.J, progress=sys.stderr)
    path = I.write_params_json(args.out, fit)
    print(f"identified in {fit.wall:.1f} s ({fit.simulations} plant simulations), RMS residual "
          f"{fit.rms_residual:.3e} rad -> {path}", file=sys.stderr)
    for k in I.PARAMETERS:
        lo, hi = fit.ci95[k]
        print(f"{k:18s} {fit.params[k]:.6g}   95 % [{lo:.6g}, {hi:.6g}]")
    if not args.no_plot:
        plot = args.plot or args.out.with_suffix(".png")
        I.validation_figure(log, fit, plot)
        print(f"validation figure -> {plot}", file=sys.stderr)
    return 0
