"""Throughput of `python -m cosim sweep` with both engines (issues 12 and 20): a benchmark that
prints figures, not a test. Every run is 20 s at a 4 ms step (the default spec without its
sample-period dimension, so the controller keeps sample_period = 4 ms), SOB+RFNR.

  1. serial, one core, no Dask: each engine's worker loop in this process (fmpy:
     cosim.sweep_worker.Pair; native: one `frictionfmu-sim batch` child), runs/s and the ratio;
  2. runs/s per worker on a LocalCluster of 1 and of 2 workers, after the cluster start, for
     each engine side by side;
  3. the wall time of `python -m cosim sweep` as a user types it (interpreter, cluster start,
     runs, results and summary, no figures), one worker per core, for --totals runs (default
     1,000 and 10,000; the fmpy engine only for totals <= --fmpy-total-max), and the bytes the
     results store wrote per row;
  4. with --compare N: N draws of the default spec x modes 0-2 through both engines' workers,
     every metric compared (the issue: equal to <= 1e-12 relative).

Run: `python benches/sweep_throughput.py [--engine native,fmpy] [--runs-rate N] [--totals 1000,10000]
[--compare 100]`. Other processes on the machine share the cores: the load average is printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cosim import spec as SP
from cosim import sweep as SW
from cosim.fmu import DEFAULT_STEP
from cosim.loop import CONTROLLER_FMU, PLANT_FMU
from cosim.sweep_native import BatchProcess, binary, run_batch_native, run_line
from cosim.sweep_worker import Pair, metrics, run_batch, sha256

ROOT = Path(__file__).resolve().parents[1]


def bench_spec() -> dict:
    spec = SP.default_spec()
    spec["parameters"] = [p for p in spec["parameters"] if p["name"] != "ctrl.sample_period"]
    return spec


def jobs_of(spec: dict, runs: int, modes, seed: int = 1) -> tuple[list, float]:
    checked = SP.check_spec(spec, PLANT_FMU, CONTROLLER_FMU)
    draws = SP.draws(checked, runs, seed=seed, stop=20.0)
    jobs = [{"draw": d.index, "mode": m, "plant": d.plant, "ctrl": d.ctrl, "steps": d.steps,
             "position_output": checked.position_output} for d in draws for m in modes]
    return jobs, checked.success["du_chatter"]


def _cpu_seconds(pid: int) -> float:
    """utime + stime of a process (Linux /proc), s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def serial_rate(engine: str, n: int) -> tuple[float, float]:
    """(runs per wall second, runs per CPU second): on a loaded machine the second is what one
    free core would do (the native engine's CPU time counts its child and this process)."""
    jobs, du = jobs_of(bench_spec(), n, (2,))
    if engine == "fmpy":
        pair = Pair(str(PLANT_FMU), str(CONTROLLER_FMU))
        try:
            pair.run(2, {}, {}, 0.1, DEFAULT_STEP)
            t0, c0 = time.perf_counter(), time.process_time()
            for j in jobs:
                t, e, u = pair.run(2, j["plant"], j["ctrl"], 20.0, DEFAULT_STEP, j["steps"], j["position_output"])
                metrics(t, e, u, du)
            return n / (time.perf_counter() - t0), n / (time.process_time() - c0)
        finally:
            pair.free()
    proc = BatchProcess(str(binary()), str(PLANT_FMU), str(CONTROLLER_FMU))
    try:
        proc.run(run_line({**jobs[0], "ctrl": {}}, 0.1, du))
        pid = proc.proc.pid
        t0, c0, k0 = time.perf_counter(), time.process_time(), _cpu_seconds(pid)
        for j in jobs:
            r = proc.run(run_line(j, 20.0, du))
            assert r["status"] == "ok", r
        cpu = time.process_time() - c0 + _cpu_seconds(pid) - k0
        return n / (time.perf_counter() - t0), n / cpu
    finally:
        proc.close()


def cluster_rate(engine: str, workers: int, n: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        return SW.sweep(n, Path(tmp) / "s", modes=(2,), spec=bench_spec(), seed=1, stop=20.0, workers=workers,
                        figures=False, progress=None, log=open(os.devnull, "w"), engine=engine)


def end_to_end(engine: str, n: int) -> tuple[float, str, int]:
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.json"
        spec.write_text(json.dumps(bench_spec()))
        out = Path(tmp) / "s"
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "cosim", "sweep", "--runs", str(n), "--modes", "2", "--stop", "20",
                            "--spec", str(spec), "--out", str(out), "--no-figures", "--seed", "2",
                            "--engine", engine], cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            raise SystemExit(p.stderr)
        stored = sum(f.stat().st_size for f in (out / "results.parquet").glob("part-*.parquet"))
    line = next((ln for ln in p.stderr.splitlines() if ln.startswith("sweep: ")), "")
    return wall, line, stored


