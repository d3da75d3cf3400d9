"""modelDescription.xml is valid, and the XML and the binary agree."""
import math

import pytest
from fmpy.validation import validate_fmu

import fmu_helpers as H


def test_validate_fmu(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == [], "\n".join(problems)


def test_committed_xml_equals_packaged(fmu_path):
    assert H.COMMITTED_XML.read_bytes() == H.fmu_xml_bytes(fmu_path), \
        f"{H.COMMITTED_XML} differs from modelDescription.xml inside {fmu_path}: {H.BUILD_HINT}"


def test_contract_variables_declared(md):
    """INTERFACE.md v1: names, causality, type (extra variables are allowed)."""
    vs = H.variables(md)
    expected = {"u": "input", "T_load": "input", "q": "output", "qdot": "output", "z": "output",
                "T_f": "output", "q_meas": "output"}
    for p in ("J", "sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent",
              "q0", "qdot0", "z0", "encoder_counts"):
        expected[p] = "parameter"
    for name, causality in expected.items():
        assert name in vs, name
        assert vs[name].causality == causality, name
        assert vs[name].type == ("Integer" if name == "encoder_counts" else "Real"), name
    ex = md.defaultExperiment
    assert (float(ex.startTime), float(ex.stopTime), float(ex.stepSize)) == (0.0, 20.0, 0.004)


def test_version_and_platform(unzipdir, md):
    s = H.new_slave(unzipdir, md)
    try:
        assert s.getVersion() == "2.0"
        assert s.getTypesPlatform() == "default"
    finally:
        s.freeInstance()


def _get(slave, v):
    if v.type == "Integer":
        return H.raw_get_integer(slave, [v.valueReference])
    return H.raw_get_real(slave, [v.valueReference])


def test_all_variables_readable_in_initialization_mode_and_start_values(unzipdir, md):
    s = H.new_slave(unzipdir, md)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for v in md.modelVariables:
            assert v.type in ("Real", "Integer"), v.name
            status, (value,) = _get(s, v)
            assert status == H.OK, f"{v.name} ({v.type}, vr {v.valueReference}) not readable: {s.log.dump()}"
            assert math.isfinite(value), v.name
            if v.causality in ("parameter", "input"):
                start = int(v.start) if v.type == "Integer" else float(v.start)
                assert value == start, f"{v.name}: read {value!r}, declared start {v.start}"
        s.exitInitializationMode()
        vs = H.variables(md)
        for v in md.modelVariables:
            status, (value,) = _get(s, v)
            assert status == H.OK and math.isfinite(value), v.name
        # outputs at t=0 follow from the initial-state parameters
        for out, par in (("q", "q0"), ("qdot", "qdot0"), ("z", "z0"), ("q_meas", "q0")):
            assert _get(s, vs[out])[1][0] == float(vs[par].start), out
    finally:
        H.close(s)


def test_wrong_type_access_is_refused(unzipdir, md):
    """A Real variable read through fmi2GetInteger (and vice versa) is a type mismatch."""
    vs = H.variables(md)
    s = H.new_slave(unzipdir, md)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        assert H.raw_get_integer(s, [vs["J"].valueReference])[0] == H.ERROR
        assert H.raw_get_real(s, [vs["encoder_counts"].valueReference])[0] == H.ERROR
    finally:
        s.freeInstance()


def _new_value(v):
    """A valid value different from the start value."""
    if v.type == "Integer":
        return int(v.start) + 4096
    if v.name == "integrator_tolerance":
        return 1e-9
    if v.name == "T_s":
        return 0.25  # must stay >= T_c (0.088*1.5 + 0.0625)
    return float(v.start) * 1.5 + 0.0625


def test_parameters_and_inputs_writable_before_init(unzipdir, md):
    s = H.new_slave(unzipdir, md)
    writable = [v for v in md.modelVariables if v.causality in ("parameter", "input")]
    try:
        written = {}
        for v in writable:
            x = _new_value(v)
            if v.type == "Integer":
                status = H.raw_set_integer(s, [v.valueReference], [x])
            else:
                status = H.raw_set_real(s, [v.valueReference], [x])
            assert status == H.OK, f"{v.name} not writable before init: {s.log.dump()}"
            written[v.name] = x
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for v in writable:
            status, (value,) = _get(s, v)
            assert status == H.OK and value == written[v.name], f"{v.name}: wrote {written[v.name]}, read {value}"
        assert H.raw(s, "fmi2ExitInitializationMode") == H.OK, s.log.dump()
    finally:
        H.close(s)


@pytest.mark.parametrize("phase", ["instantiated", "initialization", "stepping"])
def test_outputs_not_writable(unzipdir, md, phase):
    for v in md.modelVariables:
        if v.causality != "output":
            continue
        # a fresh instance per output: a refused call may put the FMU in the Error state
        s = H.new_slave(unzipdir, md)
        try:
            if phase != "instantiated":
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
            if phase == "stepping":
                s.exitInitializationMode()
            status = H.raw_set_real(s, [v.valueReference], [0.5])
            assert status == H.ERROR, f"setting output {v.name} in {phase}: status {status}"
            assert any(v.name in m for m in s.log.errors()), s.log.dump()
        finally:
            s.freeInstance()


def test_undeclared_value_reference_is_an_error(unzipdir, md):
    declared = {v.valueReference for v in md.modelVariables}
    bad = [vr for vr in (max(declared) + 1, 1000, 2**31, 2**32 - 1) if vr not in declared]
    for vr in bad:
        for op in ("get_real", "get_integer", "set_real", "set_integer"):
            s = H.new_slave(unzipdir, md)
            try:
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
                if op == "get_real":
                    status = H.raw_get_real(s, [vr])[0]
                elif op == "get_integer":
                    status = H.raw_get_integer(s, [vr])[0]
                elif op == "set_real":
                    status = H.raw_set_real(s, [vr], [1.0])
                else:
                    status = H.raw_set_integer(s, [vr], [1])
                assert status == H.ERROR, f"{op} vr={vr}: status {status}"
                assert any(str(vr) in m for m in s.log.errors()), f"{op} vr={vr}: {s.log.dump()}"
            finally:
                s.freeInstance()


def test_guid_matches_and_wrong_guid_fails(unzipdir, md):
    # The right GUID instantiates (new_slave raises otherwise).
    H.new_slave(unzipdir, md).freeInstance()
    # fmpy's instantiate raises Exception('Failed to instantiate model') when fmi2Instantiate
    # returns NULL.
    capture = H.LogCapture()
    wrong = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        H.new_slave(unzipdir, md, guid=wrong, capture=capture)
    assert any(wrong in m and md.guid in m for m in capture.errors()), capture.dump()
