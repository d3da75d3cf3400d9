"""LuGre identification (python -m cosim identify, cosim/identify.py) on data that the plant FMU
makes from the designed excitation, with encoder_counts = 40000 and parameter sets unlike the
paper's: static parameters within 5 %, sigma0 and sigma1 within 25 %; and identify-then-control:
SOB on the case-2 plant with the identified nominal model within 2x of its case-1 RMS error."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cosim import excitation as X
from cosim import identify as I
from cosim.loop import PLANT_FMU, ROOT

# (parameters, the experimenter's guess of the break-away torque as a factor of the true T_s)
SETS = {
    "A": (dict(T_c=0.15, T_s=0.21, qdot_s=0.03, stribeck_exponent=1.5, sigma2=0.08, sigma0=220.0, sigma1=9.0), 1.2),
    "B": (dict(T_c=0.05, T_s=0.09, qdot_s=0.1, stribeck_exponent=2.5, sigma2=0.02, sigma0=45.0, sigma1=2.0), 1.0),
    "C": (dict(T_c=0.3, T_s=0.36, qdot_s=0.02, stribeck_exponent=1.0, sigma2=0.15, sigma0=400.0, sigma1=14.0), 1.1),
}
TOLERANCE = {**{k: 0.05 for k in I.STATIC}, **{k: 0.25 for k in I.DYNAMIC}}


@pytest.fixture(scope="module", autouse=True)
def fmu_built():
    if not PLANT_FMU.is_file():
        pytest.fail(f"{PLANT_FMU} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)


def cosim(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def assert_within_targets(true, found, name):
    errors = {k: found[k] / true[k] - 1 for k in I.PARAMETERS}
    bad = {k: f"{100 * e:+.2f} %" for k, e in errors.items() if abs(e) > TOLERANCE[k]}
    assert not bad, (name, bad)


def test_design_has_every_part_at_the_sample_period(tmp_path):
    out = tmp_path / "design.csv"
    p = cosim("identify", "--design", out, "--torque-scale", 0.2)
    assert p.returncode == 0, p.stderr
    with open(out) as f:
        assert f.readline().strip() == "time,u"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    t, u = data[:, 0], data[:, 1]
    np.testing.assert_allclose(np.diff(t), 0.004, atol=1e-12)
    assert u[0] == 0 and u[-1] == 0
    assert np.max(np.abs(u)) == pytest.approx(1.3 * 0.2, rel=0.01)
    names = {name for name, *_ in X.pieces(0.2)}
    assert {"pre-sliding step", "pre-sliding sine", "break-away ramp", "plateau", "fast break-away ramp",
            "run-down", "brake", "dwell"} <= names
    # Held over whole treads of 5 samples (the grid the fit simulates on).
    assert np.all(u.reshape(-1, 5) == u.reshape(-1, 5)[:, :1])


def test_encoder_resolution_and_episodes():
    res = 2 * np.pi / 40_000
    q = np.floor(np.linspace(0, 0.3, 2000) / res) * res
    assert I.encoder_resolution(q) == pytest.approx(res, rel=1e-9)
    assert I.encoder_resolution(np.sin(np.linspace(0, 3, 2000))) == 0.0
    t = np.arange(1000) * 0.004
    u = np.where((t > 1) & (t < 2), 0.1, 0.0) + np.where(t > 3, -0.1, 0.0)
    qq = np.cumsum(u)  # moves only while u != 0
    label = I.episodes(t, u, qq)
    assert label[0] == 0 and label[-1] == 2 and set(np.unique(label)) == {0, 1, 2}


def test_identify_cli_end_to_end(tmp_path):
    """Set A through the command line: design, the plant FMU's log, identify, params.json, figure."""
    true, guess = SETS["A"]
    design, log, params = tmp_path / "design.csv", tmp_path / "log.csv", tmp_path / "params.json"
    assert cosim("identify", "--design", design, "--torque-scale", guess * true["T_s"]).returncode == 0
    p = cosim("identify", "--simulate", design, *[a for k, v in true.items() for a in ("--set", f"{k}={v}")],
              "--encoder-counts", 40000, "--log", log)
    assert p.returncode == 0, p.stderr
    logged = I.read_log(log)
    res = 2 * np.pi / 40_000
    assert np.allclose(logged["q"] / res, np.round(logged["q"] / res), atol=1e-6), "q is not quantised"
    p = cosim("identify", log, "--out", params)
    assert p.returncode == 0, p.stderr
    found = json.loads(params.read_text())
    assert set(found) == set(I.PARAMETERS) | {"ci95", "rms_residual"}
    assert set(found["ci95"]) == set(I.PARAMETERS)
    for k in I.PARAMETERS:
        lo, hi = found["ci95"][k]
        assert lo <= found[k] <= hi
    # The residual is the encoder's quantisation: about res/sqrt(12).
    assert found["rms_residual"] < 0.5 * res
    assert_within_targets(true, found, "A")
    png = params.with_suffix(".png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


@pytest.mark.parametrize("name", ["B", "C"])
def test_identify_within_targets(name):
    true, guess = SETS[name]
    t, u, _ = X.design(guess * true["T_s"])
    log = I.run_plant(true, t, u, encoder_counts=40_000)
    fit = I.identify(log)
    assert_within_targets(true, fit.params, name)
    assert fit.rms_residual < 0.5 * 2 * np.pi / 40_000


def test_identify_then_control_brings_sob_back_within_2x_of_case1():
    result = I.identify_then_control()
    assert_within_targets(result["true"], result["fit"].params, "case 2")
    e = {k: r.metrics["rms_e"] for k, r in result["runs"].items()}
    assert e["case2_nominal"] > 100 * e["case1"]  # the mismatch the identification removes
    assert e["case2_identified"] <= 2 * e["case1"], e
    assert result["ratio"] == pytest.approx(e["case2_identified"] / e["case1"])
