"""cosim.lugre_sim (the fast simulator the identification fits with) against an integrator
we did not write: scipy Radau at rtol 1e-10 (python_tests/lugre_reference.py), and the
Coulomb + viscous model's sticking."""

import numpy as np
import pytest

from lugre_reference import CASE2, PAPER, simulate_zoh

from cosim import lugre_sim as L
from cosim.fmu import DEFAULT_STEP


@pytest.mark.parametrize("params", [PAPER, CASE2], ids=["paper", "case2"])
@pytest.mark.parametrize("h", [0.001, DEFAULT_STEP])
def test_ros2_against_radau(params, h):
    """2 s of stick-slip under a two-tone torque of +-2.3 T_s: within 1e-5 rad (6 % of a
    40000-count encoder's count) at 1 ms substeps, second order (2 x the substeps: ~4 x less)."""
    n = int(round(2.0 / h))
    t = np.arange(n) * h
    u = 2 * params["T_s"] * np.sin(2 * np.pi * t) + 0.3 * params["T_s"] * np.sin(2 * np.pi * 3.7 * t)
    ref = simulate_zoh(params, u, h, method="Radau", rtol=1e-10, atol=1e-14)
    p = {**params, "T_offset": 0.0}
    q1 = L.simulate(p, u[:, None], h, 0.0, 0.0, 0.0)[0][:, 0]
    q2 = L.simulate(p, u[:, None], h, 0.0, 0.0, 0.0, substeps=2 * L.substeps_for(h))[0][:, 0]
    e1, e2 = np.max(np.abs(q1 - ref[:, 0])), np.max(np.abs(q2 - ref[:, 0]))
    assert np.ptp(ref[:, 0]) > 0.02  # it slides
    assert e1 < 1e-5
    assert 2.5 < e1 / e2 < 6.0  # order 2


def test_rows_are_independent_and_offset_adds_to_u():
    h = DEFAULT_STEP
    u = 0.15 * np.sin(np.arange(200) * h * 2 * np.pi)
    p = {**PAPER, "T_offset": 0.0}
    one = L.simulate(p, u[:, None], h, 0.0, 0.0, 0.0)[0][:, 0]
    both = L.simulate({**PAPER, "T_offset": np.array([0.0, 0.05])}, np.column_stack([u, u - 0.05]), h, 0.0, 0.0, 0.0)[0]
    np.testing.assert_allclose(both[:, 0], one, rtol=0, atol=1e-15)
    np.testing.assert_allclose(both[:, 1], one, rtol=0, atol=1e-12)


def test_coulomb_viscous_sticks_and_slides():
    h = DEFAULT_STEP
    p = {"J": 0.25, "F_v": 0.05, "F_c": 0.1, "T_offset": 0.0}
    q = L.simulate_cv(p, np.full((250, 2), [0.09, 0.2]), h, 0.0, 0.0)
    assert np.all(q[:, 0] == 0.0)  # below F_c: stays at rest
    # Above: J qddot = 0.1 - 0.05 qdot, from rest: qdot(t) = 2 (1 - exp(-t/5)).
    t = 250 * h
    expected = 2 * (t - 5 * (1 - np.exp(-t / 5)))
    assert q[-1, 1] == pytest.approx(expected, rel=1e-3)
    # Coasting to a stop: Coulomb friction does not reverse the motion.
    q = L.simulate_cv(p, np.zeros((500, 1)), h, 0.0, 0.5)
    assert np.all(np.diff(q[:, 0]) >= 0) and q[-1, 0] == q[-2, 0]
