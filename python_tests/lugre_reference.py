"""Independent reference for the LuGre ball-screw plant (eqs. 1-5), integrated with scipy.

The FMU holds its inputs constant over each communication step (zero-order hold), so the
reference restarts the integrator on every communication interval with the same held torque:
the right-hand side is smooth inside an interval and the discontinuities of u are never crossed.
"""
import math

import numpy as np
from scipy.integrate import odeint, solve_ivp

# The paper's Table 1 (sigma2 = 0.05, i = 2) written out here on purpose, not read from the FMU:
# this simulator is the independent check of the FMU, so it must not take its numbers from it
# (test_model_description.py checks the FMU's start values against the same contract).
PAPER = dict(J=0.246, sigma0=86.4, sigma1=4.7, sigma2=0.05, T_c=0.088, T_s=0.11,
             qdot_s=0.056, stribeck_exponent=2.0)

# Case 2 of the paper: T_c, T_s, sigma0, sigma1, sigma2 doubled (written out, as PAPER, to check
# the plant's declared StudyCase against).
CASE2 = dict(PAPER, **{k: 2.0 * PAPER[k] for k in ("T_c", "T_s", "sigma0", "sigma1", "sigma2")})

# The stick-slip torque profiles of the Model Exchange checks (test_model_exchange.py and its
# error budget, me_error_budget.py): 20 s at 4 ms, held per step; the cases scale the torque
# with the friction.
ME_STEP, ME_STEPS = 0.004, 5000
_ME_TIME = np.arange(ME_STEPS) * ME_STEP
ME_PROFILES = {
    "sin0.1Hz": 0.15 * np.sin(2 * np.pi * 0.1 * _ME_TIME),
    "two-tone": 0.12 * np.sin(2 * np.pi * 0.05 * _ME_TIME) + 0.03 * np.sin(2 * np.pi * 0.37 * _ME_TIME),
}
ME_CASES = {"paper": (PAPER, 1.0), "case2-torque-x2": (CASE2, 2.0)}

# Canudas de Wit, Olsson, Astrom, Lischinsky (IEEE TAC 1995): stiff everywhere.
CANUDAS = dict(J=1.0, sigma0=1e5, sigma1=math.sqrt(1e5), sigma2=0.4, T_c=1.0, T_s=1.5,
               qdot_s=0.001, stribeck_exponent=2.0)


class Plant:
    """x = [q, qdot, z]; the torque u_total = u + T_load is a constant per interval."""

    def __init__(self, J, sigma0, sigma1, sigma2, T_c, T_s, qdot_s, stribeck_exponent):
        self.J, self.s0, self.s1, self.s2 = J, sigma0, sigma1, sigma2
        self.Tc, self.Ts, self.vs, self.e = T_c, T_s, qdot_s, stribeck_exponent

    def g(self, v):
        return (self.Tc + (self.Ts - self.Tc) * math.exp(-(abs(v) / self.vs) ** self.e)) / self.s0

    def rhs(self, x, u):
        _, v, z = x
        zdot = v - abs(v) / self.g(v) * z
        tf = self.s0 * z + self.s1 * zdot
        return [v, (u - self.s2 * v - tf) / self.J, zdot]

    def jac(self, x, u):
        _, v, z = x
        g = self.g(v)
        # d(|v|/g)/dv, with g'(v) from the Stribeck curve
        a = abs(v) / self.vs
        if v == 0.0:
            dphi = 0.0
        else:
            dgdv = -(self.Ts - self.Tc) / self.s0 * math.exp(-a ** self.e) * self.e * a ** (self.e - 1) \
                * math.copysign(1.0, v) / self.vs
            dphi = math.copysign(1.0, v) / g - abs(v) * dgdv / g ** 2
        dzdot_dv = 1.0 - dphi * z
        dzdot_dz = -abs(v) / g
        return [[0.0, 1.0, 0.0],
                [0.0, (-self.s2 - self.s1 * dzdot_dv) / self.J, (-self.s0 - self.s1 * dzdot_dz) / self.J],
                [0.0, dzdot_dv, dzdot_dz]]


def simulate_zoh(params, u_values, h, x0=(0.0, 0.0, 0.0), method="LSODA", rtol=1e-10, atol=1e-14):
    """States at the communication points t_k = k*h, k = 0..len(u_values), with u_values[k]
    held on [t_k, t_k + h). Returns an array of shape (len(u_values) + 1, 3)."""
    plant = Plant(**params)
    x = np.array(x0, dtype=float)
    out = np.empty((len(u_values) + 1, 3))
    out[0] = x
    for k, u in enumerate(u_values):
        u = float(u)
        if method == "LSODA":
            # odeint: Fortran LSODA, cheap per call; restarted on every interval.
            sol, info = odeint(lambda y, t: plant.rhs(y, u), x, [0.0, h],
                               Dfun=lambda y, t: plant.jac(y, u), rtol=rtol,
                               atol=atol, mxstep=100000, full_output=True, tfirst=False)
            if info["message"] != "Integration successful.":
                raise RuntimeError(f"reference failed on interval {k}: {info['message']}")
            x = sol[-1]
        else:
            sol = solve_ivp(lambda t, y: plant.rhs(y, u), (0.0, h), x, method=method, rtol=rtol,
                            atol=atol, jac=lambda t, y: plant.jac(y, u))
            if not sol.success:
                raise RuntimeError(f"reference failed on interval {k}: {sol.message}")
            x = sol.y[:, -1]
        out[k + 1] = x
    return out
