"""The study runner `python -m cosim {run,study}`: the CLI end to end, the --set validation,
the summary metrics on synthetic traces with known values, the files a short study writes,
and the full study's rows (every master x computation_delay) and friction step against
the targets."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from cosim import friction_step as FS
from cosim import metrics as M
from cosim import study as S
from cosim.fmu import DEFAULT_STEP
from cosim.loop import CONTROLLER_FMU, CONTROLLER_OUTPUTS, PLANT_FMU, PLANT_OUTPUTS, ROOT
from cosim.study import SettingError, parse_mode, read_traces_csv, resolve_settings

COLUMNS = ["time"] + [f"plant.{n}" for n in PLANT_OUTPUTS] + [f"ctrl.{n}" for n in CONTROLLER_OUTPUTS]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
# The declared communication step (the controller's sample period), the grid of closed_loop's
# time column that the synthetic traces below imitate.
H = DEFAULT_STEP


def samples(stop: float) -> int:
    """The samples of a run from 0 to `stop` on the declared grid, both ends included."""
    return round(stop / H) + 1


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
    p = cosim("run", "--mode", "SOB", "--case", "2", "--stop", 1, "--step", H,
              "--set", "beta=50", "--set", "plant.T_load=0.001", "--set", "ctrl.J=0.25", "--out", out)
    assert p.returncode == 0, p.stderr
    with open(out, newline="") as f:
        header = next(csv.reader(f))
    assert header == COLUMNS
    tr = read_traces_csv(out)
    assert len(tr["time"]) == samples(1.0)
    np.testing.assert_allclose(tr["time"], np.arange(samples(1.0)) * H, rtol=0, atol=1e-12)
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
    A = 0.37
    t = np.arange(samples(40.0) - 1) * H  # two whole periods of 20 s, end point excluded
    x = A * np.sin(2 * np.pi * 0.05 * t)
    assert M.rms(x) == pytest.approx(A / np.sqrt(2), rel=1e-12)
    assert M.peak(x) == pytest.approx(A, rel=1e-12)  # the crest at t = 5 s is a sample
    assert M.peak(-x) == pytest.approx(A, rel=1e-12)
    assert M.rms(np.full(7, -2.5)) == 2.5
    assert np.isnan(M.rms([])) and np.isnan(M.peak([]))


def test_last_period_selects_the_last_20_s():
    t = np.arange(samples(40.0)) * H  # 0 .. 40 s, as closed_loop's time column
    late = M.last_period(t, 20.0)
    assert late.sum() == samples(20.0)
    assert t[late][0] == pytest.approx(20.0) and t[late][-1] == pytest.approx(40.0)
    # A run shorter than one period: everything.
    assert M.last_period(t[:samples(2.0)], 20.0).all()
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
    t = np.arange(samples(40.0)) * H
    e = 2e-4 * np.sin(2 * np.pi * 0.05 * t) * (t >= 20.0 - 1e-9) + 1e-3 * np.sin(2 * np.pi * 0.05 * t) * (t < 20 - 1e-9)
    u = np.where(t >= 10.0, 0.3, -0.1)
    z = 1e-3 * np.ones_like(t)
    m = M.run_metrics({"time": t, "ctrl.e": e, "ctrl.u": u, "plant.z": z, "ctrl.z_hat": z - 5e-6})
    assert m["peak_e"] == pytest.approx(1e-3, rel=1e-9)
    assert m["peak_e_last"] == pytest.approx(2e-4, rel=1e-9)
    assert m["rms_e_last"] == pytest.approx(2e-4 / np.sqrt(2), rel=1e-3)  # samples(20.0) incl. both ends
    assert m["rms_z_err"] == pytest.approx(5e-6, rel=1e-9)
    assert m["peak_u"] == 0.3 and m["peak_du"] == pytest.approx(0.4)
    assert m["rms_u"] == pytest.approx(np.sqrt(np.mean(u ** 2)))


def test_run_metrics_use_the_true_error_when_q_d_and_q_are_there():
    t = np.arange(samples(8.0)) * H
    q_d = 0.2 * np.sin(2 * np.pi * 0.05 * t)
    q = q_d - 1e-5
    stale = np.full_like(t, 7.0)  # a ctrl.e that is not q_d - q (predicted, or read too early)
    z = 1e-3 * np.sin(t)
    base = {"time": t, "ctrl.u": 0 * t, "plant.z": z, "ctrl.z_hat": 0.9 * z, "ctrl.e": stale}
    m = M.run_metrics({**base, "ctrl.q_d": q_d, "plant.q": q})
    assert m["rms_e"] == pytest.approx(1e-5, rel=1e-6) and m["peak_e"] == pytest.approx(1e-5, rel=1e-6)
    assert M.run_metrics(base)["rms_e"] == 7.0  # without them: the controller's e
    assert m["rms_z_err_rel"] == pytest.approx(0.1, rel=1e-12)


def test_peak_du_after_leaves_out_the_start_and_windows():
    t = np.arange(samples(4.0)) * H  # 0 .. 4 s
    u = np.where(t > 0.5, 1.0, 0.0) + np.where(t > 2.0, 0.01, 0.0) + np.where(t > 3.0, 0.2, 0.0)
    assert M.peak_du_after(t, u) == pytest.approx(0.2)
    assert M.peak_du_after(t, u, 1.0, 3.0) == pytest.approx(0.01)
    assert M.peak_du_after(t, u, 0.0) == pytest.approx(1.0)
    assert M.peak_du_after(t, u, 5.0) == 0.0


def test_recovery_time_against_a_settled_reference():
    t = np.arange(samples(40.0)) * H
    settled = 1e-6 * (1 + np.abs(np.sin(2 * np.pi * 0.05 * t)))
    # 100x the settled error at the step (t = 20 s), decaying with 0.5 s: within 2x after 0.5*ln(99) s,
    # give or take the half-second moving window.
    e = settled * (1 + 99 * np.exp(-(t - 20.0) / 0.5) * (t >= 20.0))
    tr = M.recovery_time(t, e, settled, 20.0, window_s=1.0, factor=2.0)
    assert 0.5 * np.log(99) - 0.5 < tr < 0.5 * np.log(99) + 0.5
    assert M.recovery_time(t, settled, settled, 20.0) == 0.0
    assert np.isnan(M.recovery_time(t, 3 * settled, settled, 20.0))
    # A loop that looks recovered, then departs again, recovers only after the last departure.
    bump = np.where((t > 30.0) & (t < 31.0), 10.0, 1.0)
    assert M.recovery_time(t, settled * bump, settled, 20.0) == pytest.approx(11.5, abs=0.2)


# ---- python -m cosim study ----------------------------------------------------------------

SETTINGS = [(m, d) for m in ("gauss-seidel", "jacobi", "plant-first") for d in (0, 1)]
ROWS = [(m, d, c, mode) for m, d in SETTINGS for c in (1, 2) for mode in ("SMC", "SOB", "SOB+RFNR")]


@pytest.fixture(scope="module")
def short_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    p = cosim("study", "--stop", 2, "--out", out, timeout=300)
    assert p.returncode == 0, p.stderr
    return out, p


def summary_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def table_rows(stdout):
    """The summary's body rows as lists of cells."""
    return [[c.strip() for c in line.strip("|").split("|")] for line in stdout.splitlines()
            if line.startswith(("| gauss-seidel ", "| jacobi ", "| plant-first "))]


