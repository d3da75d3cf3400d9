"""FMI 3.0 Co-Simulation archives (dist/fmi3/): valid, in agreement with their binary and with
the committed descriptions, the same closed loop as FMI 2.0 bit for bit, FMU state, tuning after
initialisation, and the error paths (fmi3Error with a message, never a crash)."""
import subprocess
import zipfile
from ctypes import byref, c_bool, c_double, c_float, c_int, c_size_t, c_uint8, c_uint32, c_void_p

import numpy as np
import pytest
from fmpy.fmi3 import fmi3LogMessageCallback
from fmpy.validation import validate_fmu

import fmu_helpers as H
from cosim import closed_loop
from cosim.fmu import DEFAULT_STEP as STEP

# Every function of fmi3Functions.h (FMI 3.0.2): common, Model Exchange, Co-Simulation and
# Scheduled Execution.
FMI3_FUNCTIONS = """
fmi3GetVersion fmi3SetDebugLogging fmi3InstantiateModelExchange fmi3InstantiateCoSimulation
fmi3InstantiateScheduledExecution fmi3FreeInstance fmi3EnterInitializationMode fmi3ExitInitializationMode
fmi3EnterEventMode fmi3Terminate fmi3Reset fmi3GetFloat32 fmi3GetFloat64 fmi3GetInt8 fmi3GetUInt8
fmi3GetInt16 fmi3GetUInt16 fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64 fmi3GetBoolean
fmi3GetString fmi3GetBinary fmi3GetClock fmi3SetFloat32 fmi3SetFloat64 fmi3SetInt8 fmi3SetUInt8
fmi3SetInt16 fmi3SetUInt16 fmi3SetInt32 fmi3SetUInt32 fmi3SetInt64 fmi3SetUInt64 fmi3SetBoolean
fmi3SetString fmi3SetBinary fmi3SetClock fmi3GetNumberOfVariableDependencies fmi3GetVariableDependencies
fmi3GetFMUState fmi3SetFMUState fmi3FreeFMUState fmi3SerializedFMUStateSize fmi3SerializeFMUState
fmi3DeserializeFMUState fmi3GetDirectionalDerivative fmi3GetAdjointDerivative fmi3EnterConfigurationMode
fmi3ExitConfigurationMode fmi3GetIntervalDecimal fmi3GetIntervalFraction fmi3GetShiftDecimal
fmi3GetShiftFraction fmi3SetIntervalDecimal fmi3SetIntervalFraction fmi3SetShiftDecimal
fmi3SetShiftFraction fmi3EvaluateDiscreteStates fmi3UpdateDiscreteStates fmi3EnterContinuousTimeMode
fmi3CompletedIntegratorStep fmi3SetTime fmi3SetContinuousStates fmi3GetContinuousStateDerivatives
fmi3GetEventIndicators fmi3GetContinuousStates fmi3GetNominalsOfContinuousStates
fmi3GetNumberOfEventIndicators fmi3GetNumberOfContinuousStates fmi3EnterStepMode fmi3GetOutputDerivatives
fmi3DoStep fmi3ActivateModelPartition
""".split()


@pytest.fixture(params=H.FMU_NAMES)
def name(request):
    if not H.fmu3_path(request.param).is_file():
        pytest.fail(f"{H.fmu3_path(request.param)} is missing: cargo run --release --bin package", pytrace=False)
    return request.param


def test_header_list_is_complete():
    assert len(FMI3_FUNCTIONS) == len(set(FMI3_FUNCTIONS)) == 75


def test_validate_fmu(name):
    problems = validate_fmu(str(H.fmu3_path(name)))
    assert problems == [], "\n".join(problems)


def test_committed_xml_equals_packaged(name):
    with zipfile.ZipFile(H.fmu3_path(name)) as z:
        assert z.read("modelDescription.xml") == H.committed_xml3(name).read_bytes()
        assert f"binaries/x86_64-linux/{name}.so" in z.namelist()


def test_description_matches_fmi2(name, fmu_loader):
    """The same variables as the FMI 2.0 description, plus the independent variable time."""
    md3 = H.fmu3(name).md
    md2 = fmu_loader(name).md
    assert md3.fmiVersion == "3.0"
    assert md3.guid != md2.guid  # the instantiationToken hashes the FMI 3.0 text
    v3 = {v.name: v for v in md3.modelVariables}
    assert v3.pop("time").causality == "independent"
    assert set(v3) == {v.name for v in md2.modelVariables}
    types = {"Real": "Float64", "Integer": "Int32"}
    for v in md2.modelVariables:
        w = v3[v.name]
        assert (w.valueReference, w.type, w.causality, w.variability, w.unit, w.start, w.min, w.max, w.description) == \
               (v.valueReference, types[v.type], v.causality, v.variability, v.unit, v.start, v.min, v.max, v.description), v.name
    cs = md3.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    ex = md3.defaultExperiment
    assert (float(ex.startTime), float(ex.stopTime), float(ex.stepSize)) == (0.0, 20.0, 0.004)
    outputs2 = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md2.outputs}
    outputs3 = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md3.outputs}
    assert outputs3 == outputs2


