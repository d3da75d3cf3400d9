"""A fast LuGre ball-screw simulator in numpy, vectorised over many independent runs.

The identification (cosim.identify) simulates hundreds of short windows of a log at a time,
and every column of a finite-difference Jacobian besides; stepping the plant FMU for each
would cost a Python call per step and per run. Here every run is one row of the state arrays
and one numpy operation advances all of them.

Model (docs/interface.md, the plant's eqs. 1-5, with the constant offset of the issue):

    J*qddot = u + T_offset - sigma2*qdot - T_f,   T_f = sigma0*z + sigma1*zdot,
    zdot = qdot - sigma0*|qdot|/G(qdot)*z,  G(v) = T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i).

u is held constant over each sample interval (zero-order hold, as the FMU's inputs).

Integrator: ROS2, the two-stage L-stable Rosenbrock method of order 2 (Verwer, Spee, Blom,
Hundsdorfer 1999, gamma = 1 + 1/sqrt(2)), with the exact 2x2 Jacobian of (qdot, z) inverted in
closed form per row, `substeps` fixed steps per sample. L-stability matters: while the shaft
slides, z relaxes at the rate sigma0*|v|/G (thousands per second at 1 rad/s), far above
1/h, and an explicit method would need tiny steps. Accuracy against scipy Radau at
rtol 1e-10 (python_tests/test_identify_sim.py): see `substeps_for`.

Also the classic baseline's model, Coulomb + viscous + offset with sticking (`simulate_cv`).
"""

from __future__ import annotations

import numpy as np

GAMMA = 1.0 + 1.0 / np.sqrt(2.0)
NAMES = ("T_c", "T_s", "qdot_s", "stribeck_exponent", "sigma2", "sigma0", "sigma1", "J", "T_offset")


def substeps_for(h: float, max_substep: float = 1e-3) -> int:
    """Substeps per sample: the step at most 1 ms. Measured against scipy Radau (rtol 1e-10,
    python_tests/test_identify_sim.py) over 2 s of stick-slip under a +-2 T_s sine, paper and
    case-2 parameters, 1 and 4 ms samples: max |q error| 2.8e-6 and 6.6e-6 rad at 1 ms steps,
    0.7e-6 and 1.7e-6 at 0.5 ms (order 2): under 5 % of a 40000-count encoder's count (1.6e-4
    rad), i.e. small beside the quantisation the fit sees."""
    return max(1, int(np.ceil(h / max_substep - 1e-9)))


def _prepare(p):
    """Per-row constants of the right-hand side (computed once per simulation)."""
    Tc, Ts, vs, ex, s2, s0, s1, J = p
    return Tc, Ts - Tc, 1.0 / vs, ex, s2, s0, s1, 1.0 / J


def _rhs(v, z, uu, c, jac: bool):
    """f = (qddot, zdot) and, if jac, its Jacobian d(qddot, zdot)/d(v, z), all rows at once."""
    Tc, dT, ivs, ex, s2, s0, s1, iJ = c
    av = np.abs(v)
    ri = (av * ivs) ** ex
    de = dT * np.exp(-ri)
    iG = 1.0 / (Tc + de)
    a = s0 * av * iG                    # relaxation rate of z
    zdot = v - a * z
    qdd = (uu - s2 * v - s0 * z - s1 * zdot) * iJ
    if not jac:
        return qdd, zdot
    # d(|v|/G)/dv = sign(v)/G * (1 + (T_s - T_c)*exp(-r^i)*i*r^i/G)
    dzd_dv = 1.0 - (s0 * z) * (np.sign(v) * iG) * (1.0 + de * ex * ri * iG)
    dqd_dv = -(s2 + s1 * dzd_dv) * iJ
    dqd_dz = (s1 * a - s0) * iJ
    return qdd, zdot, dqd_dv, dqd_dz, dzd_dv, -a


def params_array(params: dict, n: int) -> tuple:
    """The eight model parameters as arrays broadcastable over n rows (scalars or (n,))."""
    return tuple(np.broadcast_to(np.asarray(params[k], dtype=float), (n,)) for k in NAMES[:-1])


