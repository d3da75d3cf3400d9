"""modelDescription.xml is valid, and the XML and the binary agree (both FMUs)."""
import math

import pytest
from fmpy.validation import validate_fmu

import fmu_helpers as H
from cosim import fmu as F


def test_validate_fmu(fmu):
    problems = validate_fmu(fmu.path)
    assert problems == [], f"{fmu.name}:\n" + "\n".join(problems)


def test_committed_xml_equals_packaged(fmu):
    assert fmu.committed_xml.read_bytes() == H.fmu_xml_bytes(fmu.path), \
        f"{fmu.committed_xml} differs from modelDescription.xml inside {fmu.path}: {H.BUILD_HINT}"


def test_model_identifier_is_the_file_name(fmu):
    assert fmu.md.modelName == fmu.name
    assert fmu.md.coSimulation.modelIdentifier == fmu.name
    ex = fmu.md.defaultExperiment
    assert (float(ex.startTime), float(ex.stopTime), float(ex.stepSize)) == (0.0, 20.0, 0.004)


def test_the_plant_declares_case_2_of_the_paper(fmu_path):
    """The StudyCase annotation that the Rust cases, the SSP and cosim read is the paper's case 2
    (python_tests/lugre_reference.py, written out independently)."""
    from lugre_reference import CASE2, PAPER
    factors = F.study_case(fmu_path, "case2")
    assert set(factors) == {k for k in PAPER if CASE2[k] != PAPER[k]}
    assert {k: f * PAPER[k] for k, f in factors.items()} == {k: CASE2[k] for k in factors}


def test_contract_variables_declared(md):
    """docs/interface.md v1 (plant): names, causality, type (extra variables are allowed)."""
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


# The contract as the paper and docs/interface.md state it, written out here on purpose: it is
# what the generated descriptions are checked against, so it must not be read from them.
CTRL_CONTRACT = {
    # name: (causality, type, start or None)
    "q": ("input", "Real", 0.0), "qdot": ("input", "Real", 0.0), "q_ref": ("input", "Real", 0.0),
    "qdot_ref": ("input", "Real", 0.0), "qddot_ref": ("input", "Real", 0.0),
    **{o: ("output", "Real", None) for o in H.CTRL_OUTPUTS},
    "mode": ("parameter", "Integer", 2), "reference": ("parameter", "Integer", 1),
    "sample_period": ("parameter", "Real", 0.004),
    "J": ("parameter", "Real", 0.246), "sigma0": ("parameter", "Real", 86.4),
    "sigma1": ("parameter", "Real", 4.7), "sigma2": ("parameter", "Real", 0.05),
    "T_c": ("parameter", "Real", 0.088), "T_s": ("parameter", "Real", 0.11),
    "qdot_s": ("parameter", "Real", 0.056), "stribeck_exponent": ("parameter", "Real", 2.0),
    "c1": ("parameter", "Real", 2.0), "c2": ("parameter", "Real", 1.0),
    "beta": ("parameter", "Real", 60.0), "k1": ("parameter", "Real", 0.0),
    "eta": ("parameter", "Real", 2000.0), "u_max": ("parameter", "Real", 3.0),
    "rfnn_e_scale": ("parameter", "Real", 1e-3), "rfnn_edot_scale": ("parameter", "Real", 1e-2),
    "rfnn_lr_w": ("parameter", "Real", 1e4), "rfnn_lr_m": ("parameter", "Real", 1.0),
    "rfnn_lr_sigma": ("parameter", "Real", 1.0), "rfnn_lr_r": ("parameter", "Real", 1.0),
    "rfnn_seed": ("parameter", "Integer", 0),
}


def test_controller_contract_variables_declared(ctrl):
    """docs/interface.md v1 (FrictionController): names, causality, type, defaults."""
    for name, (causality, type_, start) in CTRL_CONTRACT.items():
        assert name in ctrl.vars, name
        v = ctrl.vars[name]
        assert (v.causality, v.type) == (causality, type_), name
        if start is not None:
            assert float(v.start) == start, f"{name}: start {v.start}, contract {start}"


def test_version_and_platform(fmu):
    s = H.new_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        assert s.getVersion() == "2.0"
        assert s.getTypesPlatform() == "default"
    finally:
        s.freeInstance()


def _get(slave, v):
    if v.type == "Integer":
        return slave.raw_get_integer([v.valueReference])
    return slave.raw_get_real([v.valueReference])


def _set(slave, v, value):
    if v.type == "Integer":
        return slave.raw_set_integer([v.valueReference], [value])
    return slave.raw_set_real([v.valueReference], [value])


def _start(v):
    return int(v.start) if v.type == "Integer" else float(v.start)


def test_all_variables_readable_in_initialization_mode_and_start_values(fmu):
    md = fmu.md
    s = H.new_slave(fmu.unzipdir, md, name=fmu.name)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for v in md.modelVariables:
            assert v.type in ("Real", "Integer"), v.name
            status, (value,) = _get(s, v)
            assert status == H.OK, f"{v.name} ({v.type}, vr {v.valueReference}) not readable: {s.log.dump()}"
            assert math.isfinite(value), v.name
            if v.causality in ("parameter", "input"):
                assert value == _start(v), f"{v.name}: read {value!r}, declared start {v.start}"
        s.exitInitializationMode()
        for v in md.modelVariables:
            status, (value,) = _get(s, v)
            assert status == H.OK and math.isfinite(value), v.name
    finally:
        s.close()