def test_study_prints_progress_and_the_table(short_study):
    _, p = short_study
    progress = [line for line in p.stderr.splitlines() if line.startswith("[")]
    assert [line.split("]")[0] + "]" for line in progress] == [f"[{i}/36]" for i in range(1, 37)]
    assert "gauss-seidel delay 0 case 1 SOB+RFNR" in " ".join(progress[2].split())
    assert "FMU warning" in progress[12] and "FMU warning" not in progress[18]  # jacobi: delay 0, 1
    assert not any("FMU warning" in line for line in progress[24:])  # plant-first with input_timing 1
    assert "friction step skipped" in p.stderr  # a 2 s run cannot hold the step at 20 s
    rows = table_rows(p.stdout)
    assert [tuple(r[:4]) for r in rows] == [(m, str(d), str(c), mode) for m, d, c, mode in ROWS]
    header = next(line for line in p.stdout.splitlines() if line.startswith("| master"))
    for title in ("RMS e [rad]", "peak abs(e) [rad]", "RMS e, last period [rad]", "RMS(z - z_hat)/RMS(z)",
                  "RMS u [N.m]", "max abs(du) after 1 s [N.m]"):
        assert f" {title} " in header, title
    # Padded: every line of the table has the same length, so it reads as a table in a terminal.
    lines = p.stdout.splitlines()
    start = lines.index(header)
    table = lines[start:start + 2 + len(ROWS)]
    assert all(line.startswith("|") for line in table)
    assert len({len(line) for line in table}) == 1
    # The sensing rows and the RFNN learning rows follow, each table padded alike.
    for title in ("| case | mode ", "| RFNN "):
        head = next(i for i, line in enumerate(lines) if line.startswith(title))
        block = [line for line in lines[head:] if line.startswith("|")][:2 + (6 if "case" in title else 2)]
        assert len({len(line) for line in block}) == 1, title
    assert "sensing: case 1 SOB+RFNR 40000 counts, observer" in " ".join(p.stderr.split())


