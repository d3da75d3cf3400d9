"""Tunable parameters of both FMUs (FMI 2.0 variability="tunable"), over fmpy.

Tunable: controller c1, c2, beta, k1, eta, u_max, rfnn_lr_w, rfnn_lr_m, rfnn_lr_sigma, rfnn_lr_r;
plant T_c, T_s, sigma0, sigma1, sigma2, qdot_s, stribeck_exponent. They are settable with
fmi2SetReal in Instantiated and InitializationMode like any parameter, and in StepComplete between
doSteps, effective from the next step (plant; its state z is kept) or sample (controller; with
computation_delay = 1 from the command computed next). An invalid value is refused with fmi2Error
and a message naming the parameter; the old value stays and the trajectory continues as if the
call never happened. Fixed parameters stay refused after initialisation; Terminated and Error
refuse every set (FMI 2.0 state machine). FMU states carry tuned values.
"""
import math
import struct

import numpy as np
import pytest

import fmu_helpers as H

TUNABLE = {
    "FrictionController": {"c1", "c2", "beta", "k1", "eta", "u_max", "rfnn_lr_w", "rfnn_lr_m", "rfnn_lr_sigma",
                           "rfnn_lr_r"},
    "LuGreBallScrew": {"T_c", "T_s", "sigma0", "sigma1", "sigma2", "qdot_s", "stribeck_exponent"},
}
H_STEP = H.DEFAULT_STEP
N, K = 60, 30  # steps per run; the step at which a parameter is tuned


def bits(rows):
    return [tuple(struct.pack("<d", x) for x in row) for row in rows]


# A valid new value per tunable parameter (clearly different from the default).
NEW = {
    "c1": 3.0, "c2": 2.0, "beta": 90.0, "k1": 0.5, "eta": 1000.0, "u_max": 0.05, "rfnn_lr_w": 2e4,
    "rfnn_lr_m": 2.0, "rfnn_lr_sigma": 2.0, "rfnn_lr_r": 100.0,
    "T_c": 0.1, "T_s": 0.2, "sigma0": 172.8, "sigma1": 9.4, "sigma2": 0.1, "qdot_s": 0.1, "stribeck_exponent": 1.0,
}
# Values refused after initialisation (the model's own checks), per parameter.
BAD = {
    "c1": [0.0, -1.0], "c2": [-1.0], "beta": [-1.0, 0.0], "k1": [-1.0], "eta": [-1.0], "u_max": [0.0, -3.0],
    "rfnn_lr_w": [-1.0], "rfnn_lr_m": [-1.0], "rfnn_lr_sigma": [-1.0], "rfnn_lr_r": [-1.0],
    "T_c": [0.2, 0.0, -1.0], "T_s": [0.05], "sigma0": [0.0, -1.0], "sigma1": [-1.0], "sigma2": [-1.0],
    "qdot_s": [0.0, -1.0], "stribeck_exponent": [0.0, -2.0],
}
NONFINITE = [float("nan"), float("inf"), float("-inf")]
# (FMU, computation_delay of the controller): the plant has no such parameter.
WITH_DELAY = [("LuGreBallScrew", None), ("FrictionController", 0), ("FrictionController", 1)]


def params_for(fmu, delay):
    return {} if delay is None else {"computation_delay": delay, "mode": 2}


def controller_inputs(k):
    """A measurement trace for the controller alone: its paper reference profile plus a small
    tracking error, so that u stays well inside +-u_max."""
    t = k * H_STEP
    w, a = 2 * math.pi * 0.05, 2 * math.pi * 0.3
    q_d = 0.2 * (1 - math.exp(-a * t)) * math.sin(w * t)
    qdot_d = 0.2 * (a * math.exp(-a * t) * math.sin(w * t) + (1 - math.exp(-a * t)) * w * math.cos(w * t))
    return {"q": q_d + 2e-4 * math.sin(0.3 * k), "qdot": qdot_d + 2e-3 * math.cos(0.3 * k)}


def plant_inputs(k):
    """A torque that drives the shaft through zero velocity (stiction and Stribeck matter)."""
    return {"u": 0.3 * math.sin(2 * math.pi * k / 40)}


