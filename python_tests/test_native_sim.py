"""frictionfmu-sim (sim/, the Rust master on the `fmi` crate) against cosim.closed_loop (fmpy):
traces bit for bit for every ordering, FMI 2.0 and 3.0 archives, the JSON summary's metrics as
cosim defines them, bad paths and arguments named, an FMU's refusal ending the run with its
message; batch mode against the fmpy worker (every metric of every run, to the last bit); the
append-only results store. The binary is built (or found up to date) by `cargo build --release
--bin frictionfmu-sim` at the start of the module."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import spec as SP
from cosim.fmu import DEFAULT_STEP as STEP
from cosim.loop import CONTROLLER_FMU, PLANT_FMU, ROOT, closed_loop
from cosim.metrics import tracking_error
from cosim.sweep_native import build
from cosim.sweep_worker import metrics

SIM = ROOT / "target" / "release" / "frictionfmu-sim"
FMI3 = ROOT / "dist" / "fmi3"
ORDERS = ["gauss-seidel", "jacobi", "plant-first"]


@pytest.fixture(scope="module", autouse=True)
def built():
    for p in (PLANT_FMU, CONTROLLER_FMU, FMI3 / "LuGreBallScrew.fmu", FMI3 / "FrictionController.fmu"):
        if not p.is_file():
            pytest.fail(f"{p} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)
    try:
        assert build() == SIM
    except RuntimeError as exc:
        pytest.fail(str(exc), pytrace=False)


def sim(*args, stdin=None, timeout=120):
    return subprocess.run([str(SIM), *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          input=stdin, timeout=timeout)


def summary(p) -> dict:
    return json.loads(p.stdout.strip().splitlines()[-1])


def read_trace(path) -> dict:
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def assert_traces_equal(native: dict, ref: dict, columns=None):
    common = [n for n in native if n in ref] if columns is None else columns
    assert "time" in common and "plant.q" in common and "ctrl.u" in common
    for name in common:
        np.testing.assert_array_equal(native[name], np.asarray(ref[name], dtype=float), err_msg=name)


# ---- single runs against cosim.closed_loop ------------------------------------------------------

@pytest.mark.parametrize("order", ORDERS)
def test_traces_equal_closed_loop_bit_for_bit_for_each_ordering(tmp_path, order):
    out = tmp_path / "trace.csv"
    p = sim("--stop", 3, "--step", STEP, "--set", "ctrl.mode=2", "--order", order, "--out", out)
    assert p.returncode == 0, p.stderr
    native = read_trace(out)
    ref = closed_loop(stop=3.0, step=STEP, mode=2, scheme=order)
    assert len(native["time"]) == 751
    assert_traces_equal(native, ref)
    s = summary(p)
    m = metrics(ref["time"], tracking_error(ref), ref["ctrl.u"], 1.0)
    assert s["status"] == "ok" and {k: s[k] for k in m} == m   # == on floats: bit for bit


def test_plant_first_with_the_controllers_input_timing_equals_closed_loop(tmp_path):
    out = tmp_path / "trace.csv"
    p = sim("--stop", 2, "--set", "ctrl.mode=2", "--set", "ctrl.input_timing=1", "--order", "plant-first", "--out", out)
    assert p.returncode == 0, p.stderr
    ref = closed_loop(stop=2.0, step=STEP, mode=2, controller_values={"input_timing": 1}, order="plant-first")
    assert_traces_equal(read_trace(out), ref)


def test_orderings_differ_from_each_other(tmp_path):
    u = {}
    for order in ORDERS:
        p = sim("--stop", 1, "--set", "ctrl.mode=1", "--order", order, "--out", tmp_path / f"{order}.csv")
        assert p.returncode == 0, p.stderr
        u[order] = read_trace(tmp_path / f"{order}.csv")["ctrl.u"]
    assert not np.array_equal(u["gauss-seidel"], u["jacobi"])
    assert not np.array_equal(u["gauss-seidel"], u["plant-first"])


def test_encoder_wiring_start_values_and_a_load_step_equal_closed_loop(tmp_path):
    out = tmp_path / "trace.csv"
    p = sim("--stop", 2, "--step", 0.005, "--set", "ctrl.mode=2", "--set", "plant.encoder_counts=40000",
            "--set", "plant.T_c=0.1", "--set", "ctrl.sample_period=0.005", "--set", "ctrl.computation_delay=1",
            "--connect", "plant.q_meas=ctrl.q", "--at", "1.0:plant.T_load=0.2", "--out", out)
    assert p.returncode == 0, p.stderr
    ref = closed_loop(stop=2.0, step=0.005, mode=2, plant_values={"encoder_counts": 40000, "T_c": 0.1},
                      controller_values={"sample_period": 0.005, "computation_delay": 1},
                      changes={1.0: {"plant.T_load": 0.2}}, position_output="q_meas")
    native = read_trace(out)
    assert_traces_equal(native, ref)
    # the wiring, start values and step took effect: not the loop of the defaults
    p = sim("--stop", 2, "--step", 0.005, "--set", "ctrl.mode=2", "--out", tmp_path / "plain.csv")
    assert p.returncode == 0, p.stderr
    assert not np.array_equal(read_trace(tmp_path / "plain.csv")["ctrl.u"], native["ctrl.u"])


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
def test_fmi3_archives_run_and_equal_fmi2_and_fmpy(tmp_path, order):
    out3, out2, mixed = tmp_path / "fmi3.csv", tmp_path / "fmi2.csv", tmp_path / "mixed.csv"
    p = sim("--plant", FMI3 / "LuGreBallScrew.fmu", "--controller", FMI3 / "FrictionController.fmu",
            "--stop", 2, "--set", "ctrl.mode=1", "--order", order, "--out", out3)
    assert p.returncode == 0, p.stderr
    assert sim("--stop", 2, "--set", "ctrl.mode=1", "--order", order, "--out", out2).returncode == 0
    # an FMI 3.0 plant with an FMI 2.0 controller: the version is read per archive
    p = sim("--plant", FMI3 / "LuGreBallScrew.fmu", "--stop", 2, "--set", "ctrl.mode=1", "--order", order, "--out", mixed)
    assert p.returncode == 0, p.stderr
    native3 = read_trace(out3)
    assert_traces_equal(native3, read_trace(out2))
    assert_traces_equal(read_trace(mixed), native3)
    # (cosim.closed_loop itself runs FMI 2.0 archives only: its loop steps through fmi2DoStep)
    assert_traces_equal(native3, closed_loop(stop=2.0, step=STEP, mode=1, scheme=order))


# ---- errors -------------------------------------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (["--plant", "/no/such/plant.fmu"], "--plant: /no/such/plant.fmu is not a file"),
    (["--controller", "/no/such/c.fmu"], "--controller: /no/such/c.fmu is not a file"),
    (["--order", "sideways"], "--order: \"sideways\""),
    (["--step", "fast"], "--step: \"fast\" is not a finite number"),
    (["--step", "0"], "--step: 0 must be > 0"),
    (["--set", "plant.T_c"], "--set: \"plant.T_c\" is not plant.NAME=VALUE"),
    (["--set", "motor.T_c=1"], "\"motor.T_c\" is not plant.NAME or ctrl.NAME"),
    (["--connect", "plant.q=plant.u"], "connects an FMU to itself"),
    (["--frobnicate"], "unknown argument \"--frobnicate\""),
])
def test_bad_arguments_are_named_with_exit_status_2(args, words):
    p = sim(*args)
    assert p.returncode == 2 and words in p.stderr, p.stderr
    assert p.stdout == ""


def test_a_file_that_is_not_an_fmu_is_an_error_naming_it(tmp_path):
    text = tmp_path / "notes.fmu"
    text.write_text("not a zip")
    p = sim("--plant", text, "--stop", 1)
    assert p.returncode == 1 and str(text) in p.stderr and "not an FMU archive" in p.stderr, p.stderr
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "no description")
    p = sim("--controller", empty, "--stop", 1)
    assert p.returncode == 1 and "no modelDescription.xml" in p.stderr, p.stderr


@pytest.mark.parametrize("setting, words", [
    ("plant.T_c=0.5", "T_c"),                 # above T_s: the plant refuses it
    ("ctrl.sample_period=-1", "sample_period"),
    ("plant.nope=1", "no variable \"nope\""),
    ("plant.encoder_counts=2.5", "not a whole number"),
])
def test_an_fmu_refusal_ends_the_run_with_its_message_and_exit_status_1(setting, words):
    p = sim("--stop", 1, "--set", setting)
    assert p.returncode == 1, p.stderr
    s = summary(p)
    assert s["status"] == "failed" and words in s["message"] and words in p.stderr
    assert s["rms_e"] is None


def test_a_connection_to_a_missing_or_wrong_variable_is_named(tmp_path):
    p = sim("--stop", 1, "--connect", "plant.nope=ctrl.q")
    assert p.returncode != 0 and "nope" in p.stderr
    p = sim("--stop", 1, "--connect", "plant.q=ctrl.u")   # ctrl.u is an output
    assert p.returncode != 0 and "ctrl.u is not a Real input" in p.stderr


# ---- batch mode against the fmpy worker ----------------------------------------------------------

def _jobs(draws, modes, position):
    return [{"draw": d.index, "mode": m, "plant": d.plant, "ctrl": d.ctrl, "steps": d.steps,
             "position_output": position} for d in draws for m in modes]


def test_batch_runs_equal_the_fmpy_engine_metric_for_metric():
    """The default spec, 8 draws x modes 0-2, 20 s: every metric of every run identical (the
    full 100 draws: benches/sweep_throughput.py --compare)."""
    from cosim.sweep_native import run_batch_native
    from cosim.sweep_worker import run_batch, sha256
    checked = SP.check_spec(SP.default_spec(), PLANT_FMU, CONTROLLER_FMU)
    jobs = _jobs(SP.draws(checked, 8, seed=0, stop=20.0), (0, 1, 2), checked.position_output)
    fmus = {"plant": (str(PLANT_FMU), sha256(PLANT_FMU)), "ctrl": (str(CONTROLLER_FMU), sha256(CONTROLLER_FMU)),
            "sim": (str(SIM), sha256(SIM))}
    native = run_batch_native(fmus, jobs, 20.0, checked.success["du_chatter"])
    ref = run_batch(fmus, jobs, 20.0, checked.success["du_chatter"])
    assert len(native) == len(ref) == 24
    for a, b in zip(native, ref):
        assert (a["draw"], a["mode"], a["status"]) == (b["draw"], b["mode"], b["status"])
        for k in ("rms_e", "max_e", "max_du", "chatter"):
            assert a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])), (a, b, k)
    assert sum(r["status"] == "ok" for r in native) >= 20


def test_batch_records_failures_and_goes_on_with_a_fresh_pair():
    lines = [{"id": 0, "stop": 1, "step": STEP, "plant": {"T_c": 0.5}, "ctrl": {"mode": 1}},
             {"id": 1, "stop": 1, "step": STEP, "ctrl": {"mode": 1, "sample_period": -1.0}},
             "this is not JSON",
             {"id": 3, "stop": 1, "step": STEP, "ctrl": {"mode": 1}, "colour": "red"},
             {"id": 4, "stop": 1, "step": STEP, "ctrl": {"mode": 1}, "connect": ["plant.q_meas=ctrl.q"]}]
    text = "\n".join(x if isinstance(x, str) else json.dumps(x) for x in lines) + "\n"
    p = sim("batch", stdin=text)
    assert p.returncode == 0, p.stderr
    rows = [json.loads(x) for x in p.stdout.splitlines()]
    assert [r["status"] for r in rows] == ["failed", "failed", "failed", "failed", "ok"]
    assert [r["id"] for r in rows] == [0, 1, None, 3, 4]
    assert "T_c" in rows[0]["message"] and "sample_period" in rows[1]["message"]
    assert "not a JSON object" in rows[2]["message"] and "colour" in rows[3]["message"]
    ref = closed_loop(stop=1.0, step=STEP, mode=1, position_output="q_meas")
    assert rows[4]["rms_e"] == np.sqrt(np.mean(np.square(tracking_error(ref))))


def test_batch_with_bad_fmu_paths_names_them():
    p = sim("batch", "--plant", "/no/such.fmu", stdin="")
    assert p.returncode == 2 and "--plant: /no/such.fmu is not a file" in p.stderr
    p = sim("batch", "--stop", "3", stdin="")
    assert p.returncode == 2 and "batch takes --plant and --controller only" in p.stderr


# ---- an FMU not written here --------------------------------------------------------------------

def _fmpy_template_plant(folder: Path) -> Path:
    """An FMI 3.0 Co-Simulation FMU in C that this project did not write: FMPy's model template
    (fmpy.template.create_fmu renders fmpy/templates/model.c for a model description), here with
    an input u and outputs q, qdot, compiled with gcc. Its doStep does nothing, so q and qdot hold
    their initial 0: a plant stand-in that is not ours. (The Modelica Reference-FMUs would be the
    better stand-in, but no package registry reachable here ships their sources.)"""
    import uuid
    from datetime import datetime, timezone

    import fmpy
    from fmpy.model_description import CoSimulation, ModelDescription, ModelVariable, ScalarVariable, Unknown
    from fmpy.template import create_fmu

    md = ModelDescription()
    md.fmiVersion, md.modelName, md.instantiationToken = "3.0", "HeldPlant", str(uuid.uuid4())
    md.description, md.generationTool = "outputs held at 0", f"FMPy {fmpy.__version__}"
    md.generationDateAndTime = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    md.coSimulation = CoSimulation(modelIdentifier="HeldPlant")
    md.modelVariables.append(ScalarVariable(name="time", valueReference=0, type="Float64", causality="independent",
                                            variability="continuous", description="time"))
    for vr, (name, causality) in enumerate([("u", "input"), ("q", "output"), ("qdot", "output")], start=1):
        v = ModelVariable(name=name, valueReference=vr, type="Float64", causality=causality, variability="continuous",
                          description=name)
        if causality == "input":
            v.start = "0"
        else:
            md.outputs.append(Unknown(variable=v))
            md.initialUnknowns.append(Unknown(variable=v))
        md.modelVariables.append(v)
    source = folder / "source.fmu"
    create_fmu(md, source)
    tree = folder / "tree"
    with zipfile.ZipFile(source) as z:
        z.extractall(tree)
    (tree / "binaries" / "x86_64-linux").mkdir(parents=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    p = subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-I", str(headers), str(tree / "sources" / "model.c"),
                        "-o", str(tree / "binaries" / "x86_64-linux" / "HeldPlant.so")], capture_output=True, text=True)
    if p.returncode != 0:
        pytest.fail(f"gcc could not build FMPy's template FMU:\n{p.stderr[-2000:]}", pytrace=False)
    fmu = folder / "HeldPlant.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        for f in sorted(tree.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(tree).as_posix())
    return fmu


def test_a_c_fmu_not_written_here_runs_as_the_plant(tmp_path):
    """FMPy's FMI 3.0 template as the plant, our FMI 2.0 controller: u is the controller's answer to
    q = qdot = 0 at every step, as an fmpy master feeding it zeros computes it."""
    from cosim.fmu import Slave
    plant = _fmpy_template_plant(tmp_path)
    out = tmp_path / "held.csv"
    p = sim("--plant", plant, "--stop", 2, "--set", "ctrl.mode=1", "--out", out)
    assert p.returncode == 0, p.stderr
    native = read_trace(out)
    assert set(native) == {"time", "plant.q", "plant.qdot"} | {n for n in native if n.startswith("ctrl.")}
    assert np.all(native["plant.q"] == 0) and np.all(native["plant.qdot"] == 0)
    ctrl = Slave(CONTROLLER_FMU, "controller", {"mode": 1}, stop_time=2.0)
    try:
        u = []
        for k, t in enumerate(native["time"]):
            ctrl.set("q", 0.0)
            ctrl.set("qdot", 0.0)
            u.append(ctrl.get("u"))
            if k < len(native["time"]) - 1:
                ctrl.doStep(t, STEP)
    finally:
        ctrl.free()
    np.testing.assert_array_equal(native["ctrl.u"], u)
    assert np.ptp(u) > 0.1     # the controller drives a plant that does not move: u grows
    assert summary(p)["status"] == "ok"
