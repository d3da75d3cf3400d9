"""`python -m cosim sweep` (issue 12, parts 1 and 3; issue 20): the spec and its draws, the worker's
reused FMU pair against a fresh closed loop, failed runs recorded, the command on a LocalCluster,
and the faults on a real `dask scheduler` + `dask worker` processes on the loopback address: a
worker killed mid-sweep, a sweep killed and resumed, each with both engines (native:
frictionfmu-sim, fmpy); the append-only results store. Few, short runs: a few minutes in all."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="the sweep needs the 'sweep' extra: dask, distributed, pyarrow")
pytest.importorskip("pyarrow", reason="the sweep needs the 'sweep' extra: dask, distributed, pyarrow")

from cosim import spec as SP  # noqa: E402
from cosim import sweep as SW  # noqa: E402
from cosim.fmu import DEFAULT_STEP  # noqa: E402
from cosim.loop import CONTROLLER_FMU, PLANT_FMU, ROOT, closed_loop  # noqa: E402
from cosim.metrics import tracking_error  # noqa: E402
from cosim.sweep_native import binary as native_binary  # noqa: E402
from cosim.sweep_native import build as build_native  # noqa: E402
from cosim.sweep_store import ResultStore, parts, rows_in  # noqa: E402
from cosim.sweep_worker import Pair, run_batch, sha256  # noqa: E402

LOOPBACK = "127.0.0.1"
DASK = Path(sys.executable).with_name("dask")
FMUS = {"plant": (str(PLANT_FMU), None), "ctrl": (str(CONTROLLER_FMU), None)}


ENGINES = ["native", "fmpy"]


@pytest.fixture(scope="module", autouse=True)
def fmus_built():
    for p in (PLANT_FMU, CONTROLLER_FMU):
        if not p.is_file():
            pytest.fail(f"{p} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)
    FMUS["plant"] = (str(PLANT_FMU), sha256(PLANT_FMU))
    FMUS["ctrl"] = (str(CONTROLLER_FMU), sha256(CONTROLLER_FMU))
    try:
        build_native()   # quick when up to date; the native engine's tests need the current binary
    except RuntimeError as exc:
        pytest.fail(str(exc), pytrace=False)
    assert native_binary() is not None


def cosim(*args, timeout=180, **kw):
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, **kw)


def checked(raw=None):
    return SP.check_spec(SP.default_spec() if raw is None else raw, PLANT_FMU, CONTROLLER_FMU)


# ---- the spec and the draws ---------------------------------------------------------------

def test_default_spec_spans_the_issue_and_names_its_columns():
    s = checked()
    cols = s.columns()
    for c in ["friction_scale", *SP.FRICTION, "plant.J", "plant.qdot_s", "plant.stribeck_exponent",
              "plant.encoder_counts", "ctrl.sample_period", "ctrl.velocity_source", "ctrl.computation_delay",
              "plant.T_load", "load_time"]:
        assert c in cols
    assert s.integer_columns() == {"plant.encoder_counts", "ctrl.computation_delay", "ctrl.velocity_source"}
    # --print-spec prints exactly the default, and it checks
    p = cosim("sweep", "--print-spec")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout) == SP.default_spec()


def _dim(raw, name):
    """The dimension of a raw spec with this name (the default spec's order may change)."""
    return next(p for p in raw["parameters"] if p["name"] == name)


def test_the_controller_is_told_the_drawn_encoder():
    for d in SP.draws(checked(), 40, seed=3, stop=20.0):
        assert d.ctrl["q_encoder_counts"] == d.plant["encoder_counts"] == d.columns["plant.encoder_counts"]


@pytest.mark.parametrize("change, words", [
    (lambda r: r["parameters"].append({"name": "plant.nope", "dist": "uniform", "low": 0, "high": 1}), "plant.nope"),
    (lambda r: r["parameters"].append({"name": "ctrl.mode", "dist": "choice", "values": [0, 1]}), "--modes"),
    (lambda r: r["parameters"].append({"name": "plant.u", "dist": "uniform", "low": 0, "high": 1}), "loop"),
    (lambda r: r["parameters"].append({"name": "plant.T_c", "dist": "uniform", "low": 0.05, "high": 0.2}),
     "more than one"),
    (lambda r: r["parameters"][0].update(dist="normal"), "dist must be"),
    (lambda r: r["parameters"][0].update(low=4.0), "low 4.0 > high"),
    (lambda r: _dim(r, "plant.encoder_counts").update(dist="uniform", low=0, high=1e5), "Integer"),
    (lambda r: _dim(r, "plant.T_load").pop("step_at"), "step_at"),
    (lambda r: _dim(r, "plant.T_load").update(step_at="plant.J"), "not a factor"),
    (lambda r: r.update(sampling="sobol"), "sampling"),
    (lambda r: r.update(loop={"position_output": "z"}), "position_output"),
    (lambda r: _dim(r, "plant.encoder_counts").update(copies=["ctrl.beta"]), "same type"),
    (lambda r: _dim(r, "friction_scale").update(copies=["ctrl.beta"]), "'copies' are for targets"),
    (lambda r: _dim(r, "ctrl.velocity_source").update(copies=["ctrl.q_encoder_counts"]), "more than one"),
])
def test_spec_errors_name_the_problem(change, words):
    raw = SP.default_spec()
    change(raw)
    with pytest.raises(SP.SpecError, match=words.replace("+", r"\+").replace(".", r"\.")):
        checked(raw)


def test_latin_hypercube_puts_one_draw_in_each_stratum_and_is_seeded():
    u = SP.unit_samples(50, 4, seed=3, sampling="lhs")
    for j in range(4):
        assert sorted(np.floor(u[:, j] * 50).astype(int)) == list(range(50))
    assert np.array_equal(u, SP.unit_samples(50, 4, seed=3, sampling="lhs"))
    assert not np.array_equal(u, SP.unit_samples(50, 4, seed=4, sampling="lhs"))
    r = SP.unit_samples(50, 4, seed=3, sampling="random")
    assert r.shape == (50, 4) and np.all((r >= 0) & (r < 1))


def test_draws_scale_the_friction_set_relative_values_and_place_the_load_step():
    s = checked()
    defaults = {v: s.defaults[v] for v in SP.FRICTION}
    for d in SP.draws(s, 20, seed=1, stop=20.0):
        f = d.columns["friction_scale"]
        assert 0.5 <= f <= 3.0
        for t in SP.FRICTION:
            name = t.split(".", 1)[1]
            assert d.plant[name] == d.columns[t] == pytest.approx(defaults[t] * f)
        assert 0.8 * s.defaults["plant.J"] <= d.plant["J"] <= 1.2 * s.defaults["plant.J"]
        assert 0.5 * s.defaults["plant.qdot_s"] <= d.plant["qdot_s"] <= 1.5 * s.defaults["plant.qdot_s"]
        assert d.plant["encoder_counts"] in (0, 40000, 100000, 1000000)
        assert 0.001 <= d.ctrl["sample_period"] <= 0.010 and d.ctrl["computation_delay"] in (0, 1)
        assert d.ctrl["velocity_source"] in (0, 2)
        assert "T_load" not in d.plant  # an input: a step, not a start value
        (when, name, value), = d.steps
        assert name == "plant.T_load" and 5.0 <= when <= 15.0 and when == d.columns["load_time"]
        assert value == d.columns["plant.T_load"] and abs(value) <= 0.3


# ---- the worker ---------------------------------------------------------------------------

def test_a_reused_pair_runs_bit_for_bit_the_closed_loop_of_fresh_instances():
    """Reset, re-set parameters, re-initialise: the second and third runs on one pair equal
    cosim.closed_loop (new instances), with an encoder, a delay, a load step, another period."""
    s = checked()
    d = SP.draws(s, 8, seed=5, stop=4.0)
    d = next((x for x in d if x.plant["encoder_counts"] > 0 and x.ctrl["computation_delay"] == 1), d[0])
    pair = Pair(str(PLANT_FMU), str(CONTROLLER_FMU))
    try:
        step = d.ctrl["sample_period"]
        first = pair.run(2, d.plant, d.ctrl, 4.0, step, d.steps)
        pair.run(1, {"T_c": 0.2, "T_s": 0.3}, {"sample_period": 0.002}, 1.0, 0.002)
        again = pair.run(2, d.plant, d.ctrl, 4.0, step, d.steps)
    finally:
        pair.free()
    (when, _, load), = d.steps
    ref = closed_loop(stop=4.0, step=step, mode=2, case=1, plant_values=d.plant, controller_values=d.ctrl,
                      changes={when: {"plant.T_load": load}}, position_output="q_meas")
    for t, e, u in (first, again):
        assert np.array_equal(t, ref["time"])
        assert np.array_equal(e, tracking_error(ref))
        assert np.array_equal(u, ref["ctrl.u"])


def test_a_failed_run_is_recorded_with_the_fmus_message_and_the_next_run_is_fine():
    jobs = [{"draw": 0, "mode": 1, "plant": {"T_c": 0.5}, "ctrl": {}, "steps": []},            # T_c > T_s
            {"draw": 1, "mode": 1, "plant": {}, "ctrl": {"sample_period": -1.0}, "steps": []},  # refused
            {"draw": 2, "mode": 1, "plant": {}, "ctrl": {"sample_period": DEFAULT_STEP}, "steps": []}]
    rows = run_batch(FMUS, jobs, stop=1.0)
    assert [r["status"] for r in rows] == ["failed", "failed", "ok"]
    assert "T_c" in rows[0]["message"] and "sample_period" in rows[1]["message"]
    assert np.isnan(rows[0]["rms_e"]) and rows[2]["rms_e"] < 1e-5
    ref = closed_loop(stop=1.0, step=DEFAULT_STEP, mode=1, position_output="q_meas")
    assert rows[2]["rms_e"] == np.sqrt(np.mean(np.square(tracking_error(ref))))


# ---- the command on a LocalCluster --------------------------------------------------------

@pytest.mark.parametrize("engine", ENGINES)
def test_sweep_on_a_local_cluster_writes_rows_figures_and_resumes_with_another_mode(tmp_path, engine):
    spec = SP.default_spec()
    spec["parameters"].append({"name": "plant.sigma1", "dist": "uniform", "low": 1.0, "high": 2.0,
                               "relative": True})
    # T_c scaled, T_s drawn on its own: T_c > T_s in some draws, which the plant refuses
    spec["parameters"][0]["scales"] = ["plant.T_c"]
    spec["parameters"].append({"name": "plant.T_s", "dist": "uniform", "low": 0.05, "high": 0.12})
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    out = tmp_path / "sweep"
    args = ["sweep", "--runs", 6, "--modes", "1", "--stop", 2, "--workers", 2, "--seed", 7,
            "--spec", tmp_path / "spec.json", "--out", out, "--batch", 2, "--engine", engine]
    p = cosim(*args)
    assert p.returncode == 0, p.stderr
    assert f"engine: {engine}" in p.stderr
    assert "| SOB | 6 |" in p.stdout
    res = SW.read_results(out)
    assert list(res)[:9] == SW.RESULT_COLUMNS and "plant.T_c" in res and "friction_scale" in res
    assert sorted(zip(res["draw"], res["mode"])) == [(d, 1) for d in range(6)]
    s = checked(spec)
    draws = SP.draws(s, 6, seed=7, stop=2.0)
    for i, d in enumerate(res["draw"]):
        assert res["plant.T_c"][i] == draws[d].columns["plant.T_c"]
        refused = draws[d].columns["plant.T_c"] > draws[d].columns["plant.T_s"]
        assert (res["status"][i] == "failed") == refused
        if refused:
            assert "T_s" in res["message"][i]
    assert (res["status"] == "failed").any() and (res["status"] == "ok").any()
    for name in ("rms_e_by_mode.png", "success_rate.png", "summary.md"):
        assert (out / name).stat().st_size > 0
    # Again with mode 2 added: only the 6 new runs.
    p = cosim(*args[:4], "1,2", *args[5:])
    assert p.returncode == 0, p.stderr
    assert "resuming" in p.stderr and "6 of 12 runs already" in p.stderr and "sweep: 6 runs" in p.stderr
    res = SW.read_results(out)
    assert sorted(zip(res["draw"], res["mode"])) == sorted((d, m) for d in range(6) for m in (1, 2))
    # Another seed in the same directory is refused.
    p = cosim(*args[:10], 8, *args[11:])
    assert p.returncode == 2 and "another --out" in p.stderr


# ---- faults, on a real scheduler and workers on the loopback address -------------------------

def _free_port():
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _spawn(*args):
    return subprocess.Popen([str(DASK), *map(str, args)], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _worker(address):
    return _spawn("worker", address, "--nthreads", 1, "--no-nanny", "--host", LOOPBACK, "--no-dashboard")


def _stop(proc, sig=signal.SIGTERM):
    if proc.poll() is None:
        os.killpg(proc.pid, sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _wait_workers(address, n):
    from distributed import Client
    with Client(address, timeout=30) as c:
        c.wait_for_workers(n, timeout=60)


@pytest.fixture(scope="module")
def scheduler():
    """A `dask scheduler` and one `dask worker` on 127.0.0.1, for the module."""
    if not DASK.is_file():
        pytest.skip(f"no dask command beside {sys.executable}")
    address = f"tcp://{LOOPBACK}:{_free_port()}"
    sched = _spawn("scheduler", "--host", LOOPBACK, "--port", address.rsplit(":", 1)[1], "--no-dashboard")
    procs = [sched]
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                socket.create_connection((LOOPBACK, int(address.rsplit(":", 1)[1])), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline or sched.poll() is not None:
                    pytest.fail("dask scheduler did not start")
                time.sleep(0.2)
        procs.append(_worker(address))
        _wait_workers(address, 1)
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)


def _rows_in(path):
    return rows_in(path)


def _wait_rows(path, proc, at_least=1, timeout=90):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        n = _rows_in(path)
        if n >= at_least:
            return n
        time.sleep(0.05)
    return _rows_in(path)


# Runs per fault test: a native run is ~20x shorter, so it needs more of them to be killed mid-sweep.
FAULT_RUNS = {"native": 200, "fmpy": 40}


def _sweep_proc(address, out, runs, modes="0,1", stop=10, engine="fmpy"):
    return subprocess.Popen([sys.executable, "-m", "cosim", "sweep", "--scheduler", address, "--runs", str(runs),
                             "--modes", modes, "--stop", str(stop), "--out", str(out), "--batch", "1",
                             "--no-figures", "--seed", "11", "--engine", engine],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _assert_every_run_once(out, runs, modes, seed=11, stop=10.0):
    res = SW.read_results(out)
    keys = list(zip(res["draw"].tolist(), res["mode"].tolist()))
    assert len(keys) == len(set(keys)) == runs * len(modes)
    assert set(keys) == {(d, m) for d in range(runs) for m in modes}
    assert (res["status"] == "ok").all(), res["message"][res["status"] != "ok"]
    draws = SP.draws(checked(), runs, seed=seed, stop=stop)
    assert all(res["ctrl.sample_period"][i] == draws[d].columns["ctrl.sample_period"] for i, d in enumerate(res["draw"]))
    return res


@pytest.mark.parametrize("engine", ENGINES)
def test_killing_a_worker_mid_sweep_leaves_every_run_in_the_results_once(scheduler, tmp_path, engine):
    from distributed import Client
    runs = FAULT_RUNS[engine]
    extra = _worker(scheduler)
    try:
        with Client(scheduler, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
            before = set(c.scheduler_info()["workers"])
            out = tmp_path / "killed"
            proc = _sweep_proc(scheduler, out, runs=runs, engine=engine)
            deadline = time.monotonic() + 90
            busy = set()
            while len(busy & before) < 2 and time.monotonic() < deadline and proc.poll() is None:
                busy = {w for w, tasks in c.processing().items() if tasks}
                time.sleep(0.02)
            seen = _rows_in(out / "results.parquet")
            assert proc.poll() is None and seen < 2 * runs, "the sweep ended before the kill"
            os.killpg(extra.pid, signal.SIGKILL)   # the worker dies with its tasks running
        assert len(busy & before) == 2, "both workers should have had tasks at the kill"
        extra.wait(timeout=10)
        stdout, stderr = proc.communicate(timeout=180)
        assert proc.returncode == 0, stderr
    finally:
        _stop(extra, signal.SIGKILL)
    _assert_every_run_once(out, runs, (0, 1))


@pytest.mark.parametrize("engine", ENGINES)
def test_a_killed_sweep_resumes_where_it_stopped(scheduler, tmp_path, engine):
    runs = FAULT_RUNS[engine]
    out = tmp_path / "resumed"
    proc = _sweep_proc(scheduler, out, runs=runs, stop=20, engine=engine)
    seen = _wait_rows(out / "results.parquet", proc, at_least=4)
    assert proc.poll() is None and 0 < seen < 2 * runs, "the sweep ended before the kill"
    proc.send_signal(signal.SIGKILL)       # no chance to flush: the parts written are what stays
    proc.communicate(timeout=30)
    kept = _rows_in(out / "results.parquet")
    assert 0 < kept < 2 * runs
    # resumed natively either way (a sweep started with fmpy too: both give the same rows)
    proc = _sweep_proc(scheduler, out, runs=runs, stop=20, engine="native")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert f"resuming {out}: {kept} of {2 * runs} runs" in stderr and f"sweep: {2 * runs - kept} runs" in stderr
    _assert_every_run_once(out, runs, (0, 1), stop=20.0)


# ---- the store ----------------------------------------------------------------------------------

def _store_rows(store, n, start=0, every=100):
    for i in range(start, start + n):
        store.add({"draw": i, "mode": 2, "status": "ok", "message": "", "rms_e": 1e-6 * (1 + i % 7),
                   "max_e": 3e-6, "max_du": 0.01 * (i % 13), "chatter": 0.0, "wall": 0.003, "x": i / 10})
        if (i + 1 - start) % every == 0:
            store.flush(force=True)
    store.flush(force=True)


def test_the_store_appends_parts_never_rewrites_them_and_grows_linearly(tmp_path):
    import pandas as pd
    small, large = ResultStore(tmp_path / "a", ["x"], set()), ResultStore(tmp_path / "b", ["x"], set())
    _store_rows(small, 1_000)
    first = parts(small.path)[0]
    before = (first.stat().st_mtime_ns, first.read_bytes())
    _store_rows(large, 10_000)
    # bytes written per row: the same for 10,000 rows as for 1,000 (a store rewriting the whole
    # file at each flush writes ~10x more per row for 10x the rows)
    ratio = (large.bytes_written / 10_000) / (small.bytes_written / 1_000)
    print(f"\nstore: {small.bytes_written / 1_000:.1f} bytes per row for 1,000 rows, "
          f"{large.bytes_written / 10_000:.1f} for 10,000 (ratio {ratio:.3f})")
    assert 0.9 < ratio < 1.1
    assert large.bytes_written == sum(p.stat().st_size for p in parts(large.path))
    # more rows in the same folder (a resume) add parts; the old ones keep their bytes
    again = ResultStore(tmp_path / "a", ["x"], set())
    assert len(again.rows) == 1_000 and not again.add({"draw": 5, "mode": 2})
    _store_rows(again, 500, start=1_000)
    assert (first.stat().st_mtime_ns, first.read_bytes()) == before
    assert len(parts(small.path)) == 15
    # one table for pandas, at the documented path
    table = pd.read_parquet(tmp_path / "a" / "results.parquet")
    assert len(table) == 1_500 and sorted(table["draw"]) == list(range(1_500))
    res = SW.read_results(tmp_path / "a")
    assert res["draw"].tolist() == list(range(1_500)) and res["x"][7] == 0.7


def test_the_store_ignores_a_half_written_part_and_refuses_an_old_single_file(tmp_path):
    store = ResultStore(tmp_path / "s", ["x"], set())
    _store_rows(store, 10)
    (store.path / ".part-000001.parquet.999.tmp").write_bytes(b"PAR1 half")   # a killed writer
    again = ResultStore(tmp_path / "s", ["x"], set())
    assert len(again.rows) == 10 and not list(store.path.glob(".*.tmp"))
    assert rows_in(store.path) == 10
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "results.parquet").write_bytes(b"PAR1")
    with pytest.raises(SW.StoreError, match="single file"):
        ResultStore(tmp_path / "old", ["x"], set())


def test_docs_show_the_default_spec_as_it_is():
    text = (ROOT / "docs" / "robustness.md").read_text()
    block = text.split("```json\n", 1)[1].split("\n```", 1)[0]
    assert json.loads(block) == SP.default_spec()