def inputs_of(fmu):
    return plant_inputs if fmu.name == "LuGreBallScrew" else controller_inputs


def outputs_of(fmu):
    return H.OUTPUTS if fmu.name == "LuGreBallScrew" else H.CTRL_OUTPUTS


class Run:
    """Drives one instance: at each t_k set the inputs, (maybe call `hook`), read the outputs (row k), doStep."""

    def __init__(self, fmu, params=None):
        self.fmu = fmu
        self.s = H.initialized_slave(fmu.unzipdir, fmu.md, params or {}, name=fmu.name)
        self.inputs = inputs_of(fmu)
        self.out = [fmu.vars[x].valueReference for x in outputs_of(fmu)]
        self.rows = []
        self.k = 0

    def vr(self, name):
        return self.fmu.vars[name].valueReference

    def step(self, hook=None):
        x = self.inputs(self.k)
        self.s.setReal([self.vr(n) for n in x], list(x.values()))
        if hook is not None:
            hook(self)
        self.rows.append(self.s.getReal(self.out))
        status = self.s.raw_do_step(self.k * H_STEP, H_STEP)
        assert status == H.OK, (status, self.s.log.dump())
        self.k += 1

    def run(self, n, hooks=None):
        for _ in range(n):
            self.step((hooks or {}).get(self.k))
        return self

    def set(self, name, value):
        return self.s.raw_set_real([self.vr(name)], [value])

    def get(self, name):
        status, values = self.s.raw_get_real([self.vr(name)])
        assert status == H.OK
        return values[0]

    def close(self):
        self.s.close()


def reference(fmu, n=N, params=None):
    r = Run(fmu, params).run(n)
    r.close()
    return bits(r.rows)


# ---------------------------------------------------------------- the model description
def test_tunable_variability_is_declared_for_exactly_the_listed_parameters(fmu):
    tunable = {v.name for v in fmu.md.modelVariables if v.variability == "tunable"}
    assert tunable == TUNABLE[fmu.name]
    for name in tunable:
        v = fmu.vars[name]
        assert v.causality == "parameter" and v.type == "Real" and v.initial == "exact", name
    # every other parameter is fixed
    others = {v.name: v.variability for v in fmu.md.modelVariables if v.causality == "parameter" and v.name not in tunable}
    assert set(others.values()) == {"fixed"}, others


# ---------------------------------------------------------------- accepted where the standard allows
@pytest.mark.parametrize("state", ["Instantiated", "InitializationMode", "StepComplete"])
def test_tunable_sets_accepted_before_and_after_initialisation(fmu, state):
    for name in TUNABLE[fmu.name]:
        s = H.new_slave(fmu.unzipdir, fmu.md, name="t")
        try:
            if state != "Instantiated":
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
            if state == "StepComplete":
                s.exitInitializationMode()
                assert s.raw_do_step(0.0, H_STEP) == H.OK
            vr = fmu.vars[name].valueReference
            assert s.raw_set_real([vr], [NEW[name]]) == H.OK, (name, s.log.dump())
            if state != "Instantiated":  # fmi2GetReal is not allowed in Instantiated
                assert s.raw_get_real([vr]) == (H.OK, [NEW[name]]), name
            if state == "StepComplete":
                assert s.raw_do_step(H_STEP, H_STEP) == H.OK, (name, s.log.dump())
            else:
                if state == "Instantiated":
                    s.setupExperiment(startTime=0.0)
                    s.enterInitializationMode()
                assert s.raw("fmi2ExitInitializationMode") == H.OK, (name, s.log.dump())
            assert s.raw_get_real([vr]) == (H.OK, [NEW[name]]), name
            assert s.log.errors() == [], s.log.dump()
        finally:
            s.close()


def test_several_tunable_values_in_one_call_are_checked_together(plant):
    """T_c <= T_s is checked on the whole call: raising both in one call works in either order,
    raising T_c alone above T_s is refused."""
    for order in (["T_c", "T_s"], ["T_s", "T_c"]):
        r = Run(plant).run(5)
        values = {"T_c": 0.3, "T_s": 0.4}
        assert r.s.raw_set_real([r.vr(n) for n in order], [values[n] for n in order]) == H.OK, r.s.log.dump()
        assert (r.get("T_c"), r.get("T_s")) == (0.3, 0.4)
        r.run(3)
        r.close()
    r = Run(plant).run(5)
    r.s.log.clear()
    assert r.set("T_c", 0.3) == H.ERROR
    assert any("T_c" in m for m in r.s.log.errors()), r.s.log.dump()
    r.close()


