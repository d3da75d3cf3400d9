"""FrictionController-specific behaviour: parameter validation, direct feedthrough and sampling,
the external reference, the estimator contributions per mode, saturation, non-finite states and
the slow-master warning (docs/interface.md, FrictionController; src/models/friction_controller)."""
import math
import re

import numpy as np
import pytest

import fmu_helpers as H

NAN, INF = float("nan"), float("inf")
TS = H.declared("FrictionController").start_values()["sample_period"]  # the declared sample period

# ---------------------------------------------------------------- helpers
def vr(ctrl, *names):
    return [ctrl.vars[n].valueReference for n in names]


def new(ctrl, params=None, name="ctrl"):
    return H.initialized_slave(ctrl.unzipdir, ctrl.md, params or {}, name=name)


def set_inputs(ctrl, s, **values):
    names = list(values)
    status = s.raw_set_real(vr(ctrl, *names), [float(values[n]) for n in names])
    assert status == H.OK, s.log.dump()


def outputs(ctrl, s, names=H.CTRL_OUTPUTS):
    """Outputs by name; asserts the call succeeded and every value is finite."""
    status, values = s.raw_get_real(vr(ctrl, *names))
    assert status == H.OK, s.log.dump()
    assert all(math.isfinite(x) for x in values), dict(zip(names, values))
    return dict(zip(names, values))


def step(s, t, h, expected=H.OK):
    status = s.raw_do_step(t, h)
    assert status == expected, f"doStep({t}, {h}): status {status}: {s.log.dump()}"


def names_value(message, value):
    low = message.lower()
    return any(form.lower() in low for form in H.isclose_text(value))


def names_parameter(message, name):
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


def paper_reference(t):
    w, a = 2 * np.pi * 0.05, 2 * np.pi * 0.3
    return 0.2 * (1 - np.exp(-a * t)) * np.sin(w * t)


# ---------------------------------------------------------------- parameter validation
BAD = [("mode", 6), ("mode", -1), ("reference", 2), ("reference", -1), ("sample_period", 0.0),
       ("sample_period", -TS), ("c1", 0.0), ("beta", 0.0), ("u_max", 0.0), ("u_max", -3.0),
       ("rfnn_e_scale", 0.0), ("rfnn_edot_scale", 0.0), ("c2", -1.0), ("k1", -1.0), ("eta", -1.0),
       ("rfnn_lr_w", -1.0), ("rfnn_lr_m", -1.0), ("rfnn_lr_sigma", -1.0), ("rfnn_lr_r", -1.0),
       ("sigma1", 0.0), ("sigma1", -1.0), ("J", 0.0), ("J", -1.0), ("sigma0", 0.0),
       ("sigma2", -0.1), ("T_c", 0.0), ("T_s", 0.05), ("qdot_s", 0.0), ("stribeck_exponent", 0.0),
       ("rfnn_learning_signal", 2), ("rfnn_learning_signal", -1), ("dob_bandwidth", 0.0), ("pid_kp", -1.0),
       ("map_velocity_range", 0.0), ("map_rate", -1.0), ("map_leakage", -1.0),
       ("velocity_source", 3), ("velocity_source", -1), ("velocity_observer_bandwidth", 0.0),
       ("velocity_observer_bandwidth", -50.0)]
REAL_PARAMS = ["sample_period", "J", "sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s",
               "stribeck_exponent", "c1", "c2", "beta", "k1", "eta", "u_max", "rfnn_e_scale",
               "rfnn_edot_scale", "rfnn_lr_w", "rfnn_lr_m", "rfnn_lr_sigma", "rfnn_lr_r",
               "velocity_observer_bandwidth"]
BAD += [(p, v) for p in REAL_PARAMS for v in (NAN, INF, -INF)]


def _set(s, v, value):
    if v.type == "Integer":
        return s.raw_set_integer([v.valueReference], [value])
    return s.raw_set_real([v.valueReference], [value])


@pytest.mark.parametrize("name,value", BAD, ids=[f"{n}={v}" for n, v in BAD])
def test_bad_parameter_is_refused_with_message_then_recovers(ctrl, name, value):
    """fmi2Error with a message naming the parameter and the value, at
    fmi2ExitInitializationMode (range checks) or at fmi2SetReal (non-finite values, refused and
    the old value kept). Then a valid value makes fmi2ExitInitializationMode succeed."""
    v = ctrl.vars[name]
    start = int(v.start) if v.type == "Integer" else float(v.start)
    s = H.new_slave(ctrl.unzipdir, ctrl.md, name="ctrl")
    try:
        status_set = _set(s, v, value)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if status_set == H.OK:
            where = "fmi2ExitInitializationMode"
            status_exit = s.raw("fmi2ExitInitializationMode")
            assert status_exit == H.ERROR, f"exitInitializationMode with {name} = {value}: status {status_exit}"
            # a second attempt without fixing it fails again
            assert s.raw("fmi2ExitInitializationMode") == H.ERROR
        else:
            where = "fmi2Set" + v.type
            assert status_set == H.ERROR, f"set {name} = {value}: status {status_set}"
            read = (s.raw_get_integer if v.type == "Integer" else s.raw_get_real)([v.valueReference])
            assert read == (H.OK, [start]), read
        errors = s.log.errors()
        assert any(names_parameter(m, name) and names_value(m, value) for m in errors), \
            f"no error naming {name} and {value}: {s.log.dump()}"
        print(f"{name} = {value}: refused at {where}: {errors[0]}")
        assert _set(s, v, start) == H.OK, s.log.dump()
        assert s.raw("fmi2ExitInitializationMode") == H.OK, s.log.dump()
        step(s, 0.0, TS)
        outputs(ctrl, s)
    finally:
        s.close()


def test_valid_edge_values_are_accepted(ctrl):
    """The >= 0 parameters accept 0, T_s = T_c is allowed, every mode/reference/learning signal."""
    for params in ({"c2": 0.0, "k1": 0.0, "eta": 0.0, "rfnn_lr_w": 0.0, "rfnn_lr_m": 0.0,
                    "rfnn_lr_sigma": 0.0, "rfnn_lr_r": 0.0, "sigma2": 0.0},
                   {"T_s": H.declared("FrictionController").start_values()["T_c"]}, {"mode": 0}, {"mode": 1}, {"reference": 0},
                   {"rfnn_learning_signal": 1}, {"rfnn_seed": -7}, {"rfnn_seed": 2**31 - 1}):
        s = new(ctrl, params)
        try:
            for k in range(3):
                step(s, k * TS, TS)
            outputs(ctrl, s)
        finally:
            s.close()


def test_outputs_in_initialization_mode_with_a_bad_parameter_are_an_error(ctrl):
    """In initialization mode the outputs follow from the parameters set so far: with an invalid
    one, getReal of an output is an error (nothing served), a parameter stays readable."""
    s = H.new_slave(ctrl.unzipdir, ctrl.md, name="ctrl")
    try:
        s.set_values({"u_max": 0.0})
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        status, _ = s.raw_get_real(vr(ctrl, "u"))
        assert status == H.ERROR
        assert any(names_parameter(m, "u_max") for m in s.log.errors()), s.log.dump()
        assert s.raw_get_real(vr(ctrl, "u_max")) == (H.OK, [0.0])
    finally:
        s.freeInstance()


# ---------------------------------------------------------------- direct feedthrough, sampling
def law_smc(ctrl, inputs, out, params=None):
    """Eq. 11 without the friction term, from the inputs and the outputs e, s (reference = 0):
    J*(qddot_d + c1*edot + c2*e) + (sigma1 + sigma2)*qdot + beta*s."""
    p = {n: float(ctrl.vars[n].start) for n in ("J", "c1", "c2", "beta", "sigma1", "sigma2")}
    p.update(params or {})
    e = inputs["q_ref"] - inputs["q"]
    edot = inputs["qdot_ref"] - inputs["qdot"]
    return (p["J"] * (inputs["qddot_ref"] + p["c1"] * edot + p["c2"] * e)
            + (p["sigma1"] + p["sigma2"]) * inputs["qdot"] + p["beta"] * out["s"])


