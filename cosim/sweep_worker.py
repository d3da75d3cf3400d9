"""What a sweep runs on a Dask worker with the fmpy engine (the reference; the native engine,
cosim/sweep_native.py, runs the same loop in frictionfmu-sim): one FMU pair per worker thread,
kept instantiated and reset between runs, and the closed loop of `cosim.closed_loop`
(Gauss-Seidel, the controller reads the plant's outputs of t_k, the plant then reads u) with only
the traces the metrics need.

Between runs each FMU gets fmi2Reset, then fmi2SetupExperiment, fmi2EnterInitializationMode,
the run's start values, fmi2ExitInitializationMode: the same calls in the same order as a fresh
`cosim.Slave`, so a run on a reused pair is bit for bit the run of a fresh one
(python_tests/test_sweep.py checks it against `closed_loop`). After a failed run the pair is
freed and the next run instantiates a new one, so an FMU left in an error state is never reused.

The FMUs reach the workers through `ShipFMUs`, a worker plugin that carries the archives' bytes:
every worker, including one that joins later, writes them to its local directory, so a cluster
on other machines needs no shared file system.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from fmpy.fmi1 import FMICallException

from .loop import changes_by_step, exchange
from .fmu import DEFAULT_STEP
from .metrics import peak, peak_du_after, rms

_SHIPPED: dict = {}          # sha256 -> local path of an FMU shipped by ShipFMUs (this process)
_LOCAL = threading.local()   # .pairs: {(plant path, controller path): Pair} of this thread


def sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # the worker side without distributed (tests of Pair alone)
    WorkerPlugin = object


class ShipFMUs(WorkerPlugin):
    """Worker plugin: {sha256: (file name, bytes)} written once into each worker's directory."""

    def __init__(self, files: dict):
        self.files = files
        self.name = "cosim-fmus-" + hashlib.sha256("".join(sorted(files)).encode()).hexdigest()[:16]

    def setup(self, worker=None):
        root = Path(getattr(worker, "local_directory", None) or tempfile.mkdtemp(prefix="cosim-sweep-"))
        for digest, (name, data) in self.files.items():
            folder = root / "cosim-fmus" / digest[:16]
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / name
            if not path.is_file() or sha256(path) != digest:
                tmp = path.with_suffix(".part")
                tmp.write_bytes(data)
                tmp.replace(path)
            _SHIPPED[digest] = str(path)


def resolve(fmu) -> str:
    """(path, sha256) -> a local path of that FMU: the shipped copy, else the path itself if it
    holds the same archive (a worker on the submitting machine without the plugin)."""
    path, digest = fmu
    if digest in _SHIPPED:
        return _SHIPPED[digest]
    if Path(path).is_file() and sha256(path) == digest:
        _SHIPPED[digest] = str(path)
        return str(path)
    raise RuntimeError(f"{Path(path).name} (sha256 {digest[:12]}) is not on this worker: "
                       "was the ShipFMUs plugin registered?")


class Pair:
    """A plant and a controller instance, reset and re-initialised for each run."""

    def __init__(self, plant_fmu: str, controller_fmu: str):
        from .fmu import Slave
        self.plant = Slave(plant_fmu, "plant")
        try:
            self.ctrl = Slave(controller_fmu, "controller")
        except BaseException:
            self.plant.free()
            raise
        self.runs = 0

    def free(self) -> None:
        for s in (self.plant, self.ctrl):
            try:
                s.free()
            except Exception:
                pass

    def _initialise(self, slave, values: dict, stop: float) -> None:
        slave.log.clear()
        slave.reset()
        slave.setupExperiment(startTime=0.0, stopTime=stop)
        slave.enterInitializationMode()
        slave.set_values(values)
        slave.exitInitializationMode()

    def run(self, mode: int, plant_values: dict, ctrl_values: dict, stop: float, step: float,
            steps=(), position_output: str = "q_meas", du_chatter: float = 1.0):
        """One closed loop 0..stop at `step` (cosim.loop.exchange, Gauss-Seidel); returns
        (time, e, u) as numpy arrays. `steps`: [(time, "plant.NAME", value)] set on the plant's
        input at the first t_k >= time (none after the last point)."""
        self.runs += 1
        self._initialise(self.plant, plant_values, stop)
        self._initialise(self.ctrl, {"mode": mode, **ctrl_values}, stop)
        n = int(np.floor(stop / step + 1e-9))
        points = np.arange(n + 1) * step
        changes: dict = {}
        for when, name, value in steps:
            if when - 1e-9 * max(1.0, abs(when)) <= points[-1]:
                changes.setdefault(when, {})[name] = value
        slaves = {"plant": self.plant, "ctrl": self.ctrl}
        traces, _ = exchange(self.plant, self.ctrl, points, np.full(n, step), "gauss-seidel", ["q", "q_meas", "qdot"], ["u", "q_d"],
                             position_output, changes_by_step(changes, points, slaves))
        return points, traces["ctrl.q_d"] - traces["plant.q"], traces["ctrl.u"]

    def messages(self, min_status: int = 1) -> list[str]:
        return [f"{who}: {text}" for who, s in (("plant", self.plant), ("ctrl", self.ctrl))
                for status, _, text in s.messages if status >= min_status]


