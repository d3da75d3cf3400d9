"""Closed loop of the two FMUs (fmpy, Gauss-Seidel, 4 ms): the paper's qualitative
claims as ratios, 3 modes x 2 cases over 40 s."""

import numpy as np
import pytest

from cosim import ChangeRefused, closed_loop
from cosim import friction_step as FS
from cosim.fmu import DEFAULT_STEP, declared
from cosim.metrics import tracking_error

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
STOP, STEP = 40.0, DEFAULT_STEP


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def max_du_after(run, t_from=1.0):
    t, u = run["time"], run["ctrl.u"]
    return float(np.max(np.abs(np.diff(u))[t[1:] > t_from]))


@pytest.fixture(scope="module")
def runs():
    return {(mode, case): closed_loop(stop=STOP, step=STEP, mode=mode, case=case)
            for case in (1, 2) for mode in MODES}


def test_print_error_table(runs):
    print("\ncase  mode       RMS e (0-40)  peak |e| (0-40)  RMS e (20-40)  peak |e| (20-40)  "
          "RMS(z-z_hat)/RMS(z)  max|du| after 1 s")
    for (mode, case), r in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        e, t = r["ctrl.e"], r["time"]
        late = t >= 20.0
        z_err = rms(r["plant.z"] - r["ctrl.z_hat"]) / rms(r["plant.z"])
        print(f"{case:>4}  {MODES[mode]:<9}  {rms(e):12.3e}  {np.abs(e).max():15.3e}  "
              f"{rms(e[late]):13.3e}  {np.abs(e[late]).max():16.3e}  {z_err:19.3e}  {max_du_after(r):.3e}")
    for r in runs.values():
        for key, trace in r.items():
            if key != "messages":
                assert np.all(np.isfinite(trace)), key


def test_case1_observer_beats_smc_by_100x(runs):
    smc = rms(runs[(0, 1)]["ctrl.e"])
    assert smc > 100 * rms(runs[(1, 1)]["ctrl.e"])
    assert smc > 100 * rms(runs[(2, 1)]["ctrl.e"])
    # SMC leaves a visible error (docs/paper-notes.md: about 1e-3 rad peak).
    assert np.abs(runs[(0, 1)]["ctrl.e"]).max() > 3e-4


def test_case1_z_hat_tracks_z(runs):
    r = runs[(1, 1)]
    assert rms(r["plant.z"] - r["ctrl.z_hat"]) < 0.01 * rms(r["plant.z"])


def test_case2_rfnr_beats_sob(runs):
    late = runs[(1, 2)]["time"] >= 20.0
    sob, rfnr = runs[(1, 2)]["ctrl.e"][late], runs[(2, 2)]["ctrl.e"][late]
    assert rms(sob) > 10 * rms(rfnr)
    assert np.abs(sob).max() > 5 * np.abs(rfnr).max()
    # ... with the same control effort (Fig. 15).
    u_sob, u_rfnr = runs[(1, 2)]["ctrl.u"][late], runs[(2, 2)]["ctrl.u"][late]
    assert abs(rms(u_sob) - rms(u_rfnr)) < 0.1 * rms(u_sob)


def test_no_chattering_at_defaults(runs):
    for (mode, case), r in runs.items():
        assert max_du_after(r) < 0.05, (MODES[mode], case)


@pytest.mark.parametrize("mode", [1, 2])
def test_beta_outside_window_is_detected(mode):
    """beta = 10 at 4 ms lies outside the working window: the same metric catches it."""
    r = closed_loop(stop=10.0, step=STEP, mode=mode, controller_values={"beta": 10.0})
    assert max_du_after(r) > 0.05
    assert np.all(np.abs(r["ctrl.u"]) <= 3.0)


def test_quarter_communication_step_gives_the_same_loop():
    """States advance once per sample_period, so h = Ts/4 reproduces h = Ts at the samples,
    and u changes only at sample instants."""
    coarse = closed_loop(stop=4.0, step=STEP, mode=2)
    fine = closed_loop(stop=4.0, step=0.001, mode=2)
    u_fine = fine["ctrl.u"]
    assert np.max(np.abs(fine["ctrl.u"][::4] - coarse["ctrl.u"])) < 1e-9
    assert np.max(np.abs(fine["plant.q"][::4] - coarse["plant.q"])) < 1e-11
    # Between sample instants the command is held exactly.
    for offset in (1, 2, 3):
        np.testing.assert_array_equal(u_fine[offset::4], u_fine[0::4][: len(u_fine[offset::4])])