def simulate(params: dict, u, h: float, q0, v0, z0, substeps: int | None = None) -> np.ndarray:
    """q at the samples 0..n of every row: u has shape (n, rows), u[k] held on [t_k, t_k + h),
    params' values are scalars or (rows,) arrays (T_offset included, added to u), q0, v0, z0
    (rows,). Returns (q, v, z), each of shape (n + 1, rows)."""
    u = np.asarray(u, dtype=float)
    n, rows = u.shape
    c = _prepare(params_array(params, rows))
    off = np.broadcast_to(np.asarray(params.get("T_offset", 0.0), dtype=float), (rows,))
    m = substeps_for(h) if substeps is None else int(substeps)
    dt = h / m
    gh = GAMMA * dt
    q = np.array(np.broadcast_to(q0, (rows,)), dtype=float)
    v = np.array(np.broadcast_to(v0, (rows,)), dtype=float)
    z = np.array(np.broadcast_to(z0, (rows,)), dtype=float)
    Q, V, Z = (np.empty((n + 1, rows)) for _ in range(3))
    Q[0], V[0], Z[0] = q, v, z
    for k in range(n):
        uu = u[k] + off
        for _ in range(m):
            f1, f2, a11, a12, a21, a22 = _rhs(v, z, uu, c, True)
            # W = I - gamma*dt*Jac on (v, z), inverted in closed form.
            w11, w22 = 1.0 - gh * a11, 1.0 - gh * a22
            w12, w21 = gh * a12, gh * a21          # minus the off-diagonal entries of W
            idet = 1.0 / (w11 * w22 - w12 * w21)
            i11, i12, i21, i22 = w22 * idet, w12 * idet, w21 * idet, w11 * idet
            k1v = i11 * f1 + i12 * f2
            k1z = i21 * f1 + i22 * f2
            k1q = v + gh * k1v            # the q row of W: k_q - gamma*dt*k_v = f_q
            v1 = v + dt * k1v
            g1, g2 = _rhs(v1, z + dt * k1z, uu, c, False)
            g1 -= 2.0 * k1v
            g2 -= 2.0 * k1z
            k2v = i11 * g1 + i12 * g2
            k2z = i21 * g1 + i22 * g2
            k2q = v1 - 2.0 * k1q + gh * k2v
            q = q + dt * (1.5 * k1q + 0.5 * k2q)
            v = v + dt * (1.5 * k1v + 0.5 * k2v)
            z = z + dt * (1.5 * k1z + 0.5 * k2z)
        Q[k + 1], V[k + 1], Z[k + 1] = q, v, z
    return Q, V, Z


def steady_friction(params: dict, v) -> np.ndarray:
    """The steady-state friction sign(v)*G(v) + sigma2*v of the LuGre model."""
    v = np.asarray(v, dtype=float)
    G = params["T_c"] + (params["T_s"] - params["T_c"]) * np.exp(-(np.abs(v) / params["qdot_s"]) ** params["stribeck_exponent"])
    return np.sign(v) * G + params["sigma2"] * v


def simulate_cv(params: dict, u, h: float, q0, v0, substeps: int | None = None) -> np.ndarray:
    """The classic model J*qddot = u + T_offset - F_v*qdot - F_c*sign(qdot), with sticking:
    a row whose velocity would change sign within a substep, or that is at rest with
    |u + T_offset| <= F_c, is held at rest (the Karnopp reading of Coulomb friction).
    Semi-implicit Euler in the viscous term (exact for the linear part up to O(dt^2)).
    params: J, F_v, F_c, T_offset. Returns q of shape (n + 1, rows)."""
    u = np.asarray(u, dtype=float)
    n, rows = u.shape
    J, Fv, Fc, off = (np.broadcast_to(np.asarray(params[k], dtype=float), (rows,)) for k in ("J", "F_v", "F_c", "T_offset"))
    m = substeps_for(h) if substeps is None else int(substeps)
    dt = h / m
    q = np.array(np.broadcast_to(q0, (rows,)), dtype=float)
    v = np.array(np.broadcast_to(v0, (rows,)), dtype=float)
    Q = np.empty((n + 1, rows))
    Q[0] = q
    for k in range(n):
        uu = u[k] + off
        for _ in range(m):
            moving = v != 0.0
            drive = np.where(moving, uu - Fc * np.sign(v), np.sign(uu) * np.maximum(np.abs(uu) - Fc, 0.0))
            v_new = (J * v + dt * drive) / (J + dt * Fv)
            # Coulomb friction cannot reverse the motion: stop at zero.
            v_new = np.where(moving & (np.sign(v_new) != np.sign(v)), 0.0, v_new)
            q = q + 0.5 * dt * (v + v_new)
            v = v_new
        Q[k + 1] = q
    return Q