def compare(n: int) -> None:
    jobs, du = jobs_of(SP.default_spec(), n, (0, 1, 2), seed=0)
    fmus = {"plant": (str(PLANT_FMU), sha256(PLANT_FMU)), "ctrl": (str(CONTROLLER_FMU), sha256(CONTROLLER_FMU)),
            "sim": (str(binary()), sha256(binary()))}
    t0 = time.perf_counter()
    native = run_batch_native(fmus, jobs, 20.0, du)
    t1 = time.perf_counter()
    ref = run_batch(fmus, jobs, 20.0, du)
    t2 = time.perf_counter()
    worst, identical, status_differs = 0.0, 0, 0
    for a, b in zip(native, ref):
        status_differs += a["status"] != b["status"]
        same = True
        for k in ("rms_e", "max_e", "max_du", "chatter"):
            x, y = a[k], b[k]
            if math.isnan(x) and math.isnan(y):
                continue
            if x != y:
                same = False
                worst = max(worst, abs(x - y) / max(abs(y), 1e-300))
        identical += same
    print(f"default spec, {n} draws x modes 0-2 = {len(jobs)} runs of 20 s (serial: native {t1 - t0:.1f} s, "
          f"fmpy {t2 - t1:.1f} s): {identical} runs with all four metrics identical, largest relative "
          f"difference {worst:.1e}, {status_differs} statuses differ, "
          f"{sum(r['status'] == 'ok' for r in ref)} ok / {sum(r['status'] != 'ok' for r in ref)} failed")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", default="native,fmpy", help="engines, comma-separated (default native,fmpy)")
    ap.add_argument("--runs-rate", type=int, default=200, help="runs per rate measurement (default 200)")
    ap.add_argument("--totals", default="1000,10000", help="end-to-end sweep sizes (default 1000,10000)")
    ap.add_argument("--fmpy-total-max", type=int, default=1000, help="largest end-to-end sweep run with fmpy")
    ap.add_argument("--compare", type=int, default=0, help="draws of the default spec to compare the engines on")
    a = ap.parse_args()
    engines = [e for e in a.engine.split(",") if e]
    if "native" in engines and binary() is None:
        raise SystemExit("frictionfmu-sim is not built: cargo build --release --bin frictionfmu-sim")
    print(f"cores: {os.cpu_count()}, load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    serial = {e: serial_rate(e, a.runs_rate if e == "native" else min(a.runs_rate, 100)) for e in engines}
    for e, (wall, cpu) in serial.items():
        print(f"serial, no Dask, one core, {e:6s}: {wall:7.1f} runs/s wall, {cpu:7.1f} runs per CPU second "
              f"({1e6 / cpu / 5000:.2f} us CPU per loop step)")
    if len(serial) == 2:
        print(f"  native / fmpy per core: {serial['native'][0] / serial['fmpy'][0]:.1f}x wall, "
              f"{serial['native'][1] / serial['fmpy'][1]:.1f}x CPU time  (issue: >= 10x)")
    print("LocalCluster, runs/s per worker after the cluster start:")
    print("  workers " + "".join(f"{e:>22s}" for e in engines))
    per = {}
    for w in (1, 2):
        cells = []
        for e in engines:
            r = cluster_rate(e, w, a.runs_rate * (5 if e == "native" else 1))
            per[(e, w)] = r["rate"] / w
            cells.append(f"{r['rate'] / w:9.1f} ({r['new']} runs)")
        print(f"  {w:7d} " + "".join(f"{c:>22s}" for c in cells))
    if len(engines) == 2:
        print(f"  native / fmpy per worker, 2 workers: {per[('native', 2)] / per[('fmpy', 2)]:.1f}x")
    for n in (int(x) for x in a.totals.split(",") if x):
        for e in engines:
            if e == "fmpy" and n > a.fmpy_total_max:
                continue
            wall, line, stored = end_to_end(e, n)
            target = {1000: " (issue, native: <= 8 s)", 10000: " (issue, native: <= 60 s)"}.get(n, "") if e == "native" else ""
            print(f"python -m cosim sweep --engine {e}, {n} runs of 20 s, {os.cpu_count()} workers: {wall:.1f} s end to "
                  f"end{target}; store {stored / n:.1f} bytes per row")
            m = re.search(r"cluster start ([\d.]+) s, then ([\d.]+) runs/s", line)
            if m:
                print(f"  of which cluster start {m.group(1)} s, then {m.group(2)} runs/s")
    if a.compare:
        compare(a.compare)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
