"""Throughput of `python -m cosim sweep` (issue 12, part 2): a benchmark that prints figures, not
a test. Every run is 20 s at a 4 ms step (the default spec without its sample-period dimension,
so the controller keeps sample_period = 4 ms), SOB+RFNR.

  1. serial, in this process: the worker's loop (cosim.sweep_worker.Pair) with no Dask at all,
     the ceiling of one core;
  2. runs/s on a LocalCluster of 1 worker and of 2 workers, after the cluster start, and the
     ratio (the issue asks >= 1.7x on a 2-core machine);
  3. the wall time of `python -m cosim sweep` for 1,000 runs with one worker per core, as a user
     types it: interpreter, cluster start, runs, results and summary (no figures); the issue asks
     <= 90 s.

Run: `python benches/sweep_throughput.py [--runs-rate N] [--runs-total N]`. Other processes on
the machine share the cores: the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cosim import spec as SP
from cosim import sweep as SW
from cosim.loop import CONTROLLER_FMU, PLANT_FMU
from cosim.sweep_worker import Pair, metrics

ROOT = Path(__file__).resolve().parents[1]


def bench_spec() -> dict:
    spec = SP.default_spec()
    spec["parameters"] = [p for p in spec["parameters"] if p["name"] != "ctrl.sample_period"]
    return spec


def serial_rate(n: int) -> float:
    checked = SP.check_spec(bench_spec(), PLANT_FMU, CONTROLLER_FMU)
    draws = SP.draws(checked, n, seed=1, stop=20.0)
    pair = Pair(str(PLANT_FMU), str(CONTROLLER_FMU))
    try:
        pair.run(2, {}, {}, 0.1, 0.004)
        t0 = time.perf_counter()
        for d in draws:
            t, e, u = pair.run(2, d.plant, d.ctrl, 20.0, 0.004, d.steps)
            metrics(t, e, u, 1.0)
        return n / (time.perf_counter() - t0)
    finally:
        pair.free()


def cluster_rate(workers: int, n: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        r = SW.sweep(n, Path(tmp) / "s", modes=(2,), spec=bench_spec(), seed=1, stop=20.0, workers=workers,
                     figures=False, progress=None, log=open(os.devnull, "w"))
    return r


def end_to_end(n: int) -> tuple[float, str]:
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.json"
        spec.write_text(json.dumps(bench_spec()))
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "cosim", "sweep", "--runs", str(n), "--modes", "2", "--stop", "20",
                            "--spec", str(spec), "--out", str(Path(tmp) / "s"), "--no-figures", "--seed", "2"],
                           cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(p.stderr)
    line = next((ln for ln in p.stderr.splitlines() if ln.startswith("sweep: ")), "")
    return wall, line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs-rate", type=int, default=200, help="runs per rate measurement (default 200)")
    ap.add_argument("--runs-total", type=int, default=1000, help="runs of the end-to-end sweep (default 1000)")
    a = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    s = serial_rate(min(a.runs_rate, 100))
    print(f"serial, no Dask (one core):      {s:6.2f} runs/s  ({1e6 / s / 5000:.1f} us per step)")
    rates = {}
    for w in (1, 2):
        r = cluster_rate(w, a.runs_rate)
        rates[w] = r["rate"]
        print(f"LocalCluster, {w} worker{'s' if w > 1 else ' '}:        {r['rate']:6.2f} runs/s  "
              f"({r['new']} runs, cluster start {r['cluster_start']:.1f} s, wall {r['wall']:.1f} s)")
    print(f"2 workers / 1 worker:            {rates[2] / rates[1]:6.2f}x  (issue: >= 1.7x)")
    wall, line = end_to_end(a.runs_total)
    print(f"python -m cosim sweep, {a.runs_total} runs of 20 s at 4 ms, {os.cpu_count()} workers: {wall:.1f} s "
          f"end to end (issue: <= 90 s)")
    m = re.search(r"cluster start ([\d.]+) s, then ([\d.]+) runs/s", line)
    if m:
        print(f"  of which cluster start {m.group(1)} s, then {m.group(2)} runs/s")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
