"""`python -m cosim sweep`: a seeded Monte Carlo robustness sweep on Dask.

The draws (cosim/spec.py) are a function of (spec, --runs, --seed, --stop); each (draw, mode)
is one closed loop of --stop seconds at the drawn controller sample period (the communication
step equals it), run on a Dask worker that keeps its FMU pair instantiated (cosim/sweep_worker.py).
By default a LocalCluster with one single-threaded worker process per core; with --scheduler
ADDRESS an existing cluster (the FMUs travel to its workers in a worker plugin).

Two engines run the same loop: "native" (the default when it is built) hands each Dask task's
runs to `frictionfmu-sim batch`, the Rust master of sim/ (cosim/sweep_native.py); "fmpy", the
reference, runs them in the worker with fmpy (cosim/sweep_worker.py). Both give every metric of
every run to the last bit (python_tests/test_native_sim.py).

Results go to DIR/results.parquet/, a Parquet dataset of parts appended as results come in (at
most one part a second; old parts are never rewritten), one row per (draw, mode): draw, mode,
status (ok / failed), message, rms_e, max_e, max_du, chatter, wall, then one column per drawn
dimension (and per scaled target, e.g. plant.T_c). `pandas.read_parquet("DIR/results.parquet")`
reads it as one table. A sweep stopped at any moment loses at most the last second of results.
DIR/sweep.json records the spec, seed, runs and stop; running the same command again resumes:
the (draw, mode) pairs already stored are not run again (a different spec, seed, runs or stop
in the same DIR is refused; other --modes or another --engine are fine). A run that fails (the
FMU refuses a parameter, an FMU error, a non-finite trace) is recorded with status failed and
its message; a task lost to the infrastructure (a worker killed too often, KilledWorker) is not
recorded, so the next resume runs it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from . import spec as SP

from .spec import ALL_MODES, success_mask  # noqa: E402,F401  (the spec judges the runs)

DEFAULT_MODES = (0, 1, 2)
ENGINES = ("native", "fmpy")
# Runs per Dask task: a native run takes ~3 ms, so its tasks carry more of them.
DEFAULT_BATCH = {"native": 25, "fmpy": 4}


class SweepError(RuntimeError):
    """A sweep that cannot start (a bad spec, an --out of another sweep)."""


# ---------------------------------------------------------------------------------- results

from .sweep_store import RESULT_COLUMNS, ResultStore, StoreError, read_results, rows_in  # noqa: E402,F401


# ---------------------------------------------------------------------------------- progress

class Progress:
    """A plain text progress bar on a stream: redrawn in place on a terminal, otherwise a line
    at every 10 % (and at the end)."""

    def __init__(self, total: int, done: int, stream=sys.stderr, width: int = 30):
        self.total, self.done, self.failed, self.new = total, done, 0, 0
        self.stream, self.width = stream, width
        self.t0 = time.monotonic()
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.last_draw = 0.0
        self.last_decile = -1
        self.draw(force=True)

    def update(self, ok: int, failed: int) -> None:
        self.done += ok + failed
        self.new += ok + failed
        self.failed += failed
        self.draw()

    def text(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * self.width))
        elapsed = time.monotonic() - self.t0
        rate = self.new / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        return (f"[{bar:<{self.width}}] {self.done}/{self.total} runs ({100 * frac:.0f} %), "
                f"{self.failed} failed, {rate:.1f} runs/s, ETA {eta}")

    def draw(self, force: bool = False) -> None:
        if self.stream is None:
            return
        now = time.monotonic()
        if self.tty:
            if force or now - self.last_draw > 0.2 or self.done == self.total:
                self.stream.write("\r" + self.text())
                self.stream.flush()
                self.last_draw = now
        else:
            decile = int(10 * self.done / self.total) if self.total else 10
            if force or decile > self.last_decile:
                self.stream.write(self.text() + "\n")
                self.stream.flush()
                self.last_decile = decile

    def close(self) -> None:
        if self.stream is not None and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------------------- the sweep

def _meta(raw_spec: dict, seed: int, runs: int, stop: float, digests: dict) -> dict:
    return {"format": 1, "spec": raw_spec, "seed": seed, "runs": runs, "stop": stop, "fmus": digests}


def _check_meta(directory: Path, meta: dict) -> None:
    path = directory / "sweep.json"
    results = directory / "results.parquet"
    if path.exists():
        old = json.loads(path.read_text())
        for key in ("spec", "seed", "runs", "stop", "fmus"):
            if old.get(key) != meta[key]:
                what = {"fmus": "the FMUs"}.get(key, f"the {key}")
                raise SweepError(f"{directory} holds a sweep with other {what.removeprefix('the ')}: "
                                 f"resume it with the same arguments, or use another --out")
    elif results.exists():
        raise SweepError(f"{results} exists without sweep.json: use another --out")
    directory.mkdir(parents=True, exist_ok=True)
    tmp = directory / ".sweep.json.tmp"
    tmp.write_text(json.dumps(meta, indent=2) + "\n")
    os.replace(tmp, path)


def _client(workers: int | None, scheduler: str | None):
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=40)
    return Client(cluster), cluster


def default_engine() -> str:
    """"native" when frictionfmu-sim is built, else "fmpy"."""
    from .sweep_native import binary
    return "native" if binary() is not None else "fmpy"


def sweep(runs: int, out, modes=DEFAULT_MODES, spec=None, seed: int = 0, stop: float = 20.0,
          workers: int | None = None, scheduler: str | None = None, batch: int | None = None,
          figures: bool = True, plant_fmu=None, controller_fmu=None, progress=sys.stderr, log=sys.stderr,
          engine: str | None = None) -> dict:
    """Runs (or resumes) a sweep; returns {"results": path, "done", "total", "failed", "lost", "new",
    "wall" (s, cluster start included), "cluster_start" (s: client, cluster and the FMU plugin),
    "rate" (new runs per second after the cluster start), "summary": markdown, "figures": [paths],
    "interrupted": bool, "engine", "store_bytes" (bytes of the parts written)}."""
    from .loop import CONTROLLER_FMU, PLANT_FMU
    from .sweep_native import binary, run_batch_native
    from .sweep_worker import ShipFMUs, run_batch, sha256
    engine = engine or default_engine()
    if engine not in ENGINES:
        raise SweepError(f"--engine: use native or fmpy, not {engine!r}")
    sim = binary() if engine == "native" else None
    if engine == "native" and sim is None:
        raise SweepError("--engine native: frictionfmu-sim is not built (cargo build --release --bin "
                         "frictionfmu-sim, or set FRICTIONFMU_SIM)")
    batch = batch or DEFAULT_BATCH[engine]
    plant_fmu = Path(plant_fmu or PLANT_FMU)
    controller_fmu = Path(controller_fmu or CONTROLLER_FMU)
    raw = SP.default_spec() if spec is None else spec
    checked = SP.check_spec(raw, plant_fmu, controller_fmu)
    if runs < 1:
        raise SweepError("--runs must be >= 1")
    bad = [m for m in modes if m not in ALL_MODES]
    if bad or not modes:
        raise SweepError(f"--modes: use 0..5, not {bad or 'nothing'}")
    out = Path(out)
    digests = {"plant": sha256(plant_fmu), "ctrl": sha256(controller_fmu)}
    meta = _meta(raw, seed, runs, stop, digests)
    _check_meta(out, meta)
    draws = SP.draws(checked, runs, seed, stop)
    try:
        store = ResultStore(out, checked.columns(), checked.integer_columns())
    except StoreError as exc:
        raise SweepError(str(exc)) from None
    todo = [(d, m) for d in draws for m in modes if (d.index, m) not in store.rows]
    total = runs * len(modes)
    done_before = sum(1 for d in range(runs) for m in modes if (d, m) in store.rows)
    if done_before:
        print(f"resuming {out}: {done_before} of {total} runs already in results.parquet", file=log)
    print(f"engine: {engine}" + (f" ({sim})" if sim else ""), file=log)
    token = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()[:12]
    batches = [todo[i:i + batch] for i in range(0, len(todo), max(1, batch))]
    t0 = time.perf_counter()
    lost, new, interrupted, started = [], 0, False, None
    fmus = {"plant": (str(plant_fmu), digests["plant"]), "ctrl": (str(controller_fmu), digests["ctrl"])}
    shipped = {digests["plant"]: (plant_fmu.name, plant_fmu.read_bytes()),
               digests["ctrl"]: (controller_fmu.name, controller_fmu.read_bytes())}
    task = run_batch
    if sim is not None:
        fmus["sim"] = (str(sim), sha256(sim))
        shipped[fmus["sim"][1]] = (sim.name, sim.read_bytes())
        task = run_batch_native
    du_chatter = checked.success["du_chatter"]

    def job(d, m):
        return {"draw": d.index, "mode": m, "plant": d.plant, "ctrl": d.ctrl, "steps": d.steps,
                "position_output": checked.position_output}

    if batches:
        from distributed import as_completed
        client, cluster = _client(workers, scheduler)
        bar = Progress(total, done_before, progress)
        try:
            plugin = ShipFMUs(shipped)
            client.register_plugin(plugin, name=plugin.name)
            started = time.perf_counter()
            window = lambda: 4 * max(1, sum(client.nthreads().values())) + 2  # noqa: E731
            limit, limit_at = window(), time.monotonic()
            pending = iter(enumerate(batches))
            ac = as_completed()
            by_future = {}

            def submit_more():
                for _ in range(max(0, limit - ac.count())):
                    nxt = next(pending, None)
                    if nxt is None:
                        return
                    i, b = nxt
                    f = client.submit(task, fmus, [job(d, m) for d, m in b], stop, du_chatter,
                                      key=f"cosim-sweep-{token}-{engine}-{i}", retries=0)
                    by_future[f.key] = (f, b)
                    ac.add(f)

            submit_more()
            for f in ac:
                _, b = by_future.pop(f.key)
                if f.status == "finished":
                    rows = f.result()
                    draws_by_index = {d.index: d for d, _ in b}
                    ok = failed = 0
                    for row in rows:
                        row.update(draws_by_index[row["draw"]].columns)
                        if store.add(row):
                            new += 1
                            ok += row["status"] == "ok"
                            failed += row["status"] != "ok"
                    bar.update(ok, failed)
                    store.flush()
                else:
                    exc = f.exception() if f.status == "error" else f.status
                    lost += [(d.index, m) for d, m in b]
                    print(f"\nlost {len(b)} runs to the cluster ({type(exc).__name__}: {exc}); "
                          "they are not recorded: run the same command again to resume", file=log)
                f.release()
                if time.monotonic() - limit_at > 2.0:
                    limit, limit_at = window(), time.monotonic()
                submit_more()
        except KeyboardInterrupt:
            interrupted = True
        finally:
            store.flush(force=True)
            bar.close()
            try:
                client.close(timeout=10)
                if cluster is not None:
                    cluster.close(timeout=10)
            except Exception:
                pass
    store.flush(force=True)
    wall = time.perf_counter() - t0
    result = {"results": store.path, "new": new, "lost": lost, "wall": wall, "interrupted": interrupted,
              "engine": engine, "store_bytes": store.bytes_written,
              "cluster_start": (started - t0) if started else 0.0,
              "rate": new / (time.perf_counter() - started) if started and new else 0.0,
              "done": sum(1 for d in range(runs) for m in modes if (d, m) in store.rows), "total": total}
    if interrupted:
        print(f"interrupted: {result['done']} of {total} runs in {store.path}; run the same command again "
              "to resume", file=log)
        return result
    res = read_results(out)
    result["failed"] = int(np.sum(res["status"] != "ok"))
    result["summary"] = summary_markdown(res, checked, modes, runs, seed, stop)
    (out / "summary.md").write_text(result["summary"])
    result["figures"] = []
    if figures:
        from .sweep_figures import write_sweep_figures
        result["figures"] = write_sweep_figures(res, checked, modes, out)
    return result


def summary_markdown(res: dict, checked: SP.Spec, modes, runs: int, seed: int, stop: float) -> str:
    s = checked.success
    good = success_mask(res, s)
    lines = [f"Monte Carlo sweep: {runs} draws ({checked.sampling}, seed {seed}) x modes "
             f"{', '.join(ALL_MODES[m] for m in modes)}, {stop:g} s each. Success: the run finished, "
             f"RMS(q_d - q) < {s['rms_e_max']:g} rad, and at most {s['chatter_fraction_max']:g} of the samples "
             f"after 1 s change u by more than {s['du_chatter']:g} N.m (chattering).", "",
             "| mode | runs | failed | chattering | success rate | chatter rate | median RMS e [rad] "
             "| 90 % RMS e [rad] | median max abs(du) [N.m] | worst max abs(du) [N.m] |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in modes:
        sel = res["mode"] == m
        ok = sel & (res["status"] == "ok")
        n = int(sel.sum())
        with np.errstate(invalid="ignore"):
            chat = int(np.sum(ok & (res["chatter"] > s["chatter_fraction_max"])))
        e = res["rms_e"][ok]
        du = res["max_du"][ok]
        med = f"{np.median(e):.2e}" if e.size else "-"
        p90 = f"{np.percentile(e, 90):.2e}" if e.size else "-"
        mdu = f"{np.median(du):.2e}" if du.size else "-"
        wdu = f"{np.max(du):.2e}" if du.size else "-"
        rate = f"{100 * np.sum(good & sel) / n:.1f} %" if n else "-"
        chat_rate = f"{100 * chat / n:.1f} %" if n else "-"
        lines.append(f"| {ALL_MODES[m]} | {n} | {n - int(ok.sum())} | {chat} | {rate} | {chat_rate} | {med} | {p90} "
                     f"| {mdu} | {wdu} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------- command line

def _modes(text):
    try:
        modes = tuple(dict.fromkeys(int(x) for x in str(text).split(",") if x.strip()))
    except ValueError:
        raise argparse.ArgumentTypeError(f"modes are a comma-separated list of 0..5, not {text!r}") from None
    if not modes or any(m not in ALL_MODES for m in modes):
        raise argparse.ArgumentTypeError(f"modes are a comma-separated list of 0..5, not {text!r}")
    return modes


def _count(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, not {text}")
    return value


def add_parser(sub) -> None:
    w = sub.add_parser("sweep", help="Monte Carlo robustness sweep on Dask: results.parquet, summary, figures",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("--runs", type=_count, default=100, help="parameter draws (default 100)")
    w.add_argument("--modes", type=_modes, default=DEFAULT_MODES, help="controller modes, comma-separated "
                   "(default 0,1,2); every draw runs with each")
    w.add_argument("--workers", type=_count, default=None, help="LocalCluster workers (default: one per core)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="use the Dask cluster of this scheduler "
                   "(e.g. tcp://10.0.0.5:8786) instead of a LocalCluster")
    w.add_argument("--spec", type=Path, help="JSON spec of the parameter distributions (default: the "
                   "built-in one, see --print-spec and docs/robustness.md)")
    w.add_argument("--print-spec", action="store_true", help="print the default spec as JSON and exit")
    w.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    w.add_argument("--stop", type=float, default=20.0, help="run length [s] (default 20, one reference period)")
    w.add_argument("--out", type=Path, default=Path("results/sweep"), help="output directory (default results/sweep)")
    w.add_argument("--batch", type=_count, default=None, help="runs per Dask task (default 25 native, 4 fmpy)")
    w.add_argument("--engine", choices=ENGINES, default=None, help="native: the Rust master frictionfmu-sim "
                   "(the default when built); fmpy: the Python reference")
    w.add_argument("--no-figures", action="store_true", help="skip the PNG figures")


def cmd(args, parser) -> int:
    if args.print_spec:
        print(json.dumps(SP.default_spec(), indent=2))
        return 0
    from .loop import require_fmus as _check_fmus
    from .loop import CONTROLLER_FMU, PLANT_FMU
    _check_fmus(parser, PLANT_FMU, CONTROLLER_FMU)
    if not (args.stop > 0 and math.isfinite(args.stop)):
        parser.error("--stop must be > 0")
    try:
        raw = SP.load_spec(args.spec) if args.spec else None
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
        try:
            result = sweep(args.runs, args.out, modes=args.modes, spec=raw, seed=args.seed, stop=args.stop,
                           workers=args.workers, scheduler=args.scheduler, batch=args.batch,
                           figures=not args.no_figures, engine=args.engine)
        finally:
            signal.signal(signal.SIGTERM, previous)
    except (SP.SpecError, SweepError) as exc:
        parser.error(str(exc))
    if result["interrupted"]:
        return 130
    print(result["summary"], end="")
    lost = len(result["lost"])
    print(f"sweep: {result['new']} runs in {result['wall']:.1f} s (cluster start {result['cluster_start']:.1f} s, "
          f"then {result['rate']:.1f} runs/s), {result['done']} of {result['total']} in {result['results']}" + (f"; {lost} lost to the cluster: run again to resume" if lost else ""),
          file=sys.stderr)
    for p in result["figures"]:
        print(f"figure: {p}", file=sys.stderr)
    return 0 if not lost else 1


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt
