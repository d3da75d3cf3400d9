"""Invalid parameters and inputs of the plant; calls in the wrong state and '%' in logged text
(both FMUs). The controller's parameter validation is in test_controller.py."""
import math
import re
from ctypes import c_char_p, c_double

import numpy as np
import pytest

import fmu_helpers as H
from cosim import fmu as F

STEP = F.DEFAULT_STEP

NAN, INF = float("nan"), float("inf")
REAL_PARAMS = ["J", "sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent",
               "q0", "qdot0", "z0", "integrator_tolerance"]

BAD_VALUES = [("J", 0.0), ("J", -1.0), ("sigma0", 0.0), ("sigma1", -1.0), ("sigma2", -0.1),
              ("T_c", 0.0), ("T_s", 0.05), ("qdot_s", 0.0), ("stribeck_exponent", 0.0),
              ("encoder_counts", -1), ("integrator_tolerance", 0.0), ("integrator_tolerance", 1e-2)]
BAD_VALUES += [(p, v) for p in REAL_PARAMS for v in (NAN, INF, -INF)]


def names_value(message, value):
    low = message.lower()
    return any(form.lower() in low for form in H.isclose_text(value))


def names_parameter(message, name):
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


def _set(slave, v, value):
    if v.type == "Integer":
        return slave.raw_set_integer([v.valueReference], [value])
    return slave.raw_set_real([v.valueReference], [value])


@pytest.mark.parametrize("name,value", BAD_VALUES, ids=[f"{n}={v}" for n, v in BAD_VALUES])
def test_bad_parameter_is_refused_with_message_then_recovers(unzipdir, md, name, value):
    """A bad value gives fmi2Error with a message naming the parameter and the value, either at
    fmi2ExitInitializationMode (range checks) or already at fmi2SetReal/Integer (the FMU refuses
    non-finite values there and keeps the old value). After the error, a valid value makes
    fmi2ExitInitializationMode succeed and the plant steps."""
    v = H.variables(md)[name]
    s = H.new_slave(unzipdir, md)
    try:
        status_set = _set(s, v, value)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if status_set == H.OK:
            status_exit = s.raw("fmi2ExitInitializationMode")
            where = "fmi2ExitInitializationMode"
            assert status_exit == H.ERROR, f"exitInitializationMode with {name} = {value}: status {status_exit}"
        else:
            where = "fmi2Set" + v.type
            assert status_set == H.ERROR, f"set {name} = {value}: status {status_set}"
            # refused: the old (start) value is kept
            read = (s.raw_get_integer if v.type == "Integer" else s.raw_get_real)([v.valueReference])
            assert read == (H.OK, [int(v.start) if v.type == "Integer" else float(v.start)]), read
        errors = s.log.errors()
        assert any(names_parameter(m, name) and names_value(m, value) for m in errors), \
            f"no error naming {name} and {value}: {s.log.dump()}"
        print(f"{name} = {value}: refused at {where}: {errors[0]}")
        # a valid value, then exitInitializationMode (again) succeeds and the plant steps
        start = int(v.start) if v.type == "Integer" else float(v.start)
        assert _set(s, v, start) == H.OK, s.log.dump()
        assert s.raw("fmi2ExitInitializationMode") == H.OK, s.log.dump()
        assert s.raw_do_step(0.0, STEP) == H.OK, s.log.dump()
    finally:
        s.close()