def _pair(plant_fmu: str, controller_fmu: str) -> Pair:
    pairs = getattr(_LOCAL, "pairs", None)
    if pairs is None:
        pairs = _LOCAL.pairs = {}
    key = (plant_fmu, controller_fmu)
    if key not in pairs:
        pairs[key] = Pair(plant_fmu, controller_fmu)
    return pairs[key]


def _drop_pair(plant_fmu: str, controller_fmu: str) -> None:
    pair = getattr(_LOCAL, "pairs", {}).pop((plant_fmu, controller_fmu), None)
    if pair is not None:
        pair.free()


def metrics(t, e, u, du_chatter: float) -> dict:
    """rms_e, max_e: RMS and peak of q_d - q over the run; max_du: the largest change of u per
    sample after 1 s; chatter: the fraction of the samples after 1 s whose change exceeds
    du_chatter (a load step is one such sample, a chattering loop most of them)."""
    late = np.abs(np.diff(u))[t[1:] > 1.0]
    return {"rms_e": rms(e), "max_e": peak(e), "max_du": peak_du_after(t, u, 1.0),
            "chatter": float(np.mean(late > du_chatter)) if late.size else 0.0}


def run_one(plant_fmu: str, controller_fmu: str, job: dict, stop: float, du_chatter: float) -> dict:
    """One (draw, mode): {"draw", "mode", "status", "message", metrics, "wall"}. Never raises for
    a failure of the run itself (a refused parameter, an FMU error, a non-finite trace)."""
    t0 = time.perf_counter()
    row = {"draw": job["draw"], "mode": job["mode"], "status": "ok", "message": "",
           "rms_e": math.nan, "max_e": math.nan, "max_du": math.nan, "chatter": math.nan}
    pair = None
    try:
        pair = _pair(plant_fmu, controller_fmu)
        step = float(job["ctrl"].get("sample_period", job.get("step", DEFAULT_STEP)))
        t, e, u = pair.run(job["mode"], job["plant"], job["ctrl"], stop, step, job.get("steps", ()),
                           job.get("position_output", "q_meas"))
        row.update(metrics(t, e, u, du_chatter))
        if not (np.all(np.isfinite(e)) and np.all(np.isfinite(u))):
            row["status"] = "failed"
            row["message"] = "non-finite e or u in the trace"
            _drop_pair(plant_fmu, controller_fmu)
        else:
            row["message"] = "; ".join(dict.fromkeys(pair.messages()))[:500]
    except (FMICallException, ValueError, KeyError, OSError, RuntimeError, ArithmeticError) as exc:
        said = "; ".join(dict.fromkeys(pair.messages())) if pair is not None else ""
        row["status"] = "failed"
        row["message"] = (f"{type(exc).__name__}: {exc}" + (f" ({said})" if said else ""))[:500]
        _drop_pair(plant_fmu, controller_fmu)
    row["wall"] = time.perf_counter() - t0
    return row


def run_batch(fmus: dict, jobs: list, stop: float, du_chatter: float = 1.0) -> list[dict]:
    """The Dask task: the runs of `jobs` on this thread's pair, one result row each."""
    plant_fmu, controller_fmu = resolve(fmus["plant"]), resolve(fmus["ctrl"])
    return [run_one(plant_fmu, controller_fmu, job, stop, du_chatter) for job in jobs]
