"""Spectral radius of the sampled SOB loop linearised in steady sliding (docs/sampling.md).

The plant J*qddot = u - sigma0*z - sigma1*zdot - sigma2*qdot, zdot = qdot - |qdot|/g(qdot)*z is
linearised about steady sliding at a frozen velocity v (z = g(v)) and discretised exactly for a
held torque (zero-order hold, matrix exponential). The controller is eq. 11 with T_z_hat =
Phi(qdot)*z_hat (mode 1), eq. 37 for z_hat, eq. 38 for w (the exact exponential step the
controller uses, its cross term Phi*s weighted by kappa) and the forward-Euler integral of e.
States: dq, dv, dz, the integral of e, w. The script prints the largest |eigenvalue| of the
closed-loop transition matrix over v in (0, 0.075] rad/s, for plants whose J is 0.8, 1 and 1.25
times the nominal one, with the rule of src/control/bandwidth_cap.rs and without it.

Run: .venv/bin/python scripts/sampling_analysis.py
"""
import numpy as np
from scipy.linalg import expm

# The paper's nominal values (Table 1, sigma2 of docs/paper-notes.md): an independent copy on
# purpose, so that this check does not read the FMU it is checking.
J, S0, S1, S2, TC, TS, VS, EXPONENT = 0.246, 86.4, 4.7, 0.05, 0.088, 0.11, 0.056, 2.0
C1, C2 = 2.0, 1.0
REACHING_LIMIT, COUPLING_LIMIT = 1.0, 0.8


def g(v):
    return (TC + (TS - TC) * np.exp(-abs(v / VS) ** EXPONENT)) / S0


def f(v):
    return abs(v) / g(v)


def df(v, d=1e-7):
    return (f(v + d) - f(v - d)) / (2 * d)


def phi(v):
    return S0 - S1 * f(v)


def transition(v, h, beta, kappa, inertia_ratio=1.0):
    jp = J * inertia_ratio
    zs = g(v)
    a = 1 - df(v) * zs
    A = np.array([[0, 1, 0], [0, (-S2 - S1 * a) / jp, (-S0 + S1 * f(v)) / jp], [0, a, -f(v)]])
    M = np.zeros((4, 4))
    M[:3, :3] = A
    M[1, 3] = 1 / jp
    E = expm(M * h)
    Ad, Bd = E[:3, :3], E[:3, 3:]
    dq, dv, di, dw = (np.eye(5)[i] for i in (0, 1, 3, 4))
    ds = -C1 * dq - dv + C2 * di
    dzh = dw + (J / S1) * ds
    ff = J * (-C2 * dq - C1 * dv)
    du = ff + (S1 + S2) * dv + beta * ds + phi(v) * dzh - S1 * df(v) * zs * dv
    dF = (-S2 * dv - J * S0 / S1 * ds + du + kappa * phi(v) * ds - ff) / S1
    aw = S0 / S1
    T = np.zeros((5, 5))
    T[:3, :3] = Ad
    T[:3, :] += Bd @ du[None, :]
    T[3] = di - h * dq
    T[4] = np.exp(-aw * h) * dw + (-np.expm1(-aw * h) / aw) * dF
    return T


def worst_radius(h, beta, capped, inertia_ratio):
    worst = 0.0
    b = min(beta, REACHING_LIMIT * J / h) if capped else beta
    for v in np.linspace(5e-4, 0.075, 60):
        wc = abs(phi(v)) / np.sqrt(J * S1)
        kappa = min(1.0, (COUPLING_LIMIT / (wc * h)) ** 2) if capped else 1.0
        worst = max(worst, max(abs(np.linalg.eigvals(transition(v, h, b, kappa, inertia_ratio)))))
    return worst


if __name__ == "__main__":
    print("| h (ms) | rule | J/J_nominal = 0.8 | 1 | 1.25 |")
    print("|---|---|---|---|---|")
    for h in (0.001, 0.002, 0.004, 0.008, 0.010):
        for capped in (False, True):
            cells = " | ".join(f"{worst_radius(h, 60.0, capped, r):.4f}" for r in (0.8, 1.0, 1.25))
            print(f"| {h * 1e3:g} | {'bandwidth_cap 1' if capped else 'bandwidth_cap 0'} | {cells} |")