def test_feedthrough_at_a_sample_instant_before_any_step(ctrl):
    """Setting q, qdot and reading u gives the law at that instant; reading does not change
    the state."""
    s = new(ctrl, {"mode": 0, "reference": 0})
    ref = new(ctrl, {"mode": 0, "reference": 0}, name="ref")
    try:
        x = dict(q=1e-3, qdot=2e-3, q_ref=1.5e-3, qdot_ref=1e-3, qddot_ref=0.05)
        set_inputs(ctrl, s, **x)
        o1 = outputs(ctrl, s)
        assert o1["e"] == x["q_ref"] - x["q"]
        # at t = 0 the integral of e is 0: s = edot + c1*e
        assert o1["s"] == pytest.approx((x["qdot_ref"] - x["qdot"]) + 2.0 * o1["e"], rel=1e-12, abs=1e-18)
        assert o1["u"] == pytest.approx(law_smc(ctrl, x, o1), rel=1e-12, abs=1e-15)
        assert abs(o1["u"]) < 3.0  # not saturated: the check above is a real one
        # q changes -> u changes, before any doStep
        set_inputs(ctrl, s, q=2e-3)
        o2 = outputs(ctrl, s)
        assert o2["u"] != o1["u"] and o2["e"] == x["q_ref"] - 2e-3
        assert o2["u"] == pytest.approx(law_smc(ctrl, dict(x, q=2e-3), o2), rel=1e-12, abs=1e-15)
        set_inputs(ctrl, s, qdot=-1e-3)
        o3 = outputs(ctrl, s)
        assert o3["u"] != o2["u"]
        # back to the first inputs: the same bits (evaluating the law changes nothing)
        set_inputs(ctrl, s, **x)
        assert outputs(ctrl, s) == o1
        # and the state after a step is that of an instance that read u only once
        set_inputs(ctrl, ref, **x)
        outputs(ctrl, ref)
        for inst in (s, ref):
            step(inst, 0.0, TS)
            set_inputs(ctrl, inst, q=1.2e-3)
        assert outputs(ctrl, s) == outputs(ctrl, ref)
    finally:
        s.close()
        ref.close()


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_law_at_every_sample_instant(ctrl, mode):
    """Over a run with h = sample_period (every point a sample instant), with an external
    reference: u = sat(eq. 11 + the mode's compensation) from the inputs at that instant."""
    params = {"mode": mode, "reference": 0}
    s = new(ctrl, params)
    try:
        n = 500
        rows = []
        for k in range(n):
            t = k * TS
            x = dict(q=1e-3 * math.sin(2 * math.pi * 1.3 * t), qdot=2e-2 * math.cos(2 * math.pi * 0.7 * t),
                     q_ref=2e-3 * math.sin(2 * math.pi * 0.5 * t), qdot_ref=2e-3 * math.pi * math.cos(2 * math.pi * 0.5 * t),
                     qddot_ref=-2e-3 * math.pi ** 2 * math.sin(2 * math.pi * 0.5 * t))
            set_inputs(ctrl, s, **x)
            o = outputs(ctrl, s)
            nominal = law_smc(ctrl, x, o)
            law = {0: nominal, 1: nominal + o["T_z_hat"],
                   2: nominal + o["T_z_hat"] + o["T_d_hat"] + o["U_hat"]}[mode]
            assert o["q_d"] == x["q_ref"] and o["e"] == x["q_ref"] - x["q"], (t, o)
            assert abs(o["u"]) <= 3.0
            if abs(law) < 2.9:
                assert o["u"] == pytest.approx(law, rel=1e-9, abs=1e-12), (t, o, law)
            rows.append(o)
            step(s, t, TS)
        t_z = np.array([r["T_z_hat"] for r in rows])
        assert np.max(np.abs(t_z)) > 1e-3  # the friction estimate is exercised (and, in mode 0, not applied)
        unsat = sum(abs(r["u"]) < 2.9 for r in rows)
        assert unsat >= 100, unsat  # at least 100 samples where the identity is checked exactly
    finally:
        s.close()


def test_between_samples_u_is_held_and_next_sample_uses_new_inputs(ctrl):
    """h = sample_period/4: between sample instants the outputs hold (a new q changes nothing);
    at the next sample instant the law uses the inputs set then, bit for bit as a master
    stepping with h = sample_period."""
    h = TS / 4
    fine = new(ctrl, name="fine")
    coarse = new(ctrl, name="coarse")
    try:
        q_a, q_b, q_c = 1e-3, 5e-3, -2e-3
        for inst in (fine, coarse):
            set_inputs(ctrl, inst, q=q_a, qdot=0.01)
        o0 = outputs(ctrl, fine)
        assert o0 == outputs(ctrl, coarse)
        step(coarse, 0.0, TS)

        step(fine, 0.0, h)
        assert outputs(ctrl, fine) == o0  # held at t = Ts/4
        set_inputs(ctrl, fine, q=q_b, qdot=-0.02)  # a new input between samples ...
        assert outputs(ctrl, fine) == o0  # ... changes nothing: u, e, ... held
        step(fine, h, h)
        assert outputs(ctrl, fine) == o0
        set_inputs(ctrl, fine, q=q_c)
        assert outputs(ctrl, fine) == o0
        step(fine, 2 * h, h)
        assert outputs(ctrl, fine) == o0
        step(fine, 3 * h, h)
        # t = Ts: a sample instant; the law uses the inputs as they are now (q_c, qdot -0.02)
        o1 = outputs(ctrl, fine)
        set_inputs(ctrl, coarse, q=q_c, qdot=-0.02)
        assert o1 == outputs(ctrl, coarse)
        assert o1["e"] == o1["q_d"] - q_c
        assert o1["u"] != o0["u"]
        # direct feedthrough at this sample instant too
        set_inputs(ctrl, fine, q=q_a)
        o1a = outputs(ctrl, fine)
        assert o1a["u"] != o1["u"] and o1a["e"] == o1a["q_d"] - q_a
        set_inputs(ctrl, fine, q=q_c)
        assert outputs(ctrl, fine) == o1
        # the state advanced at Ts with (q_c, -0.02) in both
        step(coarse, TS, TS)
        for k in range(4):
            step(fine, TS + k * h, h)
            if k < 3:
                assert outputs(ctrl, fine) == o1
        assert outputs(ctrl, fine) == outputs(ctrl, coarse)
    finally:
        fine.close()
        coarse.close()


def test_quarter_step_run_equals_sample_period_run(ctrl):
    """A run with h = Ts/4 whose inputs change only at sample instants gives, at the sample
    instants, the same outputs bit for bit as h = Ts, and holds them in between."""
    n = 250
    t = np.arange(n) * TS
    q = 0.19 * np.sin(2 * np.pi * 0.05 * t) + 1e-3 * np.sin(2 * np.pi * 2 * t)
    qdot = np.gradient(q, TS)
    coarse = new(ctrl, name="coarse")
    fine = new(ctrl, name="fine")
    try:
        r_coarse = H.run_inputs(coarse, ctrl.md, {"q": q, "qdot": qdot}, TS, H.CTRL_OUTPUTS)
        r_fine = H.run_inputs(fine, ctrl.md, {"q": np.repeat(q, 4), "qdot": np.repeat(qdot, 4)},
                              TS / 4, H.CTRL_OUTPUTS)
        for name in H.CTRL_OUTPUTS:
            f = r_fine[name][:-1].reshape(n, 4)
            assert np.array_equal(f[:, 0], r_coarse[name][:-1]), name
            for j in (1, 2, 3):
                assert np.array_equal(f[:, j], f[:, 0]), name
    finally:
        coarse.close()
        fine.close()


# ---------------------------------------------------------------- reference
def test_external_reference(ctrl):
    """reference = 0: q_d is the q_ref input and e = q_ref - q, at every point."""
    s = new(ctrl, {"reference": 0})
    try:
        for k in range(300):
            t = k * TS
            q_ref = 0.1 * math.sin(2 * math.pi * 0.4 * t) + 0.01
            q = q_ref - 1e-4 * math.cos(2 * math.pi * 3 * t)
            set_inputs(ctrl, s, q=q, qdot=0.0, q_ref=q_ref, qdot_ref=0.1 * 0.8 * math.pi * math.cos(0.8 * math.pi * t))
            o = outputs(ctrl, s)
            assert o["q_d"] == q_ref, (t, o)
            assert o["e"] == q_ref - q, (t, o)
            step(s, t, TS)
    finally:
        s.close()


def test_paper_reference_ignores_external_inputs(ctrl):
    """reference = 1 (default): q_d is the paper profile, whatever q_ref is."""
    s = new(ctrl)
    try:
        for k in range(300):
            t = k * TS
            set_inputs(ctrl, s, q=0.0, q_ref=0.5, qdot_ref=1.0, qddot_ref=2.0)
            o = outputs(ctrl, s)
            assert o["q_d"] == pytest.approx(paper_reference(t), rel=1e-12, abs=1e-15), t
            assert o["e"] == o["q_d"]
            step(s, t, TS)
    finally:
        s.close()