def test_study_writes_summary_md_and_csv(short_study):
    out, p = short_study
    md = (out / "summary.md").read_text()
    assert md.strip() and md in p.stdout
    rows = summary_rows(out / "summary.csv")
    assert [(r["master"], int(r["computation_delay"]), int(r["case"]), r["mode_name"]) for r in rows] == ROWS
    for r in rows:
        for key in ("rms_e_rad", "peak_abs_e_rad", "rms_e_last_period_rad", "peak_abs_e_last_period_rad",
                    "rms_z_minus_z_hat_rad", "rms_z_minus_z_hat_over_rms_z", "rms_u_Nm", "peak_abs_u_Nm",
                    "peak_abs_du_Nm", "max_abs_du_after_1s_Nm", "wall_time_s"):
            assert np.isfinite(float(r[key])) and float(r[key]) >= 0, (r["mode_name"], key)
        assert float(r["peak_abs_e_rad"]) >= float(r["rms_e_rad"]) > 0
    # The summary is the metrics of the traces written beside it (values written round-trip exact).
    for i, setting in ((5, "gauss-seidel_delay0"), (23, "jacobi_delay1")):
        tr = read_traces_csv(out / "runs" / setting / "case2_sob_rfnr.csv")
        assert list(tr) == COLUMNS and len(tr["time"]) == 501
        m = M.run_metrics(tr)
        assert float(rows[i]["rms_e_rad"]) == m["rms_e"]
        assert float(rows[i]["max_abs_du_after_1s_Nm"]) == m["peak_du_after_1s"]
        # The error is the plant's q_d - q, not the controller's e output.
        assert m["rms_e"] == M.rms(tr["ctrl.q_d"] - tr["plant.q"])


EXPECTED_FIGURES = ["sample_periods_rms_e", "fig06_case1_smc_tracking", "fig07_case1_sob_tracking", "fig08_case1_sob_z",
                    "fig09_case1_sob_rfnr_tracking", "fig10_case1_sob_rfnr_z", "fig11_case1_sob_rfnr_errors",
                    "fig12_case2_sob_z", "fig13_case2_sob_rfnr_z", "fig14_case2_sob_vs_sob_rfnr_errors",
                    "fig15_case2_control_input", "compare_case1_abs_error_log", "compare_case2_abs_error_log",
                    "masters_case2_abs_error_log", "sensing_case1_abs_error_log", "baselines_rms_e"]