def test_every_fmi3_function_is_exported(name):
    directory = H.fmu3(name).unzipdir
    binary = f"{directory}/binaries/x86_64-linux/{name}.so"
    symbols = set(subprocess.run(["nm", "-D", "--defined-only", binary], capture_output=True, text=True, check=True)
                  .stdout.split())
    missing = [f for f in FMI3_FUNCTIONS if f not in symbols]
    assert missing == []


def test_start_values_read_back_equal_the_xml(name):
    inst = H.fmu3(name).instantiate()
    try:
        assert inst.getVersion() == "3.0"
        inst.enterInitializationMode(startTime=0.0)
        for v in inst.description.modelVariables:
            if v.start is None:
                continue
            value = inst.get(v.name)
            expected = int(v.start) if v.type == "Int32" else float(v.start)
            assert value == expected, f"{v.name}: read {value!r}, start {v.start}"
        assert inst.get("time") == 0.0
    finally:
        inst.freeInstance()


@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("delay", [0, 1])
def test_closed_loop_equals_fmi2_bit_for_bit(mode, delay):
    values = {"computation_delay": delay}
    fmi2 = closed_loop(stop=40.0, step=STEP, mode=mode, controller_values=values)
    fmi3 = H.closed_loop_fmi3(stop=40.0, step=STEP, mode=mode, controller_values=values)
    assert np.all(np.isfinite(fmi3["ctrl.u"]))
    for key, trace in fmi3.items():
        assert np.array_equal(trace, fmi2[key]), key


def test_event_mode_and_step_mode():
    """eventModeUsed = true: Event Mode after initialisation, fmi3UpdateDiscreteStates announces
    nothing, fmi3EnterStepMode; with eventModeUsed = false fmi3EnterEventMode is refused."""
    inst = H.fmu3("LuGreBallScrew").instantiate(eventModeUsed=True)
    try:
        inst.initialize()
        assert inst.raw_do_step(0.0, STEP)[0] == H.ERROR  # still in Event Mode
        assert inst.updateDiscreteStates() == (False, False, False, False, False, 0.0)
        inst.enterStepMode()
        assert inst.raw_do_step(0.0, STEP) == (H.OK, False, False, False, STEP)
        assert inst.raw("fmi3EnterEventMode") == H.OK
        inst.enterStepMode()
    finally:
        inst.freeInstance()
    inst = H.fmu3("LuGreBallScrew").instantiate(eventModeUsed=False)
    try:
        inst.initialize()
        assert inst.raw("fmi3EnterEventMode") == H.ERROR
        assert any("eventModeUsed" in m for m in inst.log.errors())
        assert inst.raw("fmi3EnterStepMode") == H.ERROR  # already in Step Mode
    finally:
        inst.freeInstance()


def steps(inst, first, end):
    """doStep k = first .. end-1 at 4 ms; q and z after each step."""
    trace = []
    for k in range(first, end):
        inst.doStep(k * STEP, STEP)
        trace.append(inst.getFloat64([inst.vr("q"), inst.vr("z")]))
    return trace


def test_fmu_state_round_trip_and_serialization():
    inst = H.fmu3("LuGreBallScrew").instantiate()
    try:
        inst.initialize()
        inst.set("u", 0.3)
        steps(inst, 0, 50)
        state = inst.getFMUState()
        blob = inst.serializeFMUState(state)
        reference = steps(inst, 50, 100)
        inst.setFMUState(state)
        assert inst.get("time") == 50 * STEP
        again = steps(inst, 50, 100)
        assert again == reference
        inst.freeFMUState(state)
    finally:
        inst.freeInstance()
    fresh = H.fmu3("LuGreBallScrew").instantiate()
    try:
        restored = fresh.deserializeFMUState(blob)
        fresh.setFMUState(restored)
        assert steps(fresh, 50, 100) == reference
        damaged = bytearray(blob)
        damaged[-20] ^= 1
        data = (c_uint8 * len(damaged)).from_buffer(damaged)
        state = c_void_p()
        assert fresh.raw("fmi3DeserializeFMUState", data, len(damaged), byref(state)) == H.ERROR
        assert not state
        assert any("checksum" in m for m in fresh.log.errors())
    finally:
        fresh.freeInstance()


