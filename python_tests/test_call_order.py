"""Call order of the master and FrictionController's computation_delay (fmpy).

Two orders at a communication point t_k of the loop plant.q, plant.qdot -> ctrl, ctrl.u -> plant:
- Gauss-Seidel: set the controller's inputs of t_k, read u, set plant.u, doStep both;
- Jacobi: read u (and the plant's outputs), then set the inputs of t_k, doStep both.
With computation_delay = 0 (direct feedthrough) the Jacobi order hands the plant a u evaluated
from the inputs of t_k-1; the controller notices (the inputs changed between the read of u and
doStep), logs ONE warning (logStatusWarning, naming "Jacobi" and "computation_delay = 1") per
instance, and every doStep of that pattern returns fmi2Warning. With computation_delay = 1 no
output depends on the inputs of the same instant: both orders run the same loop bit for bit, and
nothing is reported.
"""

import numpy as np
import pytest

import fmu_helpers as H
from cosim import closed_loop
from cosim.fmu import declared

MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR"}
SP = float(declared("FrictionController").vars["sample_period"].start)  # the controller's default
CTRL_IN = ("q", "qdot")


def jacobi_warnings(messages):
    """The call-order diagnostics among cosim.closed_loop's messages (status, category, text)."""
    return [m for m in messages if "Jacobi" in m[2]]


# ---------------------------------------------------------------- the diagnostic over cosim.closed_loop
@pytest.mark.parametrize("mode", list(MODES))
def test_jacobi_with_delay0_warns_exactly_once(mode):
    r = closed_loop(stop=4.0, step=SP, mode=mode, scheme="jacobi", controller_values={"computation_delay": 0})
    found = jacobi_warnings(r["messages"])
    assert len(found) == 1, r["messages"]
    status, category, text = found[0]
    assert status == H.WARNING and category == "logStatusWarning", found[0]
    assert "computation_delay = 1" in text, text
    # ... and it is the only message of either FMU.
    assert len(r["messages"]) == 1, r["messages"]


def test_jacobi_with_delay0_at_a_quarter_step_warns_exactly_once():
    r = closed_loop(stop=2.0, step=SP / 4, mode=2, scheme="jacobi", controller_values={"computation_delay": 0})
    assert len(jacobi_warnings(r["messages"])) == 1 and len(r["messages"]) == 1, r["messages"]


@pytest.mark.parametrize("scheme, delay", [("gauss-seidel", 0), ("gauss-seidel", 1), ("jacobi", 1)])
@pytest.mark.parametrize("mode", list(MODES))
def test_silent_in_gauss_seidel_and_with_delay1(mode, scheme, delay):
    for step in (SP, SP / 4):
        r = closed_loop(stop=4.0, step=step, mode=mode, scheme=scheme, controller_values={"computation_delay": delay})
        assert r["messages"] == [], (step, r["messages"])


# ---------------------------------------------------------------- delay 1: the order does not matter
@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("mode", list(MODES))
def test_delay1_jacobi_and_gauss_seidel_traces_are_identical(mode, case):
    cv = {"computation_delay": 1}
    for step, stop in ((SP, 20.0), (SP / 4, 5.0)):
        jac = closed_loop(stop=stop, step=step, mode=mode, case=case, scheme="jacobi", controller_values=cv)
        gs = closed_loop(stop=stop, step=step, mode=mode, case=case, scheme="gauss-seidel", controller_values=cv)
        assert set(jac) == set(gs)
        for name in jac:
            if name != "messages":
                assert np.array_equal(jac[name], gs[name]), (step, name)
                assert np.all(np.isfinite(jac[name])), (step, name)