@pytest.mark.parametrize("name", ["u", "T_load"])
@pytest.mark.parametrize("value", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
def test_non_finite_input_is_an_error_and_state_stays_finite(unzipdir, md, name, value):
    vs = H.variables(md)
    vr_q = [vs[n].valueReference for n in ("q", "qdot", "z")]
    s = H.initialized_slave(unzipdir, md)
    try:
        h = STEP
        t = 0.0
        s.setReal([vs["u"].valueReference], [0.3])
        for k in range(50):
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = (k + 1) * h
        before = s.getReal(vr_q)
        assert before[0] > 0
        s.log.clear()
        status_set = s.raw_set_real([vs[name].valueReference], [value])
        status_step = s.raw_do_step(t, h) if status_set == H.OK else None
        first_bad = status_set if status_set != H.OK else status_step
        print(f"{name} = {value}: fmi2SetReal -> {status_set}, fmi2DoStep -> {status_step}; {s.log.errors()}")
        assert first_bad == H.ERROR, f"set -> {status_set}, doStep -> {status_step}"
        assert any(names_parameter(m, name) for m in s.log.errors()), s.log.dump()
        status, after = s.raw_get_real(vr_q)
        assert status == H.OK and all(math.isfinite(x) for x in after), (status, after)
        assert after == before, "the state changed on a failed call"
    finally:
        s.freeInstance()


# ---------------------------------------------------------------- calls in the wrong state (both FMUs)
def _setup(s, t=0.0):
    return s.raw("fmi2SetupExperiment", 0, c_double(0.0), c_double(t), 0, c_double(0.0))


def _init(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()


def _stepped(s):
    _init(s)
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=STEP)


def _terminated(s):
    _stepped(s)
    s.terminate()


def _in_init(s):
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()


def _with_stop_time(s):
    s.setupExperiment(startTime=0.0, stopTime=2 * STEP)
    s.enterInitializationMode()
    s.exitInitializationMode()


def _set_real_param(fmu):
    vr = fmu.vars[fmu.spec["real_param"]].valueReference
    return lambda s: s.raw_set_real([vr], [0.3])


def _set_int_param(fmu):
    vr = fmu.vars[fmu.spec["int_param"]].valueReference
    return lambda s: s.raw_set_integer([vr], [1])


WRONG_STATE = {
    "doStep before init": (lambda s: None, lambda s: s.raw_do_step(0.0, STEP)),
    "doStep in initialization mode": (_in_init, lambda s: s.raw_do_step(0.0, STEP)),
    "exitInitializationMode twice": (_init, lambda s: s.raw("fmi2ExitInitializationMode")),
    "exitInitializationMode before enter": (lambda s: _setup(s), lambda s: s.raw("fmi2ExitInitializationMode")),
    "enterInitializationMode twice": (_in_init, lambda s: s.raw("fmi2EnterInitializationMode")),
    "setupExperiment in initialization mode": (_in_init, _setup),
    "setupExperiment after init": (_init, _setup),
    "set fixed Real parameter after init": (_init, _set_real_param),
    "set fixed Integer parameter after init": (_init, _set_int_param),
    "doStep h = 0": (_init, lambda s: s.raw_do_step(0.0, 0.0)),
    "doStep h < 0": (_init, lambda s: s.raw_do_step(0.0, -STEP)),
    "doStep h = nan": (_init, lambda s: s.raw_do_step(0.0, NAN)),
    "doStep h = inf": (_init, lambda s: s.raw_do_step(0.0, INF)),
    "doStep at a past time": (_stepped, lambda s: s.raw_do_step(0.0, STEP)),
    "doStep at a future time": (_stepped, lambda s: s.raw_do_step(2 * STEP, STEP)),
    "doStep at t = nan": (_init, lambda s: s.raw_do_step(NAN, STEP)),
    "doStep beyond stopTime": (_with_stop_time, lambda s: s.raw_do_step(0.0, 3 * STEP)),
    "doStep after terminate": (_terminated, lambda s: s.raw_do_step(STEP, STEP)),
}
# calls built from the FMU's own variables (value references differ between the FMUs)
NEEDS_FMU = {"set fixed Real parameter after init", "set fixed Integer parameter after init"}


@pytest.mark.parametrize("case", sorted(WRONG_STATE))
def test_wrong_state_call_is_an_error(fmu, case):
    prepare, call = WRONG_STATE[case]
    if case in NEEDS_FMU:
        call = call(fmu)
    s = H.new_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        prepare(s)
        s.log.clear()
        status = call(s)
        print(f"{fmu.name}: {case}: status {status}; {s.log.errors()}")
        assert status == H.ERROR, f"{fmu.name}: {case}: status {status}"
        assert s.log.errors(), f"{fmu.name}: {case}: no error message"
    finally:
        s.freeInstance()


def test_wrong_state_call_names_the_function(fmu):
    """The message of a refused call names the fmi2 function and the instance's state."""
    s = H.new_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        assert s.raw_do_step(0.0, STEP) == H.ERROR
        assert any("fmi2DoStep" in m for m in s.log.errors()), s.log.dump()
    finally:
        s.freeInstance()


def test_fixed_parameters_keep_their_value_after_a_refused_set(fmu):
    vs = fmu.vars
    real, integer = vs[fmu.spec["real_param"]], vs[fmu.spec["int_param"]]
    s = H.initialized_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        assert s.raw_set_real([real.valueReference], [0.3]) == H.ERROR
        assert s.raw_set_integer([integer.valueReference], [1]) == H.ERROR
        assert s.raw_get_real([real.valueReference]) == (H.OK, [float(real.start)])
        assert s.raw_get_integer([integer.valueReference]) == (H.OK, [int(integer.start)])
    finally:
        s.freeInstance()


def test_communication_point_rounding_is_accepted(unzipdir, md):
    """A master that computes t = 0.1 + 0.2 differently (0.3 vs 0.30000000000000004) is not wrong."""
    s = H.initialized_slave(unzipdir, md)
    try:
        assert s.raw_do_step(0.0, 0.1) == H.OK
        assert s.raw_do_step(0.1, 0.2) == H.OK
        assert 0.1 + 0.2 != 0.3
        assert s.raw_do_step(0.3, 0.1) == H.OK, s.log.dump()
    finally:
        s.close()


# ---------------------------------------------------------------- '%' in logged text
TRICKY = "%s%s%n%d%%"


def test_percent_in_instance_name_is_logged_verbatim(fmu):
    s = H.new_slave(fmu.unzipdir, fmu.md, name=TRICKY, logging_on=True)
    try:
        s.set_values({"J": 0.0})
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        assert s.raw("fmi2ExitInitializationMode") == H.ERROR
        assert s.log.records and all(r[0] == TRICKY.encode() for r in s.log.records)
        assert any(names_parameter(m, "J") for m in s.log.errors()), s.log.dump()
    finally:
        s.freeInstance()


def test_percent_in_guid_is_logged_verbatim(fmu):
    capture = F.Log()
    bad_guid = "{" + TRICKY + "}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        H.new_slave(fmu.unzipdir, fmu.md, guid=bad_guid, log=capture)
    assert any(bad_guid in m for m in capture.errors()), capture.dump()


def test_percent_in_log_category_is_logged_verbatim(fmu):
    s = H.new_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        category = "log" + TRICKY
        categories = (c_char_p * 1)(category.encode())
        status = s.raw("fmi2SetDebugLogging", 1, 1, categories)
        assert status == H.ERROR
        assert any(category in m for m in s.log.errors()), s.log.dump()
        # known categories are accepted
        s.setDebugLogging(True, ["logEvents", "logAll"])
    finally:
        s.freeInstance()