# ---------------------------------------------------------------- contributions per mode
def _run_small_error(ctrl, mode, n=500):
    """Small tracking error (unsaturated law), external reference."""
    s = new(ctrl, {"mode": mode, "reference": 0})
    rows = []
    try:
        for k in range(n):
            t = k * TS
            q_ref = 1e-3 * math.sin(2 * math.pi * 0.5 * t)
            set_inputs(ctrl, s, q=0.3 * q_ref, qdot=5e-3 * math.cos(2 * math.pi * 0.5 * t),
                       q_ref=q_ref, qdot_ref=1e-3 * math.pi * math.cos(2 * math.pi * 0.5 * t))
            rows.append(outputs(ctrl, s))
            step(s, t, TS)
        rows.append(outputs(ctrl, s))
    finally:
        s.close()
    return {n: np.array([r[n] for r in rows]) for n in H.CTRL_OUTPUTS}


@pytest.mark.parametrize("mode", [0, 1])
def test_no_rfnn_or_adaptive_contribution_in_modes_0_and_1(ctrl, mode):
    r = _run_small_error(ctrl, mode)
    assert np.max(np.abs(r["e"])) > 5e-4  # a nonzero error ...
    assert np.all(r["T_d_hat"] == 0.0), r["T_d_hat"][r["T_d_hat"] != 0][:5]
    assert np.all(r["U_hat"] == 0.0), r["U_hat"][r["U_hat"] != 0][:5]
    assert np.max(np.abs(r["T_z_hat"])) > 0  # the observer runs in every mode
    assert np.max(np.abs(r["u"])) < 3.0


def test_rfnn_and_adaptive_contributions_in_mode_2(ctrl):
    # 150 samples: in open loop (the inputs do not respond to u) U_hat keeps integrating and
    # the law saturates after about 190 samples
    r = _run_small_error(ctrl, 2, n=150)
    assert np.max(np.abs(r["u"])) < 3.0  # unsaturated: the estimators are not frozen
    assert r["U_hat"][0] == 0.0  # eq. 41 starts from 0
    assert np.count_nonzero(r["U_hat"][10:]) == len(r["U_hat"][10:])
    assert np.count_nonzero(r["T_d_hat"][10:]) == len(r["T_d_hat"][10:])
    # they move (adaptation), not just a constant offset
    assert np.ptp(r["U_hat"]) > 0 and np.ptp(r["T_d_hat"]) > 0


def test_sliding_variable_does_not_depend_on_the_mode(ctrl):
    """Same inputs, unsaturated law: e, s, q_d are the same in every mode (only the
    compensation terms differ; their values per mode are checked in test_law_at_every_sample_instant)."""
    r = {m: _run_small_error(ctrl, m, n=150) for m in (0, 1, 2)}
    for m in (0, 1, 2):
        assert np.max(np.abs(r[m]["u"])) < 3.0, m
    for name in ("e", "s", "q_d"):
        assert np.array_equal(r[0][name], r[1][name]) and np.array_equal(r[1][name], r[2][name]), name
    assert not np.array_equal(r[0]["u"], r[1]["u"]) and not np.array_equal(r[1]["u"], r[2]["u"])