# ---------------------------------------------------------------- effective from the next step or sample
def test_plant_tuning_changes_the_trajectory_from_the_next_step_only(plant):
    ref = reference(plant)
    iq = [H.OUTPUTS.index(n) for n in ("q", "qdot", "z", "q_meas")]
    for name in sorted(TUNABLE["LuGreBallScrew"]):
        r = Run(plant)
        r.run(N, {K: lambda run, name=name: run.s.setReal([run.vr(name)], [NEW[name]])})
        got = bits(r.rows)
        assert r.get(name) == NEW[name]
        r.close()
        assert got[:K] == ref[:K], name
        # At t_K, read after the set: the state (q, qdot, z) is kept ...
        assert [got[K][i] for i in iq] == [ref[K][i] for i in iq], name
        # ... and the trajectory differs from the next communication point on.
        assert got[K + 1] != ref[K + 1], name
        assert all(got[k] != ref[k] for k in range(K + 1, N)), name


def test_plant_doubled_t_c_changes_the_friction_torque_from_that_step_on(plant):
    """The example of the contract: T_c (and T_s, to keep T_c <= T_s) doubled at t_K."""
    ref = Run(plant).run(N)
    tuned = Run(plant).run(N, {K: lambda run: run.s.raw_set_real([run.vr("T_c"), run.vr("T_s")], [0.176, 0.22])})
    i_tf = H.OUTPUTS.index("T_f")
    a, b = np.array(ref.rows), np.array(tuned.rows)
    ref.close()
    tuned.close()
    np.testing.assert_array_equal(a[:K], b[:K])
    assert np.all(a[K + 1:, i_tf] != b[K + 1:, i_tf])
    np.testing.assert_array_equal(a[K, :3], b[K, :3])  # q, qdot, z kept at t_K


class Loop:
    """The closed loop, Gauss-Seidel: at t_k set ctrl.q, ctrl.qdot from the plant, (maybe call
    `hook`), read the controller's outputs, set plant.u; row k = plant outputs + controller outputs."""

    def __init__(self, plant, ctrl, ctrl_params):
        self.plant, self.ctrl = plant, ctrl
        self.p = H.initialized_slave(plant.unzipdir, plant.md, {}, name="plant")
        self.c = H.initialized_slave(ctrl.unzipdir, ctrl.md, ctrl_params, name="ctrl")
        self.p_out = [plant.vars[x].valueReference for x in H.OUTPUTS]
        self.c_out = [ctrl.vars[x].valueReference for x in H.CTRL_OUTPUTS]
        self.c_in = [ctrl.vars[x].valueReference for x in ("q", "qdot")]
        self.u = plant.vars["u"].valueReference
        self.rows = []

    def set(self, name, value):
        return self.c.raw_set_real([self.ctrl.vars[name].valueReference], [value])

    def run(self, n, hooks=None):
        for k in range(n):
            y = self.p.getReal(self.p_out)
            self.c.setReal(self.c_in, y[:2])
            if k in (hooks or {}):
                hooks[k](self)
            c = self.c.getReal(self.c_out)
            self.p.setReal([self.u], [c[0]])
            self.rows.append(list(y) + list(c))
            for s in (self.c, self.p):
                assert s.raw_do_step(k * H_STEP, H_STEP) == H.OK, s.log.dump()
        return self

    def close(self):
        self.p.close()
        self.c.close()


# The first sample whose u a tuning at t_K changes (row index - K). The gains of the law act on the
# evaluation at t_K itself; the learning rates and eta act on the estimators, which the sample at
# t_K advances, so on u from t_K+1. With delay 1 everything shows from t_K+1: u at t_K was
# computed at t_K-1, and the command for t_K+1 is computed after the sample at t_K has advanced
# the estimators. rfnn_lr_r: the recurrent weights barely learn in this loop (even x100 moves u by
# rounding only, after hundreds of samples); only T_d_hat shows it within N steps, also from t_K+1.
FIRST_U = {0: {"c1": 0, "c2": 0, "beta": 0, "k1": 0, "u_max": 0, "eta": 1, "rfnn_lr_w": 1, "rfnn_lr_m": 1,
               "rfnn_lr_sigma": 1},
           1: dict.fromkeys(TUNABLE["FrictionController"] - {"rfnn_lr_r"}, 1)}