def assert_readable_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, path.name
    assert len(data) > 20_000, (path.name, len(data))
    # IHDR: width and height of a readable figure (9 in wide at 110 dpi).
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 900 and height >= 500, (path.name, width, height)


def test_study_writes_valid_pngs(short_study):
    out, _ = short_study
    found = sorted(p.stem for p in (out / "figures").glob("*.png"))
    assert found == sorted(EXPECTED_FIGURES)
    for name in EXPECTED_FIGURES:
        assert_readable_png(out / "figures" / f"{name}.png")
    assert len(list((out / "runs").glob("*/*.csv"))) == 36


def test_study_restricted_to_one_master_and_delay(tmp_path):
    p = cosim("study", "--stop", 1, "--masters", "jacobi", "--delays", "1", "--no-figures", "--no-traces",
              "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    assert [tuple(r[:2]) for r in table_rows(p.stdout)] == [("jacobi", "1")] * 6
    assert [(r["master"], r["computation_delay"]) for r in summary_rows(tmp_path / "summary.csv")] == \
        [("jacobi", "1")] * 6
    assert not (tmp_path / "figures").exists() and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("args, said", [
    (["--masters", "parallel"], "unknown master parallel"),
    (["--masters", ""], "unknown master"),
    (["--delays", "2"], "unknown computation_delay 2"),
])
def test_study_rejects_bad_masters_and_delays(tmp_path, args, said):
    p = cosim("study", "--stop", 0.1, *args, "--out", tmp_path)
    assert p.returncode != 0 and said in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert not (tmp_path / "summary.md").exists()


def test_parse_masters_and_delays():
    assert S.parse_masters("jacobi,GS") == ("gauss-seidel", "jacobi")
    assert S.parse_masters("gauss-seidel") == ("gauss-seidel",)
    assert S.parse_delays("1,0") == (0, 1)


# ---- the full study: every master x computation_delay, the friction step ------------------

@pytest.fixture(scope="module")
def full_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("full_study")
    return out, S.study(out=out, figures=False, traces_csv=False, progress=None)


def rms_e(result, master, delay, case, mode):
    (run,) = [r for r in result["runs"] if (r.master, r.delay, r.case, r.mode) == (master, delay, case, mode)]
    return run.metrics["rms_e"]


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_full_study_delay1_meets_the_targets(full_study, master):
    _, result = full_study
    e = {(c, m): rms_e(result, master, 1, c, m) for c in (1, 2) for m in (0, 1, 2)}
    for mode in (1, 2):
        assert e[(1, mode)] <= 2e-5 and e[(1, 0)] >= 35 * e[(1, mode)], mode
    assert e[(2, 2)] <= 2e-5 and e[(2, 1)] >= 10 * e[(2, 2)]
    for r in result["runs"]:
        if r.master == master and r.delay == 1:
            assert r.metrics["peak_du_after_1s"] <= 0.05, (r.case, r.label)
            assert r.warnings() == []


def test_full_study_delay1_rows_are_the_same_in_both_masters(full_study):
    _, result = full_study
    by_key = {(r.master, r.delay, r.case, r.mode): r.metrics for r in result["runs"]}
    for c in (1, 2):
        for m in (0, 1, 2):
            assert by_key[("gauss-seidel", 1, c, m)] == by_key[("jacobi", 1, c, m)]


def test_full_study_plant_first_rows_are_the_gauss_seidel_rows(full_study):
    """A plant-first sequential master with input_timing = 1 gives the Gauss-Seidel loop (issue 18)."""
    _, result = full_study
    by_key = {(r.master, r.delay, r.case, r.mode): r.metrics for r in result["runs"]}
    for d in (0, 1):
        for c in (1, 2):
            for m in (0, 1, 2):
                got, want = by_key[("plant-first", d, c, m)]["rms_e"], by_key[("gauss-seidel", d, c, m)]["rms_e"]
                assert got == pytest.approx(want, rel=0.05), (d, c, m)
    assert "### Sample periods" in result["markdown"]


def test_full_study_gauss_seidel_delay0_rows_are_todays(full_study):
    """The rows of the paper's setting as committed in docs/summary.md before the master became a
    dimension (RMS e, peak, last-period RMS: 4 digits)."""
    _, result = full_study
    before = {(1, 0): (6.916e-04, 1.382e-03, 6.658e-04), (1, 1): (4.009e-07, 1.784e-06, 3.801e-07),
              (1, 2): (1.050e-07, 7.712e-07, 9.673e-08), (2, 0): (6.935e-04, 1.277e-03, 6.903e-04),
              (2, 1): (4.530e-04, 1.051e-03, 4.488e-04), (2, 2): (5.969e-06, 3.691e-05, 5.600e-06)}
    for r in result["runs"]:
        if (r.master, r.delay) == ("gauss-seidel", 0):
            got = tuple(float(f"{r.metrics[k]:.3e}") for k in ("rms_e", "peak_e", "rms_e_last"))
            assert got == before[(r.case, r.mode)], (r.case, r.label)
            assert r.metrics["rms_e"] == M.rms(r.traces["ctrl.e"])  # = the controller's e, bit for bit


def test_full_study_jacobi_delay0_is_flagged_and_chatters(full_study):
    _, result = full_study
    for r in result["runs"]:
        if (r.master, r.delay) == ("jacobi", 0):
            assert len(r.warnings()) == 1 and "computation_delay = 1" in r.warnings()[0]
            if r.mode in (1, 2):
                assert r.metrics["peak_du_after_1s"] > 1.0, (r.case, r.label)
    assert "FMU warnings logged in: jacobi, delay 0" in result["markdown"]


def test_full_study_friction_step(full_study, tmp_path):
    out, result = full_study
    steps = {s.run.mode: s for s in result["step_runs"]}
    assert sorted(steps) == [0, 1, 2]
    for s in steps.values():
        assert (s.run.master, s.run.delay, s.run.case) == (FS.MASTER, FS.COMPUTATION_DELAY, 1)
        assert (s.settled.master, s.settled.delay, s.settled.case) == (FS.MASTER, FS.COMPUTATION_DELAY, 2)
        assert {name: v for _, name, v in s.run.traces["changes"]} == FS.changes()[FS.STEP_TIME]
        assert s.metrics["peak_du_elsewhere"] <= 0.05, s.run.label
    m = steps[2].metrics
    assert m["rms_e_end"] <= 2 * m["rms_e_settled_end"] and m["rms_e_end"] <= 2e-5
    assert m["recovery_time"] <= 5.0
    assert 10 * m["rms_e_end"] <= steps[1].metrics["rms_e_end"]  # the adaptation pays off after the step too
    # The friction-step section: its text, then its table, up to the next section.
    section = result["markdown"].split("Friction step", 1)[1].split("\n\n")
    step_table = next(part for part in section if part.startswith("|"))
    assert [line.split("|")[1].strip() for line in step_table.splitlines() if line.startswith("| S")] == \
        ["SMC", "SOB", "SOB+RFNR"]
    rows = summary_rows(out / "friction_step.csv")
    assert [r["mode_name"] for r in rows] == ["SMC", "SOB", "SOB+RFNR"]
    assert float(rows[2]["recovery_time_s"]) == m["recovery_time"]
    from cosim.figures import friction_step_figure
    path = friction_step_figure({k: s.run.traces for k, s in steps.items()},
                                {k: s.settled.traces for k, s in steps.items()}, FS.STEP_TIME,
                                tmp_path / "friction_step.png")
    assert_readable_png(path)


# ---- sensing: the loop on plant.q_meas -----------------------------------------------------

def test_loop_on_q_meas_of_an_ideal_encoder_is_the_contract_loop():
    """position_output="q_meas" with encoder_counts = 0 (q_meas = q) is the default loop bit for bit."""
    from cosim.loop import closed_loop
    a = closed_loop(stop=2.0, mode=2, case=2)
    b = closed_loop(stop=2.0, mode=2, case=2, position_output="q_meas")
    for key in a:
        if key != "messages":
            assert np.array_equal(a[key], b[key]), key


def test_loop_on_q_meas_uses_the_encoder_and_the_velocity_source():
    from cosim import sensing as SN
    ideal = SN.run_sensing(1, 1, 0, 2, stop=4.0)
    coarse = SN.run_sensing(1, 1, 4000, 2, stop=4.0)
    q_meas, res = coarse.traces["plant.q_meas"], 2 * np.pi / 4000
    assert np.allclose(q_meas / res, np.round(q_meas / res), atol=1e-6)  # whole counts
    assert np.all((coarse.traces["plant.q"] - q_meas >= -1e-12) & (coarse.traces["plant.q"] - q_meas < res))
    # Coarser encoder, larger error; both bounded by the observer (no runaway).
    assert ideal.metrics["rms_e"] < coarse.metrics["rms_e"] < 10 * SN.quantisation_floor(4000)


def test_sensing_command_writes_its_table_and_figure(tmp_path):
    p = cosim("sensing", "--stop", 1, "--out", tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = summary_rows(tmp_path / "sensing.csv")
    assert len(rows) == 2 * 6 * 4 * 2
    assert {(r["encoder_counts"], r["velocity_source"]) for r in rows} == {
        (str(n), str(s)) for n in (0, 40000, 10000, 4000) for s in (1, 2)}
    assert all(np.isfinite(float(r["rms_e_rad"])) for r in rows)
    assert (tmp_path / "sensing.md").read_text() in p.stdout
    assert_readable_png(tmp_path / "figures" / "sensing_case1_abs_error_log.png")


def test_full_study_baselines_beside_the_paper_at_the_same_effort(full_study):
    """Issue "Beyond the paper": modes 3-5 in the study beside modes 0-2, compared at the same
    control effort, and what they show (docs/study.md): with the right friction model the
    paper's observer beats the PID, with doubled friction the PID wins; the learned map is no
    worse than 2x SOB+RFNR in case 1."""
    out, result = full_study
    base = {(r.case, r.mode): r.metrics for r in result["baseline_runs"]}
    assert sorted(base) == [(c, m) for c in (1, 2) for m in (3, 4, 5)]
    paper = {(r.case, r.mode): r.metrics for r in result["runs"] if (r.master, r.delay) == ("gauss-seidel", 0)}
    for (case, mode), m in base.items():
        assert abs(m["rms_u"] / paper[(case, 2)]["rms_u"] - 1) <= 0.02, (case, mode)
        # No chattering (that is ~6 N.m); the map's tables switch at qdot_d = 0, where both are
        # near 0, so it is as smooth as the baselines.
        assert m["peak_du_after_1s"] <= 0.05, (case, mode)
    assert paper[(1, 2)]["rms_e"] * 4 <= base[(1, 4)]["rms_e"]  # case 1: SOB+RFNR beats the PID
    assert base[(2, 4)]["rms_e"] * 3 <= paper[(2, 2)]["rms_e"]  # case 2: the PID beats SOB+RFNR
    assert base[(1, 5)]["rms_e"] <= 2 * paper[(1, 2)]["rms_e"]
    assert base[(2, 5)]["rms_e"] < paper[(2, 2)]["rms_e"]
    assert "Beyond the paper" in result["markdown"] and "| PID+FF " in result["markdown"]
    rows = summary_rows(out / "baselines.csv")
    assert [(r["case"], r["label"]) for r in rows] == [
        (str(c), S.ALL_MODES[m]) for c in (1, 2) for m in range(6)]
