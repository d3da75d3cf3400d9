"""Two instances of one FMU in one process are independent: interleaved == alone, bit for bit
(both FMUs)."""
import numpy as np
import pytest

import fmu_helpers as H
from cosim.fmu import DEFAULT_STEP
from lugre_reference import CASE2

H_STEP, N = DEFAULT_STEP, 2000
T = np.arange(N) * H_STEP

# Per FMU: two parameter sets and two deterministic input traces that make the runs differ.
PLANT_RUNS = {
    "a": ({}, {"u": 0.15 * np.sin(2 * np.pi * 0.1 * T)}),
    "b": (dict(CASE2, encoder_counts=4096), {"u": 0.3 * np.sign(np.sin(2 * np.pi * 0.25 * T))}),
}


def _ctrl_inputs(amplitude, f, noise, seed):
    """A measured trajectory near the paper reference, with a deterministic 'noise'."""
    rng = np.random.default_rng(seed)
    q = amplitude * (1 - np.exp(-2 * np.pi * 0.3 * T)) * np.sin(2 * np.pi * f * T)
    q = q + noise * rng.standard_normal(N)
    qdot = np.gradient(q, H_STEP)
    return {"q": q, "qdot": qdot}


CTRL_RUNS = {
    "a": ({}, _ctrl_inputs(0.199, 0.05, 2e-5, 1)),
    "b": ({"mode": 1, "beta": 80.0, "k1": 0.5, "reference": 0},
          dict(_ctrl_inputs(0.1, 0.2, 1e-5, 2),
               q_ref=0.1 * np.sin(2 * np.pi * 0.2 * T), qdot_ref=0.1 * 2 * np.pi * 0.2 * np.cos(2 * np.pi * 0.2 * T))),
}

SCENARIOS = {
    "LuGreBallScrew": (PLANT_RUNS, H.OUTPUTS, "q"),
    "FrictionController": (CTRL_RUNS, H.CTRL_OUTPUTS, "u"),
}


def alone(fmu, params, inputs, name):
    outputs = SCENARIOS[fmu.name][1]
    s = H.initialized_slave(fmu.unzipdir, fmu.md, params, name=name)
    try:
        return H.run_inputs(s, fmu.md, inputs, H_STEP, outputs)
    finally:
        s.close()


def test_two_instances_interleaved_equal_alone(fmu):
    runs, outputs, key = SCENARIOS[fmu.name]
    (params_a, in_a), (params_b, in_b) = runs["a"], runs["b"]
    ref_a = alone(fmu, params_a, in_a, "a")
    ref_b = alone(fmu, params_b, in_b, "b")
    assert np.max(np.abs(ref_a[key] - ref_b[key])) > 0.1  # the two runs really differ
    for ref in (ref_a, ref_b):
        for name in outputs:
            assert np.all(np.isfinite(ref[name])), name

    # two FMU2Slave objects on the same extracted FMU (one shared library, two components)
    md = fmu.md
    vs = fmu.vars
    a = H.initialized_slave(fmu.unzipdir, md, params_a, name="a")
    b = H.initialized_slave(fmu.unzipdir, md, params_b, name="b")
    vr_out = [vs[n].valueReference for n in outputs]
    rows_a, rows_b = [], []
    try:
        for k in range(N):
            t = k * H_STEP
            # interleave the calls: set both inputs, read both, then step both, in alternating order
            for s, inputs in ((a, in_a), (b, in_b)):
                names = list(inputs)
                s.setReal([vs[n].valueReference for n in names], [float(inputs[n][k]) for n in names])
            first, second = (a, b) if k % 2 == 0 else (b, a)
            (rows_a if first is a else rows_b).append(first.getReal(vr_out))
            (rows_a if second is a else rows_b).append(second.getReal(vr_out))
            first.doStep(currentCommunicationPoint=t, communicationStepSize=H_STEP)
            second.doStep(currentCommunicationPoint=t, communicationStepSize=H_STEP)
        rows_b.append(b.getReal(vr_out))
        rows_a.append(a.getReal(vr_out))
    finally:
        a.close()
    # b keeps working after a is freed
    b.doStep(currentCommunicationPoint=N * H_STEP, communicationStepSize=H_STEP)
    assert np.all(np.isfinite(b.getReal(vr_out)))
    b.close()

    rows_a, rows_b = np.array(rows_a), np.array(rows_b)
    for i, name in enumerate(outputs):
        assert np.array_equal(rows_a[:, i], ref_a[name]), f"{fmu.name} instance a: {name} differs from the run alone"
        assert np.array_equal(rows_b[:, i], ref_b[name]), f"{fmu.name} instance b: {name} differs from the run alone"


def test_instances_do_not_share_parameters(fmu):
    """Parameters set on one instance before init do not leak into another."""
    vs = fmu.vars
    real, integer = fmu.spec["real_param"], fmu.spec["int_param"]
    new_int = fmu.spec["new_values"].get(integer, int(vs[integer].start) + 1000)
    a = H.new_slave(fmu.unzipdir, fmu.md, name="a")
    b = H.new_slave(fmu.unzipdir, fmu.md, name="b")
    try:
        a.set_values({real: 1.5, integer: new_int})
        for s in (a, b):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
        assert a.getReal([vs[real].valueReference]) == [1.5]
        assert a.getInteger([vs[integer].valueReference]) == [new_int]
        assert b.getReal([vs[real].valueReference]) == [float(vs[real].start)]
        assert b.getInteger([vs[integer].valueReference]) == [int(vs[integer].start)]
    finally:
        a.freeInstance()
        b.freeInstance()