@pytest.mark.parametrize("delay", [0, 1])
def test_controller_tuning_changes_u_from_the_next_sample(plant, ctrl, delay):
    """Set at t_K in the closed loop (between doSteps, before u is read there): with delay 0 the
    sample at t_K already uses a new gain (u at t_K changes); with delay 1 u at t_K was computed
    at t_K-1, so u changes from t_K+1 on (the command computed at the sample t_K)."""
    params = {"mode": 2, "computation_delay": delay}
    ref = Loop(plant, ctrl, params).run(N)
    ref_rows = bits(ref.rows)
    ref.close()
    iu = len(H.OUTPUTS) + H.CTRL_OUTPUTS.index("u")
    first_seen = {}
    for name in sorted(TUNABLE["FrictionController"]):
        r = Loop(plant, ctrl, params)
        r.run(N, {K: lambda loop, name=name: loop.set(name, NEW[name]) == H.OK or pytest.fail(loop.c.log.dump())})
        assert r.c.raw_get_real([ctrl.vars[name].valueReference]) == (H.OK, [NEW[name]])
        got = bits(r.rows)
        r.close()
        assert got[:K] == ref_rows[:K], name
        if delay == 1:
            assert got[K] == ref_rows[K], name  # everything served at t_K was computed at t_K-1
        if name == "rfnn_lr_r":
            it = len(H.OUTPUTS) + H.CTRL_OUTPUTS.index("T_d_hat")
            assert any(got[k][it] != ref_rows[k][it] for k in range(K + 1, N)), name
            continue
        first_u = next(k for k in range(N) if got[k][iu] != ref_rows[k][iu]) - K
        first_seen[name] = first_u
        # the plant follows one communication step after u
        first_plant = next(k for k in range(N) if got[k][:len(H.OUTPUTS)] != ref_rows[k][:len(H.OUTPUTS)]) - K
        assert first_plant == first_u + 1, (name, first_u, first_plant)
    assert first_seen == FIRST_U[delay]


def test_controller_beta_set_after_reading_u_leaves_the_served_u(plant, ctrl):
    """With delay 0, at t_K: u read, beta changed, u read again: the second read is the law with the
    new beta (the served evaluation of the old tuning is not reused); beta set back to its old value
    gives the old u bit for bit. The loop then runs with the new beta from t_K on."""
    params = {"mode": 2, "computation_delay": 0}
    iu = H.CTRL_OUTPUTS.index("u")
    vu = ctrl.vars["u"].valueReference
    again = []

    def tune_after_read(loop):
        served = loop.c.getReal([vu])[0]
        assert loop.set("beta", 90.0) == H.OK
        again.append((served, loop.c.getReal([vu])[0]))
        assert loop.c.raw_set_real([ctrl.vars["beta"].valueReference], [60.0]) == H.OK
        assert loop.c.getReal([vu])[0] == served  # back to the old value: the old law
        assert loop.set("beta", 90.0) == H.OK

    ref = Loop(plant, ctrl, params).run(N)
    r = Loop(plant, ctrl, params).run(N, {K: tune_after_read})
    got, ref_rows = bits(r.rows), bits(ref.rows)
    r.close()
    ref.close()
    served, reread = again[0]
    assert served != reread
    assert got[:K] == ref_rows[:K]
    assert got[K][len(H.OUTPUTS) + iu] == struct.pack("<d", reread)
    assert got[K + 1] != ref_rows[K + 1]


# ---------------------------------------------------------------- refused where the standard forbids
def _in_state(fmu, state):
    s = H.new_slave(fmu.unzipdir, fmu.md, name="t")
    if state in ("StepComplete", "Terminated", "Error"):
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        assert s.raw_do_step(0.0, H_STEP) == H.OK
    if state == "Terminated":
        s.terminate()
    if state == "Error":
        vrs = [v.valueReference for v in fmu.md.modelVariables if v.causality == "input"]
        assert s.raw_set_real(vrs, [1e308] * len(vrs)) == H.OK
        assert s.raw_do_step(H_STEP, H_STEP) == H.ERROR, s.log.dump()
    s.log.clear()
    return s