def test_slow_master_runs_due_samples_and_warns_once():
    r = closed_loop(stop=2.4, step=0.012, mode=2)
    warnings = [m for m in r["messages"] if m[0] == 1]
    assert len(warnings) == 1, warnings
    assert "sample_period" in warnings[0][2]
    # Three samples per step see the same held inputs: the loop degrades (the observer
    # integrates stale measurements), but the command stays finite and within the limits.
    assert np.all(np.isfinite(r["ctrl.u"])) and np.all(np.abs(r["ctrl.u"]) <= 3.0)


# ---- computation_delay = 1: the same loop in every master ------------------------------

def true_rms(run, t_from=0.0):
    """RMS of q_d - q of the plant (the controller's e is at the predicted state here)."""
    late = run["time"] >= t_from
    return rms(tracking_error(run)[late])


@pytest.fixture(scope="module")
def delayed():
    """{(scheme, mode, case): traces} with computation_delay = 1, both masters."""
    return {(scheme, mode, case): closed_loop(stop=STOP, step=STEP, mode=mode, case=case, scheme=scheme,
                                              controller_values={"computation_delay": 1})
            for scheme in ("gauss-seidel", "jacobi") for case in (1, 2) for mode in MODES}


def test_delay1_gauss_seidel_and_jacobi_give_identical_traces(delayed):
    for mode in MODES:
        for case in (1, 2):
            gs, jac = delayed[("gauss-seidel", mode, case)], delayed[("jacobi", mode, case)]
            assert set(gs) == set(jac)
            for key in gs:
                if key != "messages":
                    assert np.array_equal(gs[key], jac[key]), (MODES[mode], case, key)
            assert gs["messages"] == [] and jac["messages"] == []


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_delay1_meets_the_paper_ordering(delayed, scheme):
    e = {(mode, case): true_rms(delayed[(scheme, mode, case)]) for mode in MODES for case in (1, 2)}
    for mode in (1, 2):
        assert e[(mode, 1)] <= 2e-5, MODES[mode]
        assert e[(0, 1)] >= 35 * e[(mode, 1)], MODES[mode]
    assert e[(2, 2)] <= 2e-5
    assert e[(1, 2)] >= 10 * e[(2, 2)]
    for (mode, case), r in ((k[1:], v) for k, v in delayed.items() if k[0] == scheme):
        assert max_du_after(r) <= 0.05, (MODES[mode], case)


def test_delay1_stays_close_to_the_undelayed_loop(delayed, runs):
    """The delay costs (almost) nothing: within 10 % of the undelayed RMS error."""
    for (mode, case), r in runs.items():
        assert true_rms(delayed[("gauss-seidel", mode, case)]) == pytest.approx(true_rms(r), rel=0.1)


def test_jacobi_without_delay_warns_once_and_chatters():
    r = closed_loop(stop=4.0, step=STEP, mode=2, scheme="jacobi")
    warnings = [m for m in r["messages"] if m[0] == 1]
    assert len(warnings) == 1, warnings
    assert "computation_delay = 1" in warnings[0][2] and "Jacobi" in warnings[0][2]
    assert max_du_after(r) > 0.05
    assert closed_loop(stop=4.0, step=STEP, mode=2)["messages"] == []  # never in Gauss-Seidel


# ---- parameters tuned during the run -------------------------------------------------------

def test_no_changes_leave_the_loop_unchanged():
    plain = closed_loop(stop=2.0, step=STEP, mode=2)
    empty = closed_loop(stop=2.0, step=STEP, mode=2, changes={})
    assert empty.pop("changes") == [] and "changes" not in plain
    for key in plain:
        if key != "messages":
            assert np.array_equal(plain[key], empty[key]), key