@pytest.mark.parametrize("mode", list(MODES))
def test_delay1_quarter_step_reproduces_the_sample_period_loop_at_the_samples(mode):
    """Jacobi at h = sample_period/4 against Gauss-Seidel at h = sample_period, at the sample instants.
    The controller is sampled identically; the plant integrates [t_k, t_k+1) in four communication
    steps instead of one, which changes its last bits (as with delay 0, test_closed_loop.py), so the
    loops agree to rounding; between samples u is held exactly."""
    cv = {"computation_delay": 1}
    coarse = closed_loop(stop=4.0, step=SP, mode=mode, case=2, scheme="gauss-seidel", controller_values=cv)
    fine = closed_loop(stop=4.0, step=SP / 4, mode=mode, case=2, scheme="jacobi", controller_values=cv)
    np.testing.assert_array_equal(fine["time"][::4], coarse["time"])
    np.testing.assert_array_equal(fine["ctrl.q_d"][::4], coarse["ctrl.q_d"])
    assert np.max(np.abs(fine["plant.q"][::4] - coarse["plant.q"])) < 1e-11
    assert np.max(np.abs(fine["plant.qdot"][::4] - coarse["plant.qdot"])) < 1e-10
    assert np.max(np.abs(fine["ctrl.u"][::4] - coarse["ctrl.u"])) < 1e-9
    u = fine["ctrl.u"]
    for offset in (1, 2, 3):
        np.testing.assert_array_equal(u[offset::4], u[0::4][: len(u[offset::4])])


