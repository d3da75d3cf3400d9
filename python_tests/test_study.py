"""The study runner `python -m cosim {run,study}`: the CLI end to end, the --set validation,
the summary metrics on synthetic traces with known values, and the files a short study writes."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from cosim import metrics as M
from cosim.loop import CONTROLLER_FMU, CONTROLLER_OUTPUTS, PLANT_FMU, PLANT_OUTPUTS, ROOT
from cosim.study import SettingError, parse_mode, read_traces_csv, resolve_settings

COLUMNS = ["time"] + [f"plant.{n}" for n in PLANT_OUTPUTS] + [f"ctrl.{n}" for n in CONTROLLER_OUTPUTS]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module", autouse=True)
def fmus_built():
    for p in (PLANT_FMU, CONTROLLER_FMU):
        if not p.is_file():
            pytest.fail(f"{p} is missing: run `cargo run --release --quiet --bin package`", pytrace=False)


def cosim(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


# ---- python -m cosim run ------------------------------------------------------------------

def test_run_writes_csv_of_all_traces(tmp_path):
    out = tmp_path / "sub" / "run.csv"
    p = cosim("run", "--mode", "SOB", "--case", "2", "--stop", 1, "--step", 0.004,
              "--set", "beta=50", "--set", "plant.T_load=0.001", "--set", "ctrl.J=0.25", "--out", out)
    assert p.returncode == 0, p.stderr
    with open(out, newline="") as f:
        header = next(csv.reader(f))
    assert header == COLUMNS
    tr = read_traces_csv(out)
    assert len(tr["time"]) == 251
    np.testing.assert_allclose(tr["time"], np.arange(251) * 0.004, rtol=0, atol=1e-12)
    for name in COLUMNS:
        assert np.all(np.isfinite(tr[name])), name
    assert np.max(np.abs(tr["plant.q"])) > 1e-3, "the shaft did not follow the reference"
    assert np.all(np.abs(tr["ctrl.u"]) <= 3.0)


def test_run_mode_by_number_and_name_give_the_same_traces(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert cosim("run", "--mode", 2, "--stop", 0.2, "--out", a).returncode == 0
    assert cosim("run", "--mode", "sob+rfnr", "--stop", 0.2, "--out", b).returncode == 0
    assert a.read_text() == b.read_text()


@pytest.mark.parametrize("assignment, expected", [
    ("betta=1", ["no variable 'betta'", "beta"]),
    ("plant.Tc=0.1", ["no variable 'Tc' in LuGreBallScrew", "plant.T_c"]),
    ("J=0.3", ["exists in both FMUs", "plant.J", "ctrl.J"]),
    ("sigma0=90", ["exists in both FMUs", "plant.sigma0", "ctrl.sigma0"]),
    ("ctrl.mode=1", ["--mode"]),
    ("plant.u=1", ["driven by the closed loop"]),
    ("plant.q=1", ["output"]),
    ("beta=fast", ["not a number"]),
    ("encoder_counts=1.5", ["Integer"]),
    ("beta", ["NAME=VALUE"]),
    ("motor.J=1", ["prefix 'motor'"]),
])
def test_run_rejects_a_bad_set_with_a_clear_message(tmp_path, assignment, expected):
    out = tmp_path / "never.csv"
    p = cosim("run", "--stop", 0.1, "--set", assignment, "--out", out)
    assert p.returncode != 0
    assert "Traceback" not in p.stderr, p.stderr
    for text in expected:
        assert text in p.stderr, p.stderr
    assert not out.exists()


def test_resolve_settings_splits_by_fmu():
    plant, ctrl = resolve_settings(["plant.T_c=0.2", "beta=40", "controller.sigma0=90",
                                    "encoder_counts=10000", "T_load=0.01", "rfnn_seed=3"])
    assert plant == {"T_c": 0.2, "encoder_counts": 10000, "T_load": 0.01}
    assert ctrl == {"beta": 40.0, "sigma0": 90.0, "rfnn_seed": 3}
    assert isinstance(plant["encoder_counts"], int)
    with pytest.raises(SettingError, match="both FMUs"):
        resolve_settings(["T_c=1"])


def test_parse_mode():
    assert [parse_mode(x) for x in ("0", "1", "2", "smc", "SOB", "SOB+RFNR", "rfnr")] == [0, 1, 2, 0, 1, 2, 2]
    with pytest.raises(ValueError):
        parse_mode("PID")


# ---- metrics on synthetic traces ----------------------------------------------------------

def test_rms_of_a_sine_is_amplitude_over_sqrt2():
    A, h = 0.37, 0.004
    t = np.arange(0.0, 40.0, h)  # two whole periods of 20 s, end point excluded
    x = A * np.sin(2 * np.pi * 0.05 * t)
    assert M.rms(x) == pytest.approx(A / np.sqrt(2), rel=1e-12)
    assert M.peak(x) == pytest.approx(A, rel=1e-12)  # the crest at t = 5 s is a sample
    assert M.peak(-x) == pytest.approx(A, rel=1e-12)
    assert M.rms(np.full(7, -2.5)) == 2.5
    assert np.isnan(M.rms([])) and np.isnan(M.peak([]))


def test_last_period_selects_the_last_20_s():
    t = np.arange(10001) * 0.004  # 0 .. 40 s, as closed_loop's time column
    late = M.last_period(t, 20.0)
    assert late.sum() == 5001
    assert t[late][0] == pytest.approx(20.0) and t[late][-1] == pytest.approx(40.0)
    # A run shorter than one period: everything.
    assert M.last_period(t[:501], 20.0).all()
    # On a sine with the error only in the first period, the last-period RMS sees none of it.
    e = np.where(t < 20.0 - 1e-9, 1e-3 * np.sin(2 * np.pi * 0.05 * t), 0.0)
    assert M.rms(e[late]) == 0.0 and M.rms(e) > 0


def test_peak_du_finds_the_largest_step():
    k = np.arange(1000)
    u = 1e-3 * k + 0.7 * (k >= 400) - 0.2 * (k >= 700)
    assert M.peak_du(u) == pytest.approx(0.701, rel=1e-12)
    assert M.peak_du(-u) == pytest.approx(0.701, rel=1e-12)
    assert M.peak_du(1e-3 * k) == pytest.approx(1e-3, rel=1e-9)
    assert M.peak_du([1.0]) == 0.0


def test_run_metrics_on_a_synthetic_run():
    t = np.arange(10001) * 0.004
    e = 2e-4 * np.sin(2 * np.pi * 0.05 * t) * (t >= 20.0 - 1e-9) + 1e-3 * np.sin(2 * np.pi * 0.05 * t) * (t < 20 - 1e-9)
    u = np.where(t >= 10.0, 0.3, -0.1)
    z = 1e-3 * np.ones_like(t)
    m = M.run_metrics({"time": t, "ctrl.e": e, "ctrl.u": u, "plant.z": z, "ctrl.z_hat": z - 5e-6})
    assert m["peak_e"] == pytest.approx(1e-3, rel=1e-9)
    assert m["peak_e_last"] == pytest.approx(2e-4, rel=1e-9)
    assert m["rms_e_last"] == pytest.approx(2e-4 / np.sqrt(2), rel=1e-3)  # 5001 samples incl. both ends
    assert m["rms_z_err"] == pytest.approx(5e-6, rel=1e-9)
    assert m["peak_u"] == 0.3 and m["peak_du"] == pytest.approx(0.4)
    assert m["rms_u"] == pytest.approx(np.sqrt(np.mean(u ** 2)))


# ---- python -m cosim study ----------------------------------------------------------------

@pytest.fixture(scope="module")
def short_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    p = cosim("study", "--stop", 2, "--out", out, timeout=300)
    assert p.returncode == 0, p.stderr
    return out, p


def test_study_prints_progress_and_the_table(short_study):
    _, p = short_study
    progress = [line for line in p.stderr.splitlines() if line.startswith("[")]
    assert [line[:5] for line in progress] == [f"[{i}/6]" for i in range(1, 7)]
    assert "case 1 SOB+RFNR" in progress[2]
    rows = [line for line in p.stdout.splitlines() if line.startswith("| 1 |") or line.startswith("| 2 |")]
    assert len(rows) == 6
    assert "| RMS e [rad] |" in p.stdout


def test_study_writes_summary_md_and_csv(short_study):
    out, p = short_study
    md = (out / "summary.md").read_text()
    assert md.strip() and md in p.stdout
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["case"], r["mode_name"]) for r in rows] == [
        ("1", "SMC"), ("1", "SOB"), ("1", "SOB+RFNR"), ("2", "SMC"), ("2", "SOB"), ("2", "SOB+RFNR")]
    for r in rows:
        for key in ("rms_e_rad", "peak_abs_e_rad", "rms_e_last_period_rad", "peak_abs_e_last_period_rad",
                    "rms_z_minus_z_hat_rad", "rms_u_Nm", "peak_abs_u_Nm", "peak_abs_du_Nm", "wall_time_s"):
            assert np.isfinite(float(r[key])) and float(r[key]) >= 0, (r["mode_name"], key)
        assert float(r["peak_abs_e_rad"]) >= float(r["rms_e_rad"]) > 0
    # The summary is the metrics of the traces written beside it (values written round-trip exact).
    tr = read_traces_csv(out / "runs" / "case2_sob_rfnr.csv")
    assert list(tr) == COLUMNS and len(tr["time"]) == 501
    m = M.run_metrics(tr)
    assert float(rows[5]["rms_e_rad"]) == m["rms_e"]
    assert float(rows[5]["peak_abs_du_Nm"]) == m["peak_du"]


EXPECTED_FIGURES = ["fig06_case1_smc_tracking", "fig07_case1_sob_tracking", "fig08_case1_sob_z",
                    "fig09_case1_sob_rfnr_tracking", "fig10_case1_sob_rfnr_z", "fig11_case1_sob_rfnr_errors",
                    "fig12_case2_sob_z", "fig13_case2_sob_rfnr_z", "fig14_case2_sob_vs_sob_rfnr_errors",
                    "fig15_case2_control_input", "compare_case1_abs_error_log", "compare_case2_abs_error_log"]


def test_study_writes_valid_pngs(short_study):
    out, _ = short_study
    found = sorted(p.stem for p in (out / "figures").glob("*.png"))
    assert found == sorted(EXPECTED_FIGURES)
    for name in EXPECTED_FIGURES:
        data = (out / "figures" / f"{name}.png").read_bytes()
        assert data[:8] == PNG_MAGIC, name
        assert len(data) > 20_000, (name, len(data))
        # IHDR: width and height of a readable figure (9 in wide at 110 dpi).
        width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        assert width >= 900 and height >= 500, (name, width, height)
    assert len(list((out / "runs").glob("*.csv"))) == 6
