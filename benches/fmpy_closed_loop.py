"""fmpy closed loop (20 s at 4 ms) over our two FMUs against the same loop over the
inert FMUs (the same variables and glue, computing nothing): the floor set by fmpy's
own call overhead. Run after packaging: `.venv/bin/python benches/fmpy_closed_loop.py`."""

import time
from pathlib import Path

from cosim import closed_loop
from cosim.fmu import DEFAULT_STEP

ROOT = Path(__file__).resolve().parents[1]
PAIRS = {
    "ours": (ROOT / "dist" / "LuGreBallScrew.fmu", ROOT / "dist" / "FrictionController.fmu"),
    "inert": (ROOT / "dist" / "bench" / "InertPlant.fmu", ROOT / "dist" / "bench" / "InertController.fmu"),
}


def best_of(pair, rounds=7):
    plant, controller = PAIRS[pair]
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        closed_loop(stop=20.0, step=DEFAULT_STEP, mode=2, plant_fmu=plant, controller_fmu=controller)
        times.append(time.perf_counter() - start)
    times.sort()
    return times[0], times[len(times) // 2]


def main():
    best_of("ours", 1)  # warm-up: extraction and loading
    best_of("inert", 1)
    ours = best_of("ours")
    inert = best_of("inert")
    print("fmpy closed loop, 20 s at 4 ms (5000 steps), SOB+RFNR, Gauss-Seidel, best / median of 7:")
    print(f"  our FMUs:   {ours[0]:.3f} s / {ours[1]:.3f} s  ({ours[0] / 5000 * 1e6:.1f} us per step)")
    print(f"  inert FMUs: {inert[0]:.3f} s / {inert[1]:.3f} s  ({inert[0] / 5000 * 1e6:.1f} us per step)")
    print(f"  ratio ours / inert: {ours[0] / inert[0]:.3f} (best), {ours[1] / inert[1]:.3f} (median)")


if __name__ == "__main__":
    main()
