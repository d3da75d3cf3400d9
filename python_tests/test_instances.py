"""Two plant instances in one process are independent: interleaved == alone, bit for bit."""
import numpy as np

import fmu_helpers as H
from lugre_reference import CASE2

H_STEP, N = 0.004, 2000
T = np.arange(N) * H_STEP
U_A = 0.15 * np.sin(2 * np.pi * 0.1 * T)
U_B = 0.3 * np.sign(np.sin(2 * np.pi * 0.25 * T))
PARAMS_A = {}
PARAMS_B = dict(CASE2, encoder_counts=4096)


def alone(unzipdir, md, params, u, name):
    s = H.initialized_slave(unzipdir, md, params, name=name)
    try:
        return H.run_steps(s, md, u, H_STEP)
    finally:
        H.close(s)


def test_two_instances_interleaved_equal_alone(unzipdir, md):
    ref_a = alone(unzipdir, md, PARAMS_A, U_A, "a")
    ref_b = alone(unzipdir, md, PARAMS_B, U_B, "b")
    assert np.max(np.abs(ref_a["q"] - ref_b["q"])) > 0.1  # the two runs really differ

    # two FMU2Slave objects on the same extracted FMU (one shared library, two components)
    a = H.initialized_slave(unzipdir, md, PARAMS_A, name="a")
    b = H.initialized_slave(unzipdir, md, PARAMS_B, name="b")
    vs = H.variables(md)
    vr_u = vs["u"].valueReference
    vr_out = [vs[n].valueReference for n in H.OUTPUTS]
    rows_a, rows_b = [a.getReal(vr_out)], [b.getReal(vr_out)]
    try:
        for k in range(N):
            t = k * H_STEP
            # interleave the calls: set both inputs, then step both, in alternating order
            a.setReal([vr_u], [float(U_A[k])])
            b.setReal([vr_u], [float(U_B[k])])
            first, second = (a, b) if k % 2 == 0 else (b, a)
            first.doStep(currentCommunicationPoint=t, communicationStepSize=H_STEP)
            second.doStep(currentCommunicationPoint=t, communicationStepSize=H_STEP)
            rows_b.append(b.getReal(vr_out))
            rows_a.append(a.getReal(vr_out))
    finally:
        H.close(a)
    # b keeps working after a is freed
    b.setReal([vr_u], [0.0])
    b.doStep(currentCommunicationPoint=N * H_STEP, communicationStepSize=H_STEP)
    H.close(b)

    rows_a, rows_b = np.array(rows_a), np.array(rows_b)
    for i, name in enumerate(H.OUTPUTS):
        assert np.array_equal(rows_a[:, i], ref_a[name]), f"instance a: {name} differs from the run alone"
        assert np.array_equal(rows_b[:, i], ref_b[name]), f"instance b: {name} differs from the run alone"


def test_instances_do_not_share_parameters(unzipdir, md):
    """Parameters set on one instance before init do not leak into another."""
    vs = H.variables(md)
    a = H.new_slave(unzipdir, md, name="a")
    b = H.new_slave(unzipdir, md, name="b")
    try:
        H.set_params(a, md, {"J": 1.5, "encoder_counts": 1000})
        for s in (a, b):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
        assert a.getReal([vs["J"].valueReference]) == [1.5]
        assert b.getReal([vs["J"].valueReference]) == [float(vs["J"].start)]
        assert b.getInteger([vs["encoder_counts"].valueReference]) == [0]
    finally:
        a.freeInstance()
        b.freeInstance()
