"""Integrator accuracy of the plant FMU against a tight scipy reference.

The FMU holds u constant over each communication step, so the reference (lugre_reference.py)
integrates interval by interval with the same held u, restarting on every interval.
Error measures (printed; run pytest with -s or -rA to see them):
  abs error  = max_k |q_fmu(t_k) - q_ref(t_k)| over all communication points t_k;
  rel error  = abs error / max_k |q_ref(t_k)|.
The FMU runs with its default integrator_tolerance.
"""
import math

import numpy as np
import pytest

import fmu_helpers as H
from cosim.fmu import DEFAULT_STEP
from lugre_reference import CANUDAS, CASE2, PAPER, simulate_zoh

STATES = ("q", "qdot", "z")

PROFILES = {
    "sin0.1Hz": lambda t: 0.15 * np.sin(2 * np.pi * 0.1 * t),
    "two-tone": lambda t: 0.12 * np.sin(2 * np.pi * 0.05 * t) + 0.03 * np.sin(2 * np.pi * 0.37 * t),
}


def run_fmu(unzipdir, md, params, u, h):
    slave = H.initialized_slave(unzipdir, md, params)
    try:
        return H.run_steps(slave, md, u, h, outputs=STATES)
    finally:
        slave.close()


def compare(label, fmu, ref):
    """Print and return (abs error in q, rel error in q); also checks finiteness."""
    for i, name in enumerate(STATES):
        assert np.all(np.isfinite(fmu[name])), f"{label}: {name} not finite"
    q_ref, qdot_ref = ref[:, 0], ref[:, 1]
    err = {n: np.max(np.abs(fmu[n] - ref[:, i])) for i, n in enumerate(STATES)}
    scale = np.max(np.abs(q_ref))
    reversals = np.count_nonzero(np.diff(np.sign(qdot_ref[np.abs(qdot_ref) > 0])) != 0)
    print(f"{label}: max|q_ref| = {scale:.4g} rad, max|qdot_ref| = {np.max(np.abs(qdot_ref)):.4g} rad/s, "
          f"{reversals} velocity reversals | abs err q = {err['q']:.3e} rad, rel err q = {err['q'] / scale:.3e}, "
          f"abs err qdot = {err['qdot']:.3e}, abs err z = {err['z']:.3e}")
    return err["q"], err["q"] / scale, reversals


CASES = [("paper", PAPER, 1.0), ("case2", CASE2, 1.0), ("case2", CASE2, 2.0)]


@pytest.mark.parametrize("profile", sorted(PROFILES))
@pytest.mark.parametrize("case,params,scale", CASES, ids=["paper", "case2", "case2-torque-x2"])
def test_paper_sets_against_radau(unzipdir, md, profile, case, params, scale):
    """Paper set and case 2, 20 s at 4 ms: max |q - q_ref| <= 1e-8 rad.
    Case 2 with the profile as is stays in pre-sliding (|u| below its T_s); with the torque doubled
    it goes through stick, slip and reversals like the paper set."""
    h, n = DEFAULT_STEP, 5000
    u = scale * PROFILES[profile](np.arange(n) * h)
    ref = simulate_zoh(params, u, h, method="Radau", rtol=1e-10, atol=1e-14)
    abs_err, _, reversals = compare(f"{case} x{scale:g} {profile}", run_fmu(unzipdir, md, params, u, h), ref)
    assert reversals >= 2
    if not (case == "case2" and scale == 1.0):
        assert np.max(np.abs(ref[:, 1])) > 2 * params["qdot_s"], "profile should slip"
    assert abs_err <= 1e-8


@pytest.mark.parametrize("h", [1e-4, 1e-3, 4e-3, 2e-2, 5e-2])
def test_stiff_canudas_set(unzipdir, md, h):
    """Canudas de Wit et al. (1995) parameters, u = 1.6*sin(2*pi*0.5*t) for 4 s (break-away at
    1.5, slip, stick, reversals): stable and rel error in q < 1e-6 at every communication step.
    Reference: LSODA rtol 1e-10 (cross-checked against Radau below)."""
    n = int(round(4.0 / h))
    u = 1.6 * np.sin(2 * np.pi * 0.5 * np.arange(n) * h)
    ref = simulate_zoh(CANUDAS, u, h, method="LSODA", rtol=1e-10, atol=1e-14)
    fmu = run_fmu(unzipdir, md, CANUDAS, u, h)
    _, rel_err, reversals = compare(f"Canudas h={h:g}", fmu, ref)
    assert reversals >= 2 and np.max(np.abs(ref[:, 1])) > 10 * CANUDAS["qdot_s"]
    # stability: the bristle deflection stays within the exact bound |z| <= T_s/sigma0
    z_max = CANUDAS["T_s"] / CANUDAS["sigma0"]
    assert np.max(np.abs(fmu["z"])) <= z_max * (1 + 1e-6), np.max(np.abs(fmu["z"]))
    assert rel_err < 1e-6


def test_canudas_reference_lsoda_agrees_with_radau():
    """The cheap LSODA reference of the stiff set is far more accurate than the 1e-6 checked."""
    h = 0.05
    n = int(round(4.0 / h))
    u = 1.6 * np.sin(2 * np.pi * 0.5 * np.arange(n) * h)
    a = simulate_zoh(CANUDAS, u, h, method="LSODA", rtol=1e-10, atol=1e-14)
    b = simulate_zoh(CANUDAS, u, h, method="Radau", rtol=1e-10, atol=1e-14)
    rel = np.max(np.abs(a[:, 0] - b[:, 0])) / np.max(np.abs(b[:, 0]))
    print(f"Canudas reference LSODA vs Radau at h={h}: rel diff q = {rel:.3e}")
    assert rel < 1e-7


def test_runaway(unzipdir, md):
    """Paper set, u = 3 N.m held for 20 s: the shaft runs away to ~57 rad/s, where the bristle
    equation is stiff (|qdot|/g ~ 5.6e4 1/s). Finite, and rel error in q < 1e-8."""
    h, n = DEFAULT_STEP, 5000
    u = np.full(n, 3.0)
    ref = simulate_zoh(PAPER, u, h, method="Radau", rtol=1e-10, atol=1e-14)
    fmu = run_fmu(unzipdir, md, PAPER, u, h)
    _, rel_err, _ = compare("runaway u=3", fmu, ref)
    assert np.max(np.abs(ref[:, 1])) > 10.0
    assert rel_err < 1e-8


def test_integrator_tolerance_parameter_is_used(unzipdir, md):
    """integrator_tolerance is wired: tightening it does not hurt, loosening it costs accuracy
    (within reason), every setting stays finite. Paper set, 10 s of the 0.1 Hz profile."""
    h, n = DEFAULT_STEP, 2500
    u = PROFILES["sin0.1Hz"](np.arange(n) * h)
    ref = simulate_zoh(PAPER, u, h, method="Radau", rtol=1e-10, atol=1e-14)
    err = {}
    for tol in (1e-3, 1e-6, 1e-10, 1e-12):
        abs_err, _, _ = compare(f"integrator_tolerance={tol:g}", run_fmu(unzipdir, md, dict(PAPER, integrator_tolerance=tol), u, h), ref)
        err[tol] = abs_err
    assert err[1e-12] <= 1e-8 and err[1e-10] <= 1e-8
    assert err[1e-12] < err[1e-6] and err[1e-10] < err[1e-6]
    assert max(err.values()) < 1e-4
