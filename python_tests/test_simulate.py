"""End-to-end runs with fmpy.simulate_fmu.

Runs use the FMU extracted once per session, so a rebuild of dist/ mid-session cannot mix versions.
"""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.fmu import DEFAULT_STEP

OUTPUTS = ["q", "qdot", "z", "T_f", "q_meas"]
H_STEP = DEFAULT_STEP


def table(**columns):
    """Structured input table; columns are lists of (time, value) pairs sharing one time grid."""
    times = [t for t, _ in next(iter(columns.values()))]
    dtype = [("time", np.float64)] + [(n, np.float64) for n in columns]
    rows = [tuple([t] + [columns[n][i][1] for n in columns]) for i, t in enumerate(times)]
    return np.array(rows, dtype=dtype)


def sim(fmu_dir, input=None, start_values=None, stop_time=20.0):
    return simulate_fmu(fmu_dir, stop_time=stop_time, step_size=H_STEP, output_interval=H_STEP,
                        input=input, start_values=start_values or {}, output=OUTPUTS)


def step_input(amplitude, t_step=1.0, t_end=20.0):
    return table(u=[(0.0, 0.0), (t_step, 0.0), (t_step, amplitude), (t_end, amplitude)],
                 T_load=[(0.0, 0.0), (t_step, 0.0), (t_step, 0.0), (t_end, 0.0)])


def test_default_experiment_runs_finite_and_rests(unzipdir, md):
    # start/stop from the DefaultExperiment (0..20 s); fmpy would coarsen the output interval
    # to <= 1000 points, so pass the declared step explicitly.
    res = simulate_fmu(unzipdir, output=OUTPUTS, output_interval=float(md.defaultExperiment.stepSize))
    assert res["time"][0] == 0.0
    assert res["time"][-1] == pytest.approx(20.0, abs=1e-9)
    assert np.allclose(np.diff(res["time"]), H_STEP, rtol=0, atol=1e-9)
    for name in OUTPUTS:
        assert np.all(np.isfinite(res[name])), name
        # u = 0, T_load = 0, zero initial state: the shaft stays exactly at rest
        assert np.all(res[name] == 0.0), f"{name} moved at rest: max |{name}| = {np.max(np.abs(res[name]))}"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_torque_step_above_breakaway_moves_shaft(unzipdir, sign):
    res = sim(unzipdir, input=step_input(sign * 0.15))
    q, qdot, t = res["q"], res["qdot"], res["time"]
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))
    assert np.all(q[t <= 1.0 - 1e-9] == 0.0), "shaft moved before the step"
    # 0.15 N.m > T_s = 0.11 N.m: slips; steady speed (0.15 - 0.088)/0.05 = 1.24 rad/s
    assert sign * q[-1] > 5.0, q[-1]
    assert sign * qdot[-1] > 0.5, qdot[-1]
    print(f"step {sign * 0.15:+.2f} N.m: q(20) = {q[-1]:.6f} rad, qdot(20) = {qdot[-1]:.6f} rad/s")


def test_torque_below_breakaway_sticks(unzipdir):
    """0.05 N.m < T_c: pre-sliding only, bounded displacement of about T/sigma0."""
    res = sim(unzipdir, input=step_input(0.05))
    assert np.max(np.abs(res["q"])) < 1e-2
    assert abs(res["qdot"][-1]) < 1e-6


# Inputs are given as start values, without an input table: fmpy's interpolation of a
# constant column is not exact in floating point and would blur a bit-identity check.
def test_t_load_adds_to_u(unzipdir):
    run = lambda u, t_load: sim(unzipdir, start_values={"u": u, "T_load": t_load})
    a = run(0.1, 0.05)
    b = run(0.1 + 0.05, 0.0)  # the same double the FMU should form as u + T_load
    c = run(0.0, 0.1 + 0.05)
    d = run(0.15, 0.0)  # 0.15 != 0.1 + 0.05 in binary (2.8e-17 apart)
    assert abs(a["q"][-1]) > 5.0
    for name in OUTPUTS:
        scale = max(1.0, np.max(np.abs(b[name])))
        for other, label in ((a, "u=0.1,T_load=0.05"), (c, "u=0,T_load=0.15")):
            diff = np.max(np.abs(other[name] - b[name]))
            print(f"{label} vs u=0.1+0.05: max |d{name}| = {diff:.3e} (bit-identical: {diff == 0})")
            assert diff <= 1e-15 * scale, f"{label}: {name} differs by {diff}"
        # u = 0.15 is another double (2.8e-17 away): the adaptive integrator may then take other
        # sub-steps, so the runs agree only to the integration tolerance, not bit for bit.
        # (T_f is left out: sigma1*zdot amplifies a state difference by sigma1*|qdot|/g ~ 6e3.)
        if name == "T_f":
            continue
        diff = np.max(np.abs(d[name] - b[name]))
        print(f"u=0.15 vs u=0.1+0.05: max |d{name}| = {diff:.3e}")
        assert diff <= 1e-9 * scale, name


def test_encoder_quantisation(unzipdir):
    counts = 10000
    res = sim(unzipdir, input=step_input(0.15), start_values={"encoder_counts": counts})
    q, qm = res["q"], res["q_meas"]
    quantum = 2 * math.pi / counts
    assert np.max(np.abs(q)) > 100 * quantum
    assert np.all(np.abs(qm - q) <= quantum * (1 + 1e-12)), np.max(np.abs(qm - q))
    n = qm / quantum
    assert np.all(np.abs(n - np.round(n)) <= 1e-9 * np.maximum(1.0, np.abs(n))), "q_meas not a multiple of 2*pi/counts"
    assert len(np.unique(qm)) > 100


def test_ideal_encoder_equals_q(unzipdir):
    res = sim(unzipdir, input=step_input(0.15), start_values={"encoder_counts": 0})
    assert np.array_equal(res["q_meas"], res["q"])