def test_fixed_parameters_refused_after_initialisation(fmu):
    s = _in_state(fmu, "StepComplete")
    try:
        for v in fmu.md.modelVariables:
            if v.causality != "parameter" or v.variability != "fixed":
                continue
            start = int(v.start) if v.type == "Integer" else float(v.start)
            s.log.clear()
            if v.type == "Integer":
                status = s.raw_set_integer([v.valueReference], [start + 1])
                back = s.raw_get_integer([v.valueReference])
            else:
                status = s.raw_set_real([v.valueReference], [start * 1.5 + 0.1])
                back = s.raw_get_real([v.valueReference])
            assert status == H.ERROR, v.name
            assert any(v.name in m and "fixed" in m for m in s.log.errors()), (v.name, s.log.dump())
            assert back == (H.OK, [start]), v.name
        # a fixed parameter in a call with a tunable one: the whole call is refused
        fixed = next(v for v in fmu.md.modelVariables if v.causality == "parameter" and v.variability == "fixed"
                     and v.type == "Real")
        tun = sorted(TUNABLE[fmu.name])[0]
        vr_t = fmu.vars[tun].valueReference
        before = s.raw_get_real([vr_t])
        assert s.raw_set_real([vr_t, fixed.valueReference], [NEW[tun], float(fixed.start) * 2]) == H.ERROR
        assert s.raw_get_real([vr_t]) == before
        assert s.raw_do_step(H_STEP, H_STEP) == H.OK
    finally:
        s.close()


@pytest.mark.parametrize("state", ["Terminated", "Error"])
def test_tunable_sets_refused_in_terminated_and_error(fmu, state):
    s = _in_state(fmu, state)
    try:
        for name in sorted(TUNABLE[fmu.name]):
            vr = fmu.vars[name].valueReference
            status, before = s.raw_get_real([vr])
            assert status == H.OK
            s.log.clear()
            assert s.raw_set_real([vr], [NEW[name]]) == H.ERROR, name
            assert s.log.errors(), (name, "no message")
            assert s.raw_get_real([vr]) == (H.OK, before), name
        # the instance is still usable through the legal path
        assert s.raw("fmi2Reset") == H.OK
    finally:
        s.close()


# ---------------------------------------------------------------- invalid values: refused, the old value kept
@pytest.mark.parametrize("fmu_name, delay", WITH_DELAY)
def test_bad_values_are_refused_and_change_nothing(fmu_loader, fmu_name, delay):
    fmu = fmu_loader(fmu_name)
    params = params_for(fmu, delay)
    ref = reference(fmu, params=params)
    cases = [(name, value) for name in sorted(TUNABLE[fmu.name]) for value in BAD[name] + NONFINITE]
    for name, value in cases:
        r = Run(fmu, params)
        messages = []

        def bad_set(run, name=name, value=value):
            old = run.get(name)
            run.s.log.clear()
            assert run.set(name, value) == H.ERROR, (name, value)
            messages.extend(run.s.log.errors())
            assert run.get(name) == old, (name, value)

        r.run(N, {K: bad_set})
        got = bits(r.rows)
        r.close()
        assert len(messages) == 1 and name in messages[0], (name, value, messages)
        assert got == ref, (name, value, "the trajectory changed after a refused set")


def test_bad_value_in_a_call_with_good_ones_keeps_all_old_values(fmu):
    names = sorted(TUNABLE[fmu.name])
    good, bad = names[0], names[1]
    ref = reference(fmu)

    def mixed(run):
        old = (run.get(good), run.get(bad))
        assert run.s.raw_set_real([run.vr(good), run.vr(bad)], [NEW[good], BAD[bad][0]]) == H.ERROR
        assert (run.get(good), run.get(bad)) == old

    r = Run(fmu).run(N, {K: mixed})
    got = bits(r.rows)
    r.close()
    assert got == ref