def test_tunable_parameter_after_initialization():
    inst = H.fmu3("FrictionController").instantiate()
    try:
        inst.initialize()
        assert inst.raw_set_float64([inst.vr("beta")], [80.0]) == H.OK
        assert inst.get("beta") == 80.0
        assert inst.raw_set_float64([inst.vr("beta")], [-1.0]) == H.ERROR  # refused by the model
        assert inst.get("beta") == 80.0
        assert inst.raw_set_float64([inst.vr("J")], [1.0]) == H.ERROR  # fixed
        assert any("fixed parameter" in m and "StepMode" in m for m in inst.log.errors())
    finally:
        inst.freeInstance()


def test_error_paths_return_error_with_a_message():
    inst = H.fmu3("LuGreBallScrew").instantiate()
    try:
        checks = []
        inst.enterInitializationMode(startTime=0.0)
        n_vars = len(inst.description.modelVariables)
        checks.append(("bad value reference", inst.raw_get_float64([n_vars + 5])[0], "does not exist"))
        checks.append(("wrong nValues", inst.raw_get_float64([inst.vr("J")], n_values=3)[0], "nValues = 3"))
        checks.append(("wrong nValues on set", inst.raw_set_float64([inst.vr("J")], [1.0], n_values=0), "nValues = 0"))
        checks.append(("NULL values", inst.raw("fmi3GetFloat64", (c_uint32 * 1)(inst.vr("J")), 1, None, 1), "NULL"))
        checks.append(("NULL references", inst.raw("fmi3SetFloat64", None, 1, (c_double * 1)(1.0), 1), "NULL"))
        checks.append(("Int32 read of a Float64", inst.raw_get_int32([inst.vr("J")])[0], "not Integer"))
        checks.append(("set time", inst.raw_set_float64([inst.vr("time")], [1.0]), "independent"))
        checks.append(("non-finite", inst.raw_set_float64([inst.vr("J")], [float("nan")]), "not finite"))
        checks.append(("wrong state", inst.raw_do_step(0.0, STEP)[0], "InitializationMode"))
        checks.append(("no Float32 variables", inst.raw("fmi3GetFloat32", (c_uint32 * 1)(0), 1, (c_float * 1)(), 1), "no variables"))
        checks.append(("Model Exchange", inst.raw("fmi3EnterContinuousTimeMode"), "fmi3EnterContinuousTimeMode: illegal call sequence"))
        checks.append(("clocks", inst.raw("fmi3GetClock", (c_uint32 * 1)(0), 1, (c_bool * 1)()), "clocks"))
        inst.exitInitializationMode()
        checks.append(("NULL lastSuccessfulTime",
                       inst.raw("fmi3DoStep", c_double(0.0), c_double(STEP), c_bool(False),
                                byref(c_bool()), byref(c_bool()), byref(c_bool()), None), "NULL"))
        checks.append(("communication point", inst.raw_do_step(1.0, STEP)[0], "does not match"))
        for what, status, text in checks:
            assert status == H.ERROR, what
        errors = inst.log.errors()
        for what, _, text in checks:
            assert any(text in m for m in errors), f"{what}: no message with {text!r} in {errors}"
        # The refusals changed nothing: the instance still steps.
        assert inst.raw_do_step(0.0, STEP)[0] == H.OK
    finally:
        inst.freeInstance()


def test_other_interface_types_are_not_instantiated():
    """The controller is Co-Simulation only (the plant provides Model Exchange too:
    test_model_exchange.py)."""
    md = H.fmu3("FrictionController").md
    inst = H.fmu3("FrictionController").instantiate()
    try:
        messages = []
        log = fmi3LogMessageCallback(lambda _e, s, _c, m: messages.append(m.decode()))
        handle = inst._functions["fmi3InstantiateModelExchange"](b"me", md.guid.encode(), b"", False, False, None, log)
        assert not handle
        assert any("Co-Simulation" in m for m in messages)
    finally:
        inst.freeInstance()


def test_wrong_instantiation_token_fails():
    with pytest.raises(Exception, match="instantiate"):
        H.fmu3("LuGreBallScrew").instantiate(guid="{00000000-0000-0000-0000-000000000000}")


def test_variable_dependencies_agree_with_the_description():
    inst = H.fmu3("FrictionController").instantiate()
    try:
        md = inst.description
        by_vr = {v.valueReference: v for v in md.modelVariables}
        inst.initialize()
        for unknown in md.outputs:
            vr = unknown.variable.valueReference
            n = c_size_t()
            assert inst.raw("fmi3GetNumberOfVariableDependencies", c_uint32(vr), byref(n)) == H.OK
            independents = (c_uint32 * n.value)()
            elements = (c_size_t * n.value)()
            kinds = (c_int * n.value)()
            status = inst.raw("fmi3GetVariableDependencies", c_uint32(vr), elements, independents, (c_size_t * n.value)(),
                              kinds, n.value)
            assert status == H.OK
            assert sorted(by_vr[i].name for i in independents) == sorted(d.name for d in unknown.dependencies)
            assert all(k == 5 for k in kinds)  # fmi3Dependent
    finally:
        inst.freeInstance()
