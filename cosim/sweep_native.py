"""The sweep's native engine: each worker thread keeps one `frictionfmu-sim batch` process (the
Rust master of sim/, on the `fmi` crate) and hands it the runs of a task as JSON lines; the
process keeps one instance pair and resets it between runs, as sweep_worker.Pair does with fmpy,
and answers one line per run with the same metrics (cosim/sweep_worker.py `metrics`, to the last
bit).

The binary: $FRICTIONFMU_SIM, else target/release/frictionfmu-sim of this checkout (built by
`cargo build --release --bin frictionfmu-sim`). On a cluster it travels to the workers with the
FMUs (sweep_worker.ShipFMUs), so the workers need neither a Rust toolchain nor a shared disk.
"""

from __future__ import annotations

import json
import math
import os
import stat
import subprocess
import threading
from pathlib import Path

from .sweep_worker import resolve
from .fmu import DEFAULT_STEP

ROOT = Path(__file__).resolve().parents[1]
_LOCAL = threading.local()   # .procs: {(binary, plant, controller): BatchProcess} of this thread


def binary() -> Path | None:
    """The frictionfmu-sim to use, or None when it is not built."""
    given = os.environ.get("FRICTIONFMU_SIM")
    if given:
        return Path(given) if Path(given).is_file() else None
    built = ROOT / "target" / "release" / "frictionfmu-sim"
    return built if built.is_file() else None


def build(timeout: float = 3000) -> Path:
    """`cargo build --release --bin frictionfmu-sim` in this checkout (quick when up to date);
    the binary's path, or RuntimeError with cargo's last words."""
    env = {**os.environ, "CARGO_BUILD_JOBS": os.environ.get("CARGO_BUILD_JOBS", "1")}
    p = subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "frictionfmu-sim"], cwd=ROOT,
                       capture_output=True, text=True, env=env, timeout=timeout)
    built = ROOT / "target" / "release" / "frictionfmu-sim"
    if p.returncode != 0 or not built.is_file():
        raise RuntimeError(f"cargo build --release --bin frictionfmu-sim failed:\n{p.stderr[-3000:]}")
    return built


class BatchProcess:
    """One `frictionfmu-sim batch` child: a line in, a line out, per run."""

    def __init__(self, sim: str, plant_fmu: str, controller_fmu: str):
        self.args = [sim, "batch", "--plant", plant_fmu, "--controller", controller_fmu]
        self.proc = None

    def _start(self):
        self.proc = subprocess.Popen(self.args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, bufsize=1)

    def _ended(self) -> str:
        """Why the child is gone: its exit status and last words."""
        proc, self.proc = self.proc, None
        try:
            proc.stdin.close()
        except OSError:
            pass
        try:
            code = proc.wait(timeout=10)
            said = proc.stderr.read().strip()
        except subprocess.TimeoutExpired:
            proc.kill()
            code, said = proc.wait(), ""
        return f"frictionfmu-sim ended (exit status {code})" + (f": {said[-400:]}" if said else "")

    def run(self, line: dict) -> dict:
        """The result of one run; the child is restarted for the next run if it died."""
        if self.proc is None:
            self._start()
        try:
            self.proc.stdin.write(json.dumps(line) + "\n")
            self.proc.stdin.flush()
            answer = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            answer = ""
        if not answer:
            return {"status": "failed", "message": self._ended()}
        return json.loads(answer)

    def close(self):
        if self.proc is not None:
            self._ended()


def _process(sim: str, plant_fmu: str, controller_fmu: str) -> BatchProcess:
    procs = getattr(_LOCAL, "procs", None)
    if procs is None:
        procs = _LOCAL.procs = {}
    key = (sim, plant_fmu, controller_fmu)
    if key not in procs:
        procs[key] = BatchProcess(sim, plant_fmu, controller_fmu)
    return procs[key]


def run_line(job: dict, stop: float, du_chatter: float) -> dict:
    """A sweep job as a line of `frictionfmu-sim batch`: the same start values in the same
    order as sweep_worker.Pair.run sets them (mode first), the same step and load step."""
    step = float(job["ctrl"].get("sample_period", job.get("step", DEFAULT_STEP)))
    line = {"id": [job["draw"], job["mode"]], "stop": stop, "step": step, "plant": dict(job["plant"]),
            "ctrl": {"mode": job["mode"], **job["ctrl"]}, "du_chatter": du_chatter,
            "changes": [[float(when), name, float(value)] for when, name, value in job.get("steps", ())]}
    position = job.get("position_output", "q_meas")
    if position != "q":
        line["connect"] = [f"plant.{position}=ctrl.q"]
    return line


def _executable(path: str) -> str:
    mode = os.stat(path).st_mode
    if not mode & stat.S_IXUSR:
        os.chmod(path, mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


def run_batch_native(fmus: dict, jobs: list, stop: float, du_chatter: float = 1.0) -> list[dict]:
    """The Dask task of the native engine: rows as sweep_worker.run_batch returns them."""
    plant_fmu, controller_fmu = resolve(fmus["plant"]), resolve(fmus["ctrl"])
    sim = _executable(resolve(fmus["sim"]))
    proc = _process(sim, plant_fmu, controller_fmu)
    rows = []
    for job in jobs:
        r = proc.run(run_line(job, stop, du_chatter))
        row = {"draw": job["draw"], "mode": job["mode"], "status": r.get("status", "failed"),
               "message": str(r.get("message", ""))[:500], "wall": float(r.get("wall") or 0.0)}
        for k in ("rms_e", "max_e", "max_du", "chatter"):
            v = r.get(k)
            row[k] = math.nan if v is None else float(v)
        rows.append(row)
    return rows