# ---------------------------------------------------------------- FMU state with tuned values
@pytest.mark.parametrize("fmu_name, delay", WITH_DELAY)
def test_fmu_state_round_trip_with_tuned_values(fmu_loader, fmu_name, delay):
    """get state, tune, step, restore: the values and the trajectory are those at the snapshot;
    and a snapshot taken after tuning restores the tuned values."""
    fmu = fmu_loader(fmu_name)
    params = params_for(fmu, delay)
    names = sorted(TUNABLE[fmu.name])
    ref = reference(fmu, params=params)
    r = Run(fmu, params).run(K)
    snapshot = r.s.getFMUstate()
    for name in names:
        assert r.set(name, NEW[name]) == H.OK, (name, r.s.log.dump())
    r.run(10)
    tuned_snapshot = r.s.getFMUstate()
    tuned = Run(fmu, params)  # the same tuning without the detour, for comparison
    tuned.run(N, {K: lambda run: [run.set(n, NEW[n]) for n in names]})
    tuned_rows = bits(tuned.rows)
    tuned.close()
    assert tuned_rows[K + 1:] != ref[K + 1:] and tuned_rows[:K] == ref[:K]
    # restore the untuned snapshot: old values, the reference trajectory
    r.s.setFMUstate(snapshot)
    r.k, r.rows = K, r.rows[:K]
    for name in names:
        assert r.get(name) == float(fmu.vars[name].start), name
    r.run(N - K)
    assert bits(r.rows) == ref
    # restore the tuned snapshot (taken at t_K+10): tuned values, the tuned trajectory
    r.s.setFMUstate(tuned_snapshot)
    r.k, r.rows = K + 10, r.rows[:K + 10]
    for name in names:
        assert r.get(name) == NEW[name], name
    r.run(N - K - 10)
    assert bits(r.rows)[K + 10:] == tuned_rows[K + 10:]
    r.s.freeFMUstate(snapshot)
    r.s.freeFMUstate(tuned_snapshot)
    r.close()


@pytest.mark.parametrize("fmu_name, delay", WITH_DELAY)
def test_serialized_state_after_tuning_reproduces_the_trajectory_in_a_fresh_instance(fmu_loader, fmu_name, delay):
    fmu = fmu_loader(fmu_name)
    params = params_for(fmu, delay)
    names = sorted(TUNABLE[fmu.name])
    a = Run(fmu, params)
    a.run(K, {K // 2: lambda run: [run.set(n, NEW[n]) for n in names]})
    state = a.s.getFMUstate()
    blob = a.s.serializeFMUstate(state)
    a.s.freeFMUstate(state)
    # Format 2 was the first to carry tuned values (and per-topic warnings); later ones keep them.
    assert struct.unpack_from("<I", bytes(blob), 8)[0] >= 2, "serialized format version"
    a.run(N - K)
    expected = bits(a.rows)[K:]
    a.close()
    # a fresh instance, never initialised, with default parameters
    b = H.new_slave(fmu.unzipdir, fmu.md, name="fresh")
    try:
        restored = b.deSerializeFMUstate(blob)
        b.setFMUstate(restored)
        b.freeFMUstate(restored)
        for name in names:
            assert b.raw_get_real([fmu.vars[name].valueReference]) == (H.OK, [NEW[name]]), name
        runner = Run.__new__(Run)
        runner.fmu, runner.s, runner.inputs = fmu, b, inputs_of(fmu)
        runner.out = [fmu.vars[x].valueReference for x in outputs_of(fmu)]
        runner.rows, runner.k = [], K
        runner.run(N - K)
        assert bits(runner.rows) == expected
    finally:
        b.close()


def test_reset_restores_the_start_values_of_tuned_parameters(fmu):
    r = Run(fmu).run(5)
    for name in TUNABLE[fmu.name]:
        assert r.set(name, NEW[name]) == H.OK
    assert r.s.raw("fmi2Reset") == H.OK
    r.s.setupExperiment(startTime=0.0)
    r.s.enterInitializationMode()  # fmi2GetReal is not allowed in Instantiated
    for name in TUNABLE[fmu.name]:
        assert r.s.raw_get_real([r.vr(name)]) == (H.OK, [float(fmu.vars[name].start)]), name
    r.close()
