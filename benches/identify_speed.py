"""Speed of `python -m cosim identify` (issue 19, item 8): a 60 s log at 4 ms (target <= 60 s)
and a 25 s log at 1 ms (target <= 120 s; measured on 28 s), on 2 cores.

The logs come from the FMU pair: SMC (controller mode 0) tracking the closed-loop design of
cosim.excitation (the default, 60 s; at 1 ms 8 speeds held 0.45 s, 28 s: longer than the target's 25 s), the case-2 plant
with a -0.02 N.m offset and a white torque noise of 0.002 N.m on T_load, a 40000-count
encoder. Each is identified with the default budget (J identified), and the wall time, the
process CPU time, the load average of the machine while it ran, the stop reason and the
parameter errors are printed. Wall time on a shared machine is the CPU time stretched by the
load: read both.

    .venv/bin/python benches/identify_speed.py [--budget 55]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from cosim import excitation as X
from cosim import identify as I
from cosim.fmu import DEFAULT_STEP
from cosim.identify_closed_loop import run_closed_loop

# (name, sample period, length [s], closed_loop_design arguments, target [s])
CASES = (("60 s at 4 ms", DEFAULT_STEP, 60.0, {}, 60.0),
         ("28 s at 1 ms", 0.001, 30.0, {"segments": 8, "hold": 0.45}, 120.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=I.DEFAULT_BUDGET)
    args = ap.parse_args()
    true = I.case2_plant()
    true["T_offset"] = -0.02
    plant = {k: true[k] for k in I.FRICTION + ("J", "T_offset")}
    print(f"cores: {os.cpu_count()}, budget {args.budget:g} s")
    for name, h, length, design, target in CASES:
        d = X.closed_loop_design(h, **design)
        n = min(len(d["time"]), int(round(length / h)) + 1)
        d = {k: v[:n] for k, v in d.items()}
        log = run_closed_loop(d, plant, mode=0, noise=0.002, seed=1)
        load0 = os.getloadavg()[0]
        c0, w0 = time.process_time(), time.perf_counter()
        fit = I.identify(log, budget=args.budget)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        load1 = os.getloadavg()[0]
        err = {k: 100 * (fit.params[k] / true[k] - 1) for k in I.FRICTION + ("J",)}
        worst = max(err, key=lambda k: abs(err[k]))
        print(f"{name}: {len(log['time'])} samples; wall {wall:.1f} s (target {target:g} s), CPU {cpu:.1f} s, "
              f"load average {load0:.1f} -> {load1:.1f}; {fit.stages[-1][2]}; {fit.simulations} window simulations; "
              f"largest parameter error {worst} {err[worst]:+.2f} %, T_offset {fit.params['T_offset']:+.4f} "
              f"(true -0.02); problems: {fit.problems or 'none'}")
        print("    " + ", ".join(f"{k} {v:+.2f} %" for k, v in err.items()))


if __name__ == "__main__":
    main()
