"""`python -m cosim identify`: the command line of cosim.identify (kept out of cli.py).

  python -m cosim identify --design ref.csv --closed-loop [--sample-period H]
  python -m cosim identify --simulate ref.csv --closed-loop --set T_c=0.15 ... [--noise 0.002] --log log.csv
  python -m cosim identify --design design.csv [--torque-scale T_S]          (the open-loop design)
  python -m cosim identify --simulate design.csv --set T_c=0.15 ... --log log.csv
  python -m cosim identify log.csv --out params.json [--J J] [--axis linear]
                           [--validate log2.csv | --holdout 0.3] [--budget 50] [--accept-poor-fit]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from .fmu import DEFAULT_STEP


def add_parser(sub) -> argparse.ArgumentParser:
    i = sub.add_parser("identify", help="LuGre parameters, J and an offset from a logged experiment (time,u,q), "
                                        "or --design an experiment",
                       description="LuGre parameters (T_c, T_s, qdot_s, stribeck_exponent, sigma2, sigma0, sigma1), "
                                   "the inertia J and a constant offset torque T_offset from a log with columns "
                                   "time,u,q (optional qdot), open or closed loop, 0.5-10 ms. "
                                   "See docs/identification.md.")
    i.add_argument("log", nargs="?", type=Path, help="CSV log with columns time,u,q[,qdot]")
    i.add_argument("--out", type=Path, default=Path("results/params.json"),
                   help="parameters as JSON (default results/params.json)")
    i.add_argument("--J", type=float, default=None, help="known inertia (kg.m2, or kg with --axis linear); "
                                                         "identified when not given")
    i.add_argument("--axis", choices=("rotary", "linear"), default="rotary",
                   help="rotary: N.m, rad, kg.m2 (default); linear: N, m, kg")
    i.add_argument("--validate", type=Path, metavar="LOG2.csv", help="held-out log for the validation")
    i.add_argument("--holdout", type=float, default=None, metavar="FRACTION",
                   help="validate on the last FRACTION of the log (fit on the rest), e.g. 0.3")
    i.add_argument("--budget", type=float, default=None, help="computation budget of the fit [s of CPU time] (default 55)")
    i.add_argument("--accept-poor-fit", action="store_true",
                   help="write the parameters and exit 0 even when the fit is poor (a warning instead)")
    i.add_argument("--plot", type=Path, help="figure (default: the --out path with .png)")
    i.add_argument("--no-plot", action="store_true", help="skip the figure")
    i.add_argument("--design", type=Path, metavar="OUT.csv",
                   help="write an experiment and stop: with --closed-loop a position reference "
                        "(time,q_ref,qdot_ref,qddot_ref), else a torque excitation (time,u)")
    i.add_argument("--closed-loop", action="store_true",
                   help="--design/--simulate: the closed-loop experiment (the controller FMU tracks a reference)")
    i.add_argument("--mode", type=int, default=0, help="--simulate --closed-loop: controller mode, 0 (SMC) or 4 (PID)")
    i.add_argument("--torque-scale", type=float, default=None,
                   help="--design (open loop): rough guess of the break-away torque T_s [N.m] (default: the plant FMU's T_s start value)")
    i.add_argument("--sample-period", type=float, default=DEFAULT_STEP, help=f"--design: sample period [s] (default {DEFAULT_STEP})")
    i.add_argument("--simulate", type=Path, metavar="DESIGN.csv",
                   help="run a design on the FMU(s) and write the log (--log) instead of identifying")
    i.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="--simulate: plant parameter, or ctrl.NAME=VALUE for the controller (repeatable); "
                        "T_offset=VALUE adds a constant torque")
    i.add_argument("--noise", type=float, default=0.0,
                   help="--simulate: white torque noise on the plant, held per sample, not logged [N.m]")
    i.add_argument("--encoder-counts", type=int, default=40_000, help="--simulate: encoder counts (default 40000)")
    i.add_argument("--log", dest="log_out", type=Path, default=Path("results/log.csv"),
                   help="--simulate: where the log goes (default results/log.csv)")
    return i


def _design(args, parser) -> int:
    from . import excitation as X
    if args.closed_loop:
        if not 0 < args.sample_period <= 0.01:
            parser.error("--sample-period must be in (0, 0.01] s")
        kw = X.CL_LINEAR if args.axis == "linear" else {}
        path = X.write_closed_loop_csv(args.design, args.sample_period, **kw)
        d = X.closed_loop_design(args.sample_period, **kw)
        unit = "m" if args.axis == "linear" else "rad"
        print(f"closed-loop design ({args.axis}): {len(d['time'])} samples, {d['time'][-1]:.1f} s at "
              f"{args.sample_period * 1e3:g} ms, q_ref {d['q_ref'].min():.3g}..{d['q_ref'].max():.3g} {unit} -> {path}",
              file=sys.stderr)
        return 0
    scale = X.DEFAULT_TORQUE_SCALE if args.torque_scale is None else args.torque_scale
    if not scale > 0 or not args.sample_period > 0:
        parser.error("--torque-scale and --sample-period must be > 0")
    path = X.write_design_csv(args.design, scale, args.sample_period)
    t, _, _ = X.design(scale, args.sample_period)
    print(f"design: {len(t)} samples, {t[-1]:.1f} s at {args.sample_period * 1e3:g} ms, torque scale "
          f"{scale:g} N.m -> {path}", file=sys.stderr)
    return 0


def _simulate(args, parser) -> int:
    import numpy as np
    from . import identify as I
    from .loop import CONTROLLER_FMU, PLANT_FMU
    from .loop import require_fmus as _check_fmus
    _check_fmus(parser, PLANT_FMU, *((CONTROLLER_FMU,) if args.closed_loop else ()))
    plant, ctrl = {}, {}
    for item in args.set:
        name, _, text = item.partition("=")
        name = name.strip()
        try:
            value = float(text)
        except ValueError:
            parser.error(f"--set {item!r}: expected NAME=NUMBER")
        if name.startswith("ctrl."):
            ctrl[name.removeprefix("ctrl.")] = value
        else:
            plant[name.removeprefix("plant.")] = value
    if args.noise < 0:
        parser.error("--noise must be >= 0")
    if args.closed_loop:
        from .identify_closed_loop import read_reference, run_closed_loop
        try:
            design = read_reference(args.simulate)
            log = run_closed_loop(design, plant, ctrl, mode=args.mode, encoder_counts=args.encoder_counts,
                                  noise=args.noise)
        except (OSError, ValueError) as exc:
            parser.error(str(exc))
    else:
        data = np.loadtxt(args.simulate, delimiter=",", skiprows=1, ndmin=2)
        J = plant.pop("J", I.DEFAULT_J if args.J is None else args.J)
        u = data[:, 1]
        if args.noise > 0:
            u_plant = u + args.noise * np.random.default_rng(0).standard_normal(len(u))
            log = I.run_plant(plant, data[:, 0], u_plant, encoder_counts=args.encoder_counts, J=J)
            log["u"] = u
        else:
            log = I.run_plant(plant, data[:, 0], u, encoder_counts=args.encoder_counts, J=J)
    print(f"log: {len(log['time'])} samples -> {I.write_log(args.log_out, log)}", file=sys.stderr)
    return 0


def cmd_identify(args, parser) -> int:
    if args.design is not None:
        return _design(args, parser)
    if args.simulate is not None:
        return _simulate(args, parser)
    from . import identify as I
    if args.log is None:
        parser.error("give a LOG.csv to identify, or --design OUT.csv")
    if args.holdout is not None and not 0 < args.holdout < 0.9:
        parser.error(f"--holdout must be a fraction in (0, 0.9), not {args.holdout}")
    if args.holdout is not None and args.validate is not None:
        parser.error("give --validate or --holdout, not both")
    if args.J is not None and not args.J > 0:
        parser.error(f"--J must be > 0, not {args.J}")
    if args.budget is not None and not args.budget > 0:
        parser.error(f"--budget must be > 0, not {args.budget}")
    try:
        log = I.read_log(args.log)
        held = I.read_log(args.validate) if args.validate is not None else None
    except (OSError, ValueError) as exc:
        parser.error(str(exc))
    try:
        fit = I.identify_and_validate(log, J=args.J, axis=args.axis, holdout=args.holdout, validation_log=held,
                                      budget=args.budget or I.DEFAULT_BUDGET, progress=sys.stderr)
    except (ValueError, I.PoorFit) as exc:
        print(f"identify: {exc}", file=sys.stderr)
        return 2
    path = I.write_params_json(args.out, fit)
    unit = I.UNITS[fit.axis]["position"]
    print(f"identified in {fit.wall:.1f} s ({fit.simulations} window simulations), RMS residual "
          f"{fit.rms_residual:.3e} {unit} (quantisation and noise explain {fit.expected_residual:.3e}) -> {path}",
          file=sys.stderr)
    for k in I.PARAMETERS:
        lo, hi = fit.ci95[k]
        print(f"{k:18s} {fit.params[k]:.6g}   95 % [{lo:.6g}, {hi:.6g}]")
    if fit.validation is not None:
        v, b = fit.validation, fit.validation["baseline"]
        print(f"validation (RMS q error [{unit}], LuGre vs Coulomb + viscous + offset):")
        for key in v["windows"]:
            print(f"  {key} s windows   {v['windows'][key]:.4g}   {b['windows'][key]:.4g}")
        print(f"  free run        {v['free_run']:.4g}   {b['free_run']:.4g}")
    if not args.no_plot:
        plot = args.plot or args.out.with_suffix(".png")
        I.figure(fit, log, plot)
        print(f"figure -> {plot}", file=sys.stderr)
    if fit.problems:
        for msg in fit.problems:
            print(f"identify: poor fit: {msg}", file=sys.stderr)
        if not args.accept_poor_fit:
            print("identify: the parameters were written, but the fit is poor (exit 3; --accept-poor-fit to accept)",
                  file=sys.stderr)
            return 3
        print("identify: warning: poor fit accepted (--accept-poor-fit)", file=sys.stderr)
    return 0