def test_plant_outputs_at_start_follow_initial_state(unzipdir, md):
    vs = H.variables(md)
    s = H.initialized_slave(unzipdir, md)
    try:
        # outputs at t=0 follow from the initial-state parameters
        for out, par in (("q", "q0"), ("qdot", "qdot0"), ("z", "z0"), ("q_meas", "q0")):
            assert _get(s, vs[out])[1][0] == float(vs[par].start), out
    finally:
        s.close()


def test_wrong_type_access_is_refused(fmu):
    """A Real variable read through fmi2GetInteger (and vice versa) is a type mismatch."""
    vs = fmu.vars
    real, integer = vs[fmu.spec["real_param"]], vs[fmu.spec["int_param"]]
    s = H.new_slave(fmu.unzipdir, fmu.md, name=fmu.name)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        assert s.raw_get_integer([real.valueReference])[0] == H.ERROR
        assert s.raw_get_real([integer.valueReference])[0] == H.ERROR
        assert s.raw_set_integer([real.valueReference], [1]) == H.ERROR
        assert s.raw_set_real([integer.valueReference], [1.0]) == H.ERROR
    finally:
        s.freeInstance()


def _new_value(fmu, v):
    """A valid value different from the start value."""
    special = fmu.spec["new_values"]
    if v.name in special:
        return special[v.name]
    if v.type == "Integer":
        return int(v.start) + 4096
    return float(v.start) * 1.5 + 0.0625


def test_parameters_and_inputs_writable_before_init(fmu):
    md = fmu.md
    s = H.new_slave(fmu.unzipdir, md, name=fmu.name)
    writable = [v for v in md.modelVariables if v.causality in ("parameter", "input")]
    try:
        written = {}
        for v in writable:
            x = _new_value(fmu, v)
            assert x != _start(v), v.name
            assert _set(s, v, x) == H.OK, f"{v.name} not writable before init: {s.log.dump()}"
            written[v.name] = x
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for v in writable:
            status, (value,) = _get(s, v)
            assert status == H.OK and value == written[v.name], f"{v.name}: wrote {written[v.name]}, read {value}"
        assert s.raw("fmi2ExitInitializationMode") == H.OK, s.log.dump()
        for v in writable:
            status, (value,) = _get(s, v)
            assert status == H.OK and value == written[v.name], f"{v.name} after init: read {value}"
    finally:
        s.close()


def test_inputs_writable_in_every_phase(fmu):
    """Inputs (continuous) can be set in initialization mode and while stepping; read back."""
    md = fmu.md
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    assert inputs
    s = H.new_slave(fmu.unzipdir, md, name=fmu.name)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for v in inputs:
            assert _set(s, v, 0.001) == H.OK, s.log.dump()
            assert _get(s, v) == (H.OK, [0.001]), v.name
        s.exitInitializationMode()
        for v in inputs:
            assert _set(s, v, -0.002) == H.OK, s.log.dump()
            assert _get(s, v) == (H.OK, [-0.002]), v.name
    finally:
        s.close()


@pytest.mark.parametrize("phase", ["instantiated", "initialization", "stepping"])
def test_outputs_not_writable(fmu, phase):
    md = fmu.md
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert outputs
    for v in outputs:
        # a fresh instance per output: a refused call may put the FMU in the Error state
        s = H.new_slave(fmu.unzipdir, md, name=fmu.name)
        try:
            if phase != "instantiated":
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
            if phase == "stepping":
                s.exitInitializationMode()
            status = s.raw_set_real([v.valueReference], [0.5])
            assert status == H.ERROR, f"setting output {v.name} in {phase}: status {status}"
            assert any(v.name in m for m in s.log.errors()), s.log.dump()
        finally:
            s.freeInstance()


def test_undeclared_value_reference_is_an_error(fmu):
    md = fmu.md
    declared = {v.valueReference for v in md.modelVariables}
    bad = [vr for vr in (max(declared) + 1, 1000, 2**31, 2**32 - 1) if vr not in declared]
    for vr in bad:
        for op in ("get_real", "get_integer", "set_real", "set_integer"):
            s = H.new_slave(fmu.unzipdir, md, name=fmu.name)
            try:
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
                if op == "get_real":
                    status = s.raw_get_real([vr])[0]
                elif op == "get_integer":
                    status = s.raw_get_integer([vr])[0]
                elif op == "set_real":
                    status = s.raw_set_real([vr], [1.0])
                else:
                    status = s.raw_set_integer([vr], [1])
                assert status == H.ERROR, f"{op} vr={vr}: status {status}"
                assert any(str(vr) in m for m in s.log.errors()), f"{op} vr={vr}: {s.log.dump()}"
            finally:
                s.freeInstance()


def test_guid_matches_and_wrong_guid_fails(fmu):
    md = fmu.md
    # The right GUID instantiates (new_slave raises otherwise).
    H.new_slave(fmu.unzipdir, md, name=fmu.name).freeInstance()
    # fmpy's instantiate raises Exception('Failed to instantiate model') when fmi2Instantiate
    # returns NULL.
    capture = F.Log()
    wrong = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        H.new_slave(fmu.unzipdir, md, guid=wrong, log=capture)
    assert any(wrong in m and md.guid in m for m in capture.errors()), capture.dump()


def test_the_two_fmus_refuse_each_others_guid(fmu_loader):
    """Instantiating one FMU's binary with the other's GUID fails (they are different models)."""
    a, b = (fmu_loader(n) for n in H.FMU_NAMES)
    assert a.md.guid != b.md.guid
    for this, other in ((a, b), (b, a)):
        capture = F.Log()
        with pytest.raises(Exception, match="Failed to instantiate"):
            H.new_slave(this.unzipdir, this.md, guid=other.md.guid, log=capture)
        assert capture.errors(), capture.dump()