def test_changes_apply_at_the_first_point_at_or_after_their_time():
    r = closed_loop(stop=2.0, step=STEP, mode=2, changes={1.002: {"ctrl.beta": 40.0, "plant.T_load": 0.01}})
    t_applied = {t for t, _, _ in r["changes"]}
    assert len(t_applied) == 1 and t_applied.pop() == pytest.approx(1.004)
    assert sorted((name, v) for _, name, v in r["changes"]) == [("ctrl.beta", 40.0), ("plant.T_load", 0.01)]
    before = closed_loop(stop=2.0, step=STEP, mode=2)
    same = r["time"] <= 1.004 + 1e-9  # the outputs at the change's point come before its step
    np.testing.assert_array_equal(r["plant.q"][same], before["plant.q"][same])
    assert not np.array_equal(r["ctrl.u"], before["ctrl.u"])


@pytest.mark.parametrize("change, said", [
    ({"plant.T_c": 0.2}, f"T_s = {declared('LuGreBallScrew').start_values()['T_s']} must be >= T_c = 0.2"),  # alone it would exceed T_s
    ({"ctrl.u_max": -1.0}, "u_max"),
    ({"ctrl.J": 0.3}, "fixed parameter"),
    ({"ctrl.computation_delay": 1}, "fixed parameter"),
])
def test_a_refused_change_raises_with_the_fmus_message(change, said):
    with pytest.raises(ChangeRefused, match="refused") as info:
        closed_loop(stop=0.2, step=STEP, mode=2, changes={0.1: change})
    assert said in str(info.value)


def test_a_change_naming_nothing_fails_before_the_run():
    with pytest.raises(KeyError, match="no variable 'Tc'"):
        closed_loop(stop=0.2, step=STEP, changes={0.1: {"plant.Tc": 0.1}})
    with pytest.raises(KeyError, match="plant.NAME or ctrl.NAME"):
        closed_loop(stop=0.2, step=STEP, changes={0.1: {"T_c": 0.1}})
    with pytest.raises(ValueError, match="after the last communication point"):
        closed_loop(stop=0.2, step=STEP, changes={0.5: {"plant.T_c": 0.1}})


# ---- the friction step ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def friction_step_runs():
    """{(scheme, mode): traces} of case 1 with the friction doubled at 20 s, delay 1."""
    return {(scheme, mode): closed_loop(stop=STOP, step=STEP, mode=mode, case=1, scheme=scheme,
                                        controller_values={"computation_delay": 1}, changes=FS.changes())
            for scheme in ("gauss-seidel", "jacobi") for mode in MODES}


def test_friction_step_the_plant_reports_the_tuned_values(friction_step_runs):
    wanted = FS.changes()[FS.STEP_TIME]
    assert set(wanted) == {f"plant.{n}" for n in ("T_c", "T_s", "sigma0", "sigma1", "sigma2")}
    for r in friction_step_runs.values():
        assert {name: v for _, name, v in r["changes"]} == wanted
        assert {t for t, _, _ in r["changes"]} == {FS.STEP_TIME}


def test_friction_step_is_the_same_in_both_masters(friction_step_runs):
    for mode in MODES:
        gs, jac = friction_step_runs[("gauss-seidel", mode)], friction_step_runs[("jacobi", mode)]
        for key in gs:
            if key not in ("messages", "changes"):
                assert np.array_equal(gs[key], jac[key]), (MODES[mode], key)


def test_friction_step_sob_rfnr_recovers(friction_step_runs, delayed):
    """After the step the plant is case 2's: SOB+RFNR gets back within 2x of the error of a
    loop that had the doubled friction from the start, and within seconds."""
    step, settled = friction_step_runs[("gauss-seidel", 2)], delayed[("gauss-seidel", 2, 2)]
    m = FS.step_metrics(step["time"], tracking_error(step), tracking_error(settled), step["ctrl.u"], STOP)
    assert m["rms_e_before"] <= 2e-5  # case 1 until the step
    assert m["rms_e_end"] <= 2 * m["rms_e_settled_end"]
    assert m["rms_e_end"] <= 2e-5
    assert m["recovery_time"] <= 5.0
    assert m["peak_du_elsewhere"] <= 0.05
    # The friction step hits the loop: the error grows by orders of magnitude right after it.
    assert m["rms_e_just_after"] > 10 * m["rms_e_before"]
