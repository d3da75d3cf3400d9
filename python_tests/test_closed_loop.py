"""Closed loop of the two FMUs (fmpy, Gauss-Seidel, 4 ms): the paper's qualitative
claims as ratios, 3 modes x 2 cases over 40 s."""

import numpy as np
import pytest

from cosim import closed_loop

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
STOP, STEP = 40.0, 0.004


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
    # SMC leaves a visible error (PAPER_NOTES: about 1e-3 rad peak).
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
    coarse = closed_loop(stop=4.0, step=0.004, mode=2)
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