@pytest.mark.parametrize("delay", [0, 1])
def test_controller_alone_quarter_step_is_bit_identical_at_the_samples(ctrl, delay):
    """The controller driven by the same measurements, held over each sample: h = sample_period/4
    and h = sample_period give bit-identical outputs at the sample instants (both orders)."""
    n = 200
    k = np.arange(n)
    q = 0.01 * np.sin(0.05 * k)
    qdot = 0.01 * 0.05 / SP * np.cos(0.05 * k)
    outs = {}
    for sub in (1, 4):
        for order in ("gauss-seidel", "jacobi"):
            s = H.initialized_slave(ctrl.unzipdir, ctrl.md, {"mode": 2, "computation_delay": delay}, name="ctrl")
            vin = [ctrl.vars[x].valueReference for x in CTRL_IN]
            vout = [ctrl.vars[x].valueReference for x in H.CTRL_OUTPUTS]
            rows, h = [], SP / sub
            try:
                for i in range(n * sub):
                    t = (i // sub) * SP + (i % sub) * h
                    x = [q[i // sub], qdot[i // sub]]
                    if order == "jacobi":
                        y = s.getReal(vout)
                        s.setReal(vin, x)
                    else:
                        s.setReal(vin, x)
                        y = s.getReal(vout)
                    if i % sub == 0:
                        rows.append(y)
                    assert s.raw_do_step(t, h) in (H.OK, H.WARNING)
            finally:
                s.close()
            outs[sub, order] = np.array(rows)
    if delay == 1:
        ref = outs[1, "gauss-seidel"]
        for key, rows in outs.items():
            assert np.array_equal(rows, ref), key
    else:  # the orders differ (that is the point), the communication step does not
        for order in ("gauss-seidel", "jacobi"):
            assert np.array_equal(outs[4, order], outs[1, order]), order
        assert not np.array_equal(outs[1, "jacobi"], outs[1, "gauss-seidel"])


# ---------------------------------------------------------------- statuses and edge cases (fmpy, one controller)
def _ctrl(ctrl, delay, **params):
    return H.initialized_slave(ctrl.unzipdir, ctrl.md, {"computation_delay": delay, **params}, name="ctrl")


def _vrs(ctrl, names):
    return [ctrl.vars[x].valueReference for x in names]


@pytest.mark.parametrize("delay", [0, 1])
def test_do_step_status_of_jacobi_pattern_steps(ctrl, delay):
    """Read u, then set other inputs, then doStep: fmi2Warning on every such step with delay 0
    (one message in all), fmi2OK with delay 1; reading u again after the set (an iterating
    master) or setting bit-identical inputs is no Jacobi pattern."""
    s = _ctrl(ctrl, delay)
    vin, vu = _vrs(ctrl, CTRL_IN), _vrs(ctrl, ["u"])
    statuses = []
    try:
        t = 0.0
        for k in range(40):
            x = [0.001 * (k + 1), 0.01]
            pattern = k % 4
            if pattern == 0:    # Jacobi: read, then change
                s.getReal(vu)
                s.setReal(vin, x)
            elif pattern == 1:  # Gauss-Seidel: change, then read
                s.setReal(vin, x)
                s.getReal(vu)
            elif pattern == 2:  # read, change, read again
                s.getReal(vu)
                s.setReal(vin, x)
                s.getReal(vu)
            else:               # read, set the same values again
                s.setReal(vin, x)
                s.getReal(vu)
                s.setReal(vin, list(x))
            statuses.append(s.raw_do_step(t, SP))
            t = (k + 1) * SP
        warnings = [m for m in s.log.messages(H.WARNING)]
    finally:
        s.close()
    if delay == 0:
        assert [k for k, st in enumerate(statuses) if st == H.WARNING] == list(range(0, 40, 4)), statuses
        assert all(st == H.OK for k, st in enumerate(statuses) if k % 4), statuses
        assert len(warnings) == 1 and "Jacobi" in warnings[0] and "computation_delay = 1" in warnings[0], warnings
    else:
        assert statuses == [H.OK] * 40, statuses
        assert warnings == [], warnings


def test_no_diagnostic_without_a_read_or_between_samples(ctrl):
    """Inputs changed without u having been read at that instant (a master that never reads, or reads
    between samples where u is held) are not the Jacobi pattern."""
    s = _ctrl(ctrl, 0)
    vin, vu = _vrs(ctrl, CTRL_IN), _vrs(ctrl, ["u"])
    h = SP / 4
    try:
        statuses = []
        for i in range(80):
            t = (i // 4) * SP + (i % 4) * h
            if i % 4 != 0:
                s.getReal(vu)  # between samples: the held command
            s.setReal(vin, [0.002 * i, 0.02])
            statuses.append(s.raw_do_step(t, h))
        assert statuses == [H.OK] * 80 and s.log.messages(H.WARNING) == [], (statuses, s.log.dump())
    finally:
        s.close()


def test_diagnostic_once_per_instance_and_again_after_reset(ctrl):
    s = _ctrl(ctrl, 0)
    vin, vu = _vrs(ctrl, CTRL_IN), _vrs(ctrl, ["u"])
    try:
        for round_ in range(2):
            for k in range(10):
                s.getReal(vu)
                s.setReal(vin, [0.001 * (k + 1), 0.0])
                assert s.raw_do_step(k * SP, SP) == H.WARNING
            assert len([m for m in s.log.messages(H.WARNING) if "Jacobi" in m]) == 1, s.log.dump()
            s.log.clear()
            s.reset()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.set_values({"computation_delay": 0})
            s.exitInitializationMode()
    finally:
        s.close()


def test_delay1_first_command_is_the_law_at_the_initial_inputs(ctrl):
    """With delay 1 the command on [t_0, t_1) is the law from the inputs as they stand at the end of
    initialisation: setting other inputs at t_0 does not change u at t_0, and u at t_1 (the command
    computed at t_0) is the same in both orders."""
    vin, vu = _vrs(ctrl, CTRL_IN), _vrs(ctrl, ["u"])
    results = []
    for order in ("gauss-seidel", "jacobi"):
        s = _ctrl(ctrl, 1)
        try:
            before = s.getReal(vu)[0]
            if order == "jacobi":
                u0 = s.getReal(vu)[0]
                s.setReal(vin, [0.01, 0.1])
            else:
                s.setReal(vin, [0.01, 0.1])
                u0 = s.getReal(vu)[0]
            assert s.raw_do_step(0.0, SP) == H.OK
            results.append((before, u0, s.getReal(vu)[0]))
        finally:
            s.close()
    assert results[0] == results[1]
    before, u0, u1 = results[0]
    assert before == u0 and u1 != u0