# ---------------------------------------------------------------- saturation
@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("u_max", [3.0, 0.5])
def test_saturation(ctrl, mode, u_max):
    """|u| <= u_max always; a large error (q = +-1 rad) saturates."""
    s = new(ctrl, {"mode": mode, "u_max": u_max})
    try:
        us = []
        for k in range(1000):
            t = k * TS
            q = 1.0 if (k // 250) % 2 == 0 else -1.0
            set_inputs(ctrl, s, q=q, qdot=0.5 * math.sin(2 * math.pi * 2 * t))
            o = outputs(ctrl, s)
            assert abs(o["u"]) <= u_max, (t, o)
            us.append(o["u"])
            step(s, t, TS)
        us = np.array(us)
        assert np.max(np.abs(us)) == u_max
        assert np.count_nonzero(np.abs(us) == u_max) > 900
    finally:
        s.close()


# ---------------------------------------------------------------- non-finite states
NON_FINITE_MARK = re.compile(r"not finite|non-finite|nan|inf", re.IGNORECASE)


def _check_error_messages(s):
    errors = s.log.errors()
    assert errors
    for m in errors:
        assert NON_FINITE_MARK.search(m), m
    return errors


@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("q,qdot", [(1e300, 1e300), (0.0, 1e300), (1e154, 1e154)])
def test_overflowing_inputs_give_an_error_never_a_silent_nan(ctrl, mode, q, qdot):
    """Huge (finite) measurements make the observer overflow. Observed sequence: fmi2SetReal OK;
    fmi2GetReal of the outputs fmi2Error ('output T_z_hat = inf ... is not finite', nothing
    served); fmi2DoStep fmi2Error ('observer state w became non-finite'), the instance in the
    Error state; a later fmi2GetReal still an error, never a non-finite value; fmi2Reset brings it back."""
    s = new(ctrl, {"mode": mode})
    try:
        for k in range(5):  # a normal start
            set_inputs(ctrl, s, q=0.0, qdot=0.0)
            outputs(ctrl, s)
            step(s, k * TS, TS)
        t = 5 * TS
        s.log.clear()
        set_inputs(ctrl, s, q=q, qdot=qdot)  # finite values are accepted
        status_get, values = s.raw_get_real(vr(ctrl, *H.CTRL_OUTPUTS))
        if status_get == H.OK:
            assert all(math.isfinite(x) for x in values), values
        else:
            assert status_get == H.ERROR
            get_errors = _check_error_messages(s)
            # names the output that would not be finite
            assert any(re.search(r"output (%s)\b" % "|".join(H.CTRL_OUTPUTS), m) for m in get_errors), get_errors
        s.log.clear()
        status_step = s.raw_do_step(t, TS)
        assert status_step == H.ERROR, f"doStep with q = {q}, qdot = {qdot}: status {status_step}: {s.log.dump()}"
        step_errors = _check_error_messages(s)
        assert any("fmi2DoStep" in m and re.search(r"observer state w|state \w+ became non-finite", m)
                   for m in step_errors), step_errors
        print(f"mode {mode}, q = {q}, qdot = {qdot}: getReal -> {H.STATUS_NAMES[status_get]}, "
              f"doStep -> {H.STATUS_NAMES[status_step]}: {step_errors[0][:160]}")
        # after the failure: outputs are an error or finite, never a silent NaN/inf
        status, values = s.raw_get_real(vr(ctrl, *H.CTRL_OUTPUTS))
        assert status == H.ERROR or all(math.isfinite(x) for x in values), (status, values)
        # the instance is in the Error state: no further stepping
        assert s.raw_do_step(t, TS) == H.ERROR
        # fmi2Reset gives a fresh instance
        assert s.raw("fmi2Reset") == H.OK, s.log.dump()
        s.set_values({"mode": mode})
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        outputs(ctrl, s)
        step(s, 0.0, TS)
    finally:
        s.freeInstance()


EXTREME = {
    # name: (params, per-step inputs)
    "q = 1e300 held": ({}, lambda k: dict(q=1e300, qdot=0.0)),
    "q = -1e308 held, mode 0": ({"mode": 0}, lambda k: dict(q=-1e308, qdot=0.0)),
    "huge external reference": ({"reference": 0}, lambda k: dict(q=0.0, q_ref=1e308, qdot_ref=-1e308, qddot_ref=1e308)),
    "alternating huge q": ({}, lambda k: dict(q=(-1) ** k * 1e300, qdot=0.0)),
    "unsaturated, long sample": ({"u_max": 1e308, "sample_period": 1e3, "mode": 0},
                                 lambda k: dict(q=1e307, qdot=0.0)),
    "tiny qdot": ({}, lambda k: dict(q=1e-300, qdot=(-1) ** k * 5e-324)),
    "qdot = 1e100": ({}, lambda k: dict(q=0.0, qdot=1e100)),
    "large learning rates": ({"rfnn_lr_w": 1e300, "rfnn_lr_m": 1e300, "rfnn_lr_sigma": 1e300,
                              "rfnn_lr_r": 1e300, "eta": 1e300, "u_max": 1e308},
                             lambda k: dict(q=1e-3 * math.sin(k), qdot=1e-2 * math.cos(k))),
}


@pytest.mark.parametrize("case", sorted(EXTREME))
def test_outputs_are_never_silently_non_finite(ctrl, case):
    """Whatever the inputs: every successful getReal of the outputs is finite; a failure is
    fmi2Error with a message about a non-finite value."""
    params, inputs = EXTREME[case]
    s = new(ctrl, params)
    period = params.get("sample_period", TS)
    failures = []
    try:
        for k in range(200):
            set_inputs(ctrl, s, **inputs(k))
            status, values = s.raw_get_real(vr(ctrl, *H.CTRL_OUTPUTS))
            if status == H.OK:
                assert all(math.isfinite(x) for x in values), (k, dict(zip(H.CTRL_OUTPUTS, values)))
            else:
                assert status == H.ERROR, status
                failures.append(("getReal", k))
            status = s.raw_do_step(k * period, period)
            if status != H.OK:
                assert status == H.ERROR, status
                failures.append(("doStep", k))
                break
        if failures:
            errors = _check_error_messages(s)
            print(f"{case}: {failures[:3]}: " + " / ".join(m[:200] for m in errors))
        else:
            print(f"{case}: 200 samples, all outputs finite")
    finally:
        s.freeInstance()


# ---------------------------------------------------------------- slow master
@pytest.mark.parametrize("ratio", [1.5, 2.0, 2.5, 3.0])
def test_step_longer_than_sample_period_warns_once(ctrl, ratio):
    """Each doStep longer than sample_period returns fmi2Warning (it runs samples with inputs
    held from the step's start); the log holds exactly one such warning, mentioning sample_period.
    (Reading u after each step and then setting new inputs is also the Jacobi call order, which
    has its own warning, logged once: test_call_order.py.)"""
    s = new(ctrl)
    try:
        h = ratio * TS
        statuses = []
        for k in range(10):
            set_inputs(ctrl, s, q=1e-4 * k, qdot=0.0)
            statuses.append(s.raw_do_step(k * h, h))
            outputs(ctrl, s)
        assert statuses == [H.WARNING] * 10, statuses
        warnings = [m.decode() for _, st, _, m in s.log.records if st == H.WARNING]
        slow = [m for m in warnings if "falls inside the communication step" in m]
        assert len(slow) == 1, s.log.dump()
        assert "sample_period" in slow[0], warnings
        assert all("computation_delay = 1" in m for m in warnings if m not in slow) and len(warnings) <= 2, warnings
        assert not s.log.errors()
    finally:
        s.close()


@pytest.mark.parametrize("ratio", [1.0, 0.5, 0.25, 0.1])
def test_step_not_longer_than_sample_period_does_not_warn(ctrl, ratio):
    s = new(ctrl)
    try:
        h = ratio * TS
        n = int(round(40 / ratio))
        for k in range(n):
            set_inputs(ctrl, s, q=1e-4 * math.sin(k * h), qdot=0.0)
            step(s, k * h, h)
        assert not [r for r in s.log.records if r[1] >= H.WARNING], s.log.dump()
    finally:
        s.close()


def test_warning_is_logged_again_after_reset(ctrl):
    s = new(ctrl)
    try:
        step(s, 0.0, 2 * TS, expected=H.WARNING)
        assert s.raw("fmi2Reset") == H.OK
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        step(s, 0.0, 2 * TS, expected=H.WARNING)
        step(s, 2 * TS, 2 * TS, expected=H.WARNING)
        warnings = [m for _, st, _, m in s.log.records if st == H.WARNING]
        assert len(warnings) == 2, s.log.dump()
    finally:
        s.close()


def test_slow_master_runs_every_due_sample(ctrl):
    """A step of 3*Ts runs the three samples due in it (inputs held from its start): the
    outputs after it equal those of a master stepping Ts with the same held inputs."""
    slow, fast = new(ctrl, name="slow"), new(ctrl, name="fast")
    try:
        for j in range(5):
            q = 1e-3 * (j + 1)
            set_inputs(ctrl, slow, q=q, qdot=0.0)
            set_inputs(ctrl, fast, q=q, qdot=0.0)
            assert outputs(ctrl, slow) == outputs(ctrl, fast)
            step(slow, 3 * j * TS, 3 * TS, expected=H.WARNING)
            for i in range(3):
                step(fast, (3 * j + i) * TS, TS)
        assert outputs(ctrl, slow) == outputs(ctrl, fast)
    finally:
        slow.close()
        fast.close()
