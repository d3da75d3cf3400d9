"""Error budget of Model Exchange in fmpy's CVode against the FMU's Co-Simulation (not a test).

    .venv/bin/python python_tests/me_error_budget.py [paper|case2-torque-x2] [sin0.1Hz|two-tone]

Takes the profiles of test_model_exchange.py and measures, against scipy Radau at rtol 1e-12
(restarted on every 4 ms step with the held torque, lugre_reference.simulate_zoh):
- CS's own error (the packaged FMU, dist/LuGreBallScrew.fmu);
- CVode's error as fmpy drives it (simulateME: BDF, atol = rtol * nominals, CVodeReInit at every
  input event, i.e. at every t_k), here on the Python right-hand side of lugre_reference so that
  the variants below need no rebuild: as is, with an event indicator qdot (CVode stops at the
  |qdot| kink and restarts), and with other nominals;
- the per-step (local) errors of CVode by regime: stick, slow slip, slip.
The real fmpy run on the FMU gives the same figures (test_model_exchange.py prints them).
Takes a few minutes per case and profile.
"""
import math
import os
import sys

import numpy as np
from fmpy.sundials import CVodeSolver

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lugre_reference import ME_CASES as CASES, ME_PROFILES as PROFILES, ME_STEP as H, ME_STEPS as N  # noqa: E402
from lugre_reference import Plant, simulate_zoh  # noqa: E402


class HeldInput:
    """fmpy's root function applies the input before it evaluates the indicators; here the held
    torque is set by the loop itself."""

    def apply(self, *_args, **_kwargs):
        pass


def nominals_of(params):
    """The FMU's nominals: the CS error scale [1 rad, qdot_s, T_s/sigma0]."""
    return [1.0, params["qdot_s"], params["T_s"] / params["sigma0"]]


def cvode(params, u, rtol, nominal=None, event=False, start_from=None):
    """fmpy's simulateME loop on the Python plant: u[k] on [t_k, t_k+1), CVode restarted at every
    t_k (and at every root of qdot with `event`). With `start_from` (states at t_k), every step
    starts from the given state instead: the local errors. Returns (states at t_k, roots)."""
    plant = Plant(**params)
    s = {"x": np.zeros(3), "u": float(u[0])}
    nominal = nominals_of(params) if nominal is None else nominal

    def copy_in(ptr, _n):
        for i in range(3):
            ptr[i] = s["x"][i]

    def copy_out(ptr, _n):
        s["x"] = np.array([ptr[i] for i in range(3)])

    def derivatives(ptr, _n):
        for i, d in enumerate(plant.rhs(s["x"], s["u"])):
            ptr[i] = d

    def indicators(ptr, _n):
        ptr[0] = s["x"][1]

    def nominals(ptr, _n):
        for i in range(3):
            ptr[i] = nominal[i]

    solver = CVodeSolver(nx=3, nz=1 if event else 0, get_x=copy_in, set_x=copy_out, get_dx=derivatives,
                         get_z=indicators, get_nominals=nominals, set_time=lambda t: None, input=HeldInput(),
                         startTime=0.0, maxStep=20.0 / 50, relativeTolerance=rtol)
    out = np.empty((N + 1, 3))
    out[0] = s["x"]
    t, roots = 0.0, 0
    for k in range(N):
        if start_from is not None:
            s["x"] = start_from[k].copy()
            solver.reset(k * H)
        t_next = (k + 1) * H
        while True:
            found, _, t = solver.step(t, t_next)
            if found and not math.isclose(t, t_next):
                roots += 1
                solver.reset(t)  # fmpy: event mode does nothing, then CVodeReInit
                continue
            break
        out[k + 1] = s["x"]
        if k + 1 < N:
            s["u"] = float(u[k + 1])
        solver.reset(t)  # the input event at t_k+1
    del solver
    return out, roots


def co_simulation(params, u):
    from fmpy import extract, read_model_description

    import fmu_helpers as H_

    unzipdir = extract(str(H_.FMU_PATH))
    md = read_model_description(unzipdir)
    slave = H_.initialized_slave(unzipdir, md, params)
    try:
        return np.asarray(H_.run_steps(slave, md, u, H, outputs=("q",))["q"])
    finally:
        H_.close(slave)


def main(case, profile):
    params, scale = CASES[case]
    u = scale * PROFILES[profile]
    ref = simulate_zoh(params, u, H, method="Radau", rtol=1e-12, atol=1e-16)
    dq = lambda x: np.max(np.abs(x[:, 0] - ref[:, 0]))  # noqa: E731
    q_cs = co_simulation(params, u)
    print(f"{case} {profile}: max |q| = {np.max(np.abs(ref[:, 0])):.3f}, max |qdot| = {np.max(np.abs(ref[:, 1])):.3f}, "
          f"max |z| = {np.max(np.abs(ref[:, 2])):.3e} (T_s/sigma0 = {nominals_of(params)[2]:.3e})")
    print(f"  CS vs reference: {np.max(np.abs(q_cs - ref[:, 0])):.2e} rad")
    for rtol in (1e-10, 1e-11):
        base, _ = cvode(params, u, rtol)
        with_event, roots = cvode(params, u, rtol, event=True)
        print(f"  rtol {rtol:g}: CVode vs reference {dq(base):.3e}, vs CS {np.max(np.abs(base[:, 0] - q_cs)):.3e}; "
              f"with an event indicator qdot ({roots} roots) {dq(with_event):.3e}, "
              f"change {np.max(np.abs(with_event[:, 0] - base[:, 0])):.1e}")
    b = nominals_of(params)
    for label, factors in [("q / 10", [0.1, 1, 1]), ("z nominal 1e-5", [1, 1, 1e-5 / b[2]]), ("qdot / 1000", [1, 1e-3, 1]),
                           ("z / 1000", [1, 1, 1e-3]), ("all / 1000 (atol ~ 0)", [1e-3] * 3), ("all x 1000", [1e3] * 3)]:
        x, _ = cvode(params, u, 1e-10, nominal=[b[i] * factors[i] for i in range(3)])
        print(f"  rtol 1e-10, nominals {label}: CVode vs reference {dq(x):.3e}")
    local, _ = cvode(params, u, 1e-10, start_from=ref[:-1])
    error = local[1:, 0] - ref[1:, 0]
    v = np.abs(ref[:-1, 1])
    for label, mask in [("stick |qdot| < 1e-3", v < 1e-3), ("slow 1e-3 .. 0.02", (v >= 1e-3) & (v < 0.02)), ("slip > 0.02", v >= 0.02)]:
        print(f"  local errors in q, {label}: {mask.sum()} steps, sum {error[mask].sum():.2e}, sum |.| {np.abs(error[mask]).sum():.2e}")


if __name__ == "__main__":
    main(*(sys.argv[1:3] if len(sys.argv) >= 3 else ("paper", "two-tone")))
