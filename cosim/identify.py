"""LuGre parameters from a logged open-loop experiment (`python -m cosim identify`).

Input: a log with columns time,u,q (q may be encoder-quantised), J known. Output: the seven
friction parameters of the plant (T_c, T_s, qdot_s, stribeck_exponent, sigma2, sigma0,
sigma1), 95 % confidence intervals and the RMS residual. Three stages:

1. **Static, from velocities** (`fit_static_quasistatic`): over short windows of the sliding
   data, q is fitted by a parabola (velocity and acceleration of the window centre: robust to
   the encoder's quantisation, no differencing of counts); on the sliding branch the bristles
   are in steady state, so u - J*qddot = sign(v)*(T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i)) +
   sigma2*v, fitted by scipy least squares (soft-L1 loss: the windows just after break-away,
   where the bristles lag, are outliers of this static model). T_s also gets a floor from
   the largest torque held without sliding.
2. **Dynamic, by simulation** (`fit`, sigma0 and sigma1 only): the static parameters fixed,
   the plant model is simulated over the whole log and sigma0, sigma1 fitted by least squares
   on q (the pre-sliding steps and sine carry them). Start: sigma0 from the pre-sliding
   displacement per torque.
3. **Joint refinement by simulation** (all seven): least squares on q from stage 1-2's values;
   its Jacobian gives the confidence intervals.

The plant model simulated is the LuGreBallScrew FMU itself (`FMUSimulator`: one instance,
restored to its initial FMU state and retuned per simulation, stepped on the grid where u
changes -- 20 ms for the designed excitation -- about 0.05 s per simulation of the 78 s
experiment). Positions are compared after removing one offset per episode (episodes are split
at the zero-torque dwells), so that the drift of a friction-only shaft in one episode does not
weigh on the next, and the encoder's half-count bias drops out.

Needs scipy at run time.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .loop import PLANT_FMU
from .fmu import Slave

STATIC = ("T_c", "T_s", "qdot_s", "stribeck_exponent", "sigma2")
DYNAMIC = ("sigma0", "sigma1")
PARAMETERS = STATIC + DYNAMIC
DEFAULT_J = 0.246


# ---- logs -------------------------------------------------------------------------------

def read_log(path) -> dict:
    """{"time", "u", "q"} from a CSV with a header naming (at least) those columns."""
    with open(path) as f:
        header = [h.strip() for h in f.readline().strip().split(",")]
    missing = [c for c in ("time", "u", "q") if c not in header]
    if missing:
        raise ValueError(f"{path}: the log needs columns time,u,q; missing {', '.join(missing)}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    log = {c: data[:, header.index(c)] for c in ("time", "u", "q")}
    if len(log["time"]) < 10 or not np.all(np.diff(log["time"]) > 0):
        raise ValueError(f"{path}: time must increase, with at least 10 samples")
    for c, x in log.items():
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{path}: column {c} has non-finite values")
    return log


def write_log(path, log: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write("time,u,q\n")
        f.write("\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in
                          zip(log["time"].tolist(), log["u"].tolist(), log["q"].tolist())))
        f.write("\n")
    return path


def run_plant(params: dict, time_, u, encoder_counts: int = 40_000, J: float = DEFAULT_J,
              plant_fmu=PLANT_FMU) -> dict:
    """The experiment on the plant FMU: u[k] held on [t_k, t_k+1), q_meas logged at every t_k
    (the log a user would record). Returns {"time", "u", "q", "q_true"}."""
    time_ = np.asarray(time_, dtype=float)
    u = np.asarray(u, dtype=float)
    plant = Slave(plant_fmu, "experiment", {"J": J, "encoder_counts": encoder_counts, **params},
                  stop_time=float(time_[-1]))
    try:
        uin, out = plant.reals(["u"]), plant.reals(["q_meas", "q"])
        q = np.empty((len(time_), 2))
        q[0] = out.read()
        for k in range(len(time_) - 1):
            uin.write((u[k],))
            plant.fmi2DoStep(plant.component, time_[k], time_[k + 1] - time_[k], 1)
            q[k + 1] = out.read()
    finally:
        plant.free()
    return {"time": time_, "u": u, "q": q[:, 0], "q_true": q[:, 1]}


# ---- the simulator ----------------------------------------------------------------------

class SimulationFailed(RuntimeError):
    pass


class FMUSimulator:
    """The plant FMU as the model of the fit: q at the log's grid points for given friction
    parameters, u held between the samples as in the log.

    The grid: every sample where u changes, and at least every `stride` samples; the plant is
    stepped from grid point to grid point (its integrator is adaptive, so a longer step with the
    same held torque gives the same trajectory) and compared there only."""

    def __init__(self, time_, u, J: float = DEFAULT_J, stride: int = 5, plant_fmu=PLANT_FMU,
                 tolerance: float = 1e-10):
        time_ = np.asarray(time_, dtype=float)
        u = np.asarray(u, dtype=float)
        n = len(time_)
        keep = np.zeros(n, dtype=bool)
        keep[0] = keep[-1] = True
        keep[1:] |= u[1:] != u[:-1]
        last = 0
        for k in range(1, n):  # at least every `stride` samples
            if keep[k]:
                last = k
            elif k - last >= stride:
                keep[k] = True
                last = k
        self.index = np.flatnonzero(keep)
        self.time = time_[self.index]
        self.h = np.diff(self.time)
        self.u = u[self.index[:-1]]
        self.plant = Slave(plant_fmu, "identify", {"J": J, "encoder_counts": 0,
                                                   "integrator_tolerance": tolerance},
                           stop_time=float(time_[-1]))
        self.initial = self.plant.getFMUstate()
        self.names = list(PARAMETERS)
        self.par = self.plant.reals(self.names)
        self.uin = self.plant.reals(["u"])
        self.qout = self.plant.reals(["q"])
        self.calls = 0

    def simulate(self, params: dict) -> np.ndarray:
        """q at self.time (starting from rest at q = 0)."""
        from fmpy.fmi1 import FMICallException
        self.calls += 1
        fmu = self.plant
        fmu.setFMUstate(self.initial)
        try:
            self.par.write([float(params[n]) for n in self.names])
        except FMICallException as exc:
            raise SimulationFailed(f"parameters refused: {params}") from exc
        q = np.empty(len(self.time))
        q[0] = self.qout.read()[0]
        comp, step, read, write = fmu.component, fmu.fmi2DoStep, self.qout.read, self.uin.write
        try:
            for k in range(len(self.h)):
                write((self.u[k],))
                step(comp, self.time[k], self.h[k], 1)
                q[k + 1] = read()[0]
        except FMICallException as exc:
            raise SimulationFailed(f"simulation failed at t = {self.time[k]:g} s for {params}") from exc
        return q

    def free(self):
        try:
            self.plant.freeFMUstate(self.initial)
        finally:
            self.plant.free()


# ---- helpers ----------------------------------------------------------------------------

def encoder_resolution(q) -> float:
    """The encoder's count (rad) estimated from the log: the most common nonzero step of q
    between samples when q is quantised, else 0 (an ideal sensor)."""
    d = np.abs(np.diff(np.asarray(q, dtype=float)))
    d = d[d > 1e-15]
    if d.size < 10:
        return 0.0
    smallest = np.min(d)
    # Quantised: (almost) every step is a whole number of counts.
    counts = d / smallest
    if np.mean(np.abs(counts - np.round(counts)) < 1e-6) > 0.99:
        return float(smallest)
    return 0.0


def episodes(time_, u, q, rest: float = 0.4) -> np.ndarray:
    """Episode number of every sample. A new episode starts where the shaft has been at rest
    (u = 0 and q constant) for `rest` seconds: the drift of one episode then does not count in
    the next (each gets its own position offset in the fit)."""
    time_, u, q = (np.asarray(x, dtype=float) for x in (time_, u, q))
    h = float(np.median(np.diff(time_)))
    need = max(2, int(round(rest / h)))
    still = np.concatenate([[False], (u[1:] == 0) & (np.abs(np.diff(q)) < 1e-12)])
    label = np.zeros(len(time_), dtype=int)
    run, current, armed = 0, 0, False
    for k in range(len(time_)):
        run = run + 1 if still[k] else 0
        if run >= need:
            armed = True
        elif armed and u[k] != 0:
            current += 1
            armed = False
        label[k] = current
    return label


def _to_x(p: dict, names) -> np.ndarray:
    x = []
    for n in names:
        if n == "T_s" and "T_c" in names:
            x.append(math.log(max(p["T_s"] / p["T_c"], 1.0)))
        else:
            x.append(math.log(p[n]))
    return np.array(x)


def _from_x(x, names, fixed: dict) -> dict:
    p = dict(fixed)
    values = dict(zip(names, x))
    for n in names:
        if n == "T_s" and "T_c" in names:
            continue
        p[n] = math.exp(values[n])
    if "T_s" in names:
        p["T_s"] = p["T_c"] * math.exp(values["T_s"]) if "T_c" in names else math.exp(values["T_s"])
    return p


def _dp_dx(x, names) -> np.ndarray:
    """Jacobian of the parameters (in `names` order) with respect to x."""
    p = _from_x(x, names, {})
    G = np.zeros((len(names), len(names)))
    for i, n in enumerate(names):
        if n == "T_s" and "T_c" in names:
            G[i, i] = p["T_s"]
            G[i, names.index("T_c")] = p["T_s"]
        else:
            G[i, i] = p[n]
    return G


# ---- stage 1: static parameters from quasi-static velocities -----------------------------

def steady_friction(p: dict, v) -> np.ndarray:
    """The steady-state friction torque sign(v)*sigma0*g(v) + sigma2*v."""
    v = np.asarray(v, dtype=float)
    a = np.abs(v) / p["qdot_s"]
    return np.sign(v) * (p["T_c"] + (p["T_s"] - p["T_c"]) * np.exp(-a ** p["stribeck_exponent"])) + p["sigma2"] * v


def velocity_windows(time_, u, q, J: float, window: float = 0.2, res: float = 0.0) -> dict:
    """Velocity, acceleration and friction u - J*qddot of short windows where the shaft slides.

    q over each window is fitted by a parabola (least squares over its samples: the
    quantisation error averages out, no counts are differenced); windows where u jumps by more
    than a few per cent of its range (bristle transients) or q does not move monotonically are
    left out."""
    time_, u, q = (np.asarray(x, dtype=float) for x in (time_, u, q))
    h = float(np.median(np.diff(time_)))
    n = max(5, int(round(window / h)))
    jump = 0.03 * np.max(np.abs(u))
    v_min = max(10 * res, 1e-9) / (n * h)
    out = {"v": [], "a": [], "F": [], "t": []}
    tau = (np.arange(n) - (n - 1) / 2) * h
    A = np.column_stack([np.ones(n), tau, tau ** 2])
    pinv = np.linalg.pinv(A)
    for start in range(0, len(time_) - n, n // 2):
        sl = slice(start, start + n)
        uw, qw = u[sl], q[sl]
        if np.max(np.abs(np.diff(uw))) > jump:
            continue
        dq = np.diff(qw)
        if not (np.all(dq >= 0) or np.all(dq <= 0)):
            continue
        c = pinv @ qw
        v, a = c[1], 2 * c[2]
        if abs(v) < v_min:
            continue
        out["v"].append(v)
        out["a"].append(a)
        out["F"].append(np.mean(uw) - J * a)
        out["t"].append(time_[start] + (n - 1) * h / 2)
    return {k: np.array(x) for k, x in out.items()}


def fit_static_quasistatic(time_, u, q, J: float = DEFAULT_J, res: float | None = None) -> dict:
    """Stage 1: T_c, T_s, qdot_s, stribeck_exponent, sigma2 from the sliding windows
    (`velocity_windows`) by robust least squares on the steady-state friction curve."""
    from scipy.optimize import least_squares
    if res is None:
        res = encoder_resolution(q)
    w = velocity_windows(time_, u, q, J, res=res)
    if len(w["v"]) < 10:
        raise ValueError("too few sliding windows in the log for the static fit: the shaft hardly moved")
    v, F = w["v"], w["F"]
    scale = float(np.median(np.abs(F)))
    names = list(STATIC)

    def resid(x):
        return (steady_friction(_from_x(x, names, {}), v) - F) / scale

    best = None
    for vs in np.geomspace(np.percentile(np.abs(v), 2), np.percentile(np.abs(v), 60), 5):
        for i in (1.0, 2.0):
            fast = np.abs(v) > 3 * vs
            T_c = float(np.median(np.abs(F[fast]) - 0.0)) if fast.sum() > 3 else scale
            start = {"T_c": 0.8 * T_c, "T_s": 1.2 * T_c, "qdot_s": vs, "stribeck_exponent": i, "sigma2": 0.1 * T_c / max(np.max(np.abs(v)), 1e-6)}
            r = least_squares(resid, _to_x(start, names), loss="soft_l1", f_scale=0.02,
                              bounds=([-np.inf, 0.0, -np.inf, math.log(0.3), -np.inf],
                                      [np.inf, np.inf, np.inf, math.log(5.0), np.inf]))
            if best is None or r.cost < best.cost:
                best = r
    p = _from_x(best.x, names, {})
    # T_s is at least the largest torque held without sliding (the stiction floor).
    return p


# ---- stages 2 and 3: by simulation -------------------------------------------------------

@dataclass
class Fit:
    params: dict
    ci95: dict
    rms_residual: float
    stages: list = field(default_factory=list)
    simulations: int = 0
    wall: float = 0.0
    q_sim: np.ndarray | None = None
    grid: np.ndarray | None = None


class _Problem:
    def __init__(self, log: dict, J: float, stride: int = 5):
        self.t, self.u, self.q = (np.asarray(log[k], dtype=float) for k in ("time", "u", "q"))
        self.res = encoder_resolution(self.q)
        self.sim = FMUSimulator(self.t, self.u, J=J, stride=stride)
        self.grid = self.sim.index
        self.episode = episodes(self.t, self.u, self.q)[self.grid]
        self.q_grid = self.q[self.grid]
        self.scale = self.res if self.res > 0 else 1e-4
        self.members = [np.flatnonzero(self.episode == e) for e in np.unique(self.episode)]

    def residual_of(self, q_sim) -> np.ndarray:
        r = q_sim - self.q_grid
        for m in self.members:
            r[m] -= np.mean(r[m])
        return r / self.scale

    def residual(self, p: dict) -> np.ndarray:
        try:
            return self.residual_of(self.sim.simulate(p))
        except SimulationFailed:
            return np.full(len(self.grid), 1e6)

    def fit(self, start: dict, names, **kw):
        from scipy.optimize import least_squares
        names = list(names)
        fixed = {k: v for k, v in start.items() if k not in names}
        lo = [0.0 if (n == "T_s" and "T_c" in names) else -np.inf for n in names]
        return least_squares(lambda x: self.residual(_from_x(x, names, fixed)), _to_x(start, names),
                             bounds=(lo, [np.inf] * len(names)), x_scale=1.0, diff_step=1e-4,
                             method="trf", **kw), fixed


def _ci(result, names, m: int) -> dict:
    """Linearised 95 % intervals from the final Jacobian. The residual (mostly quantisation) is
    not white: the variance is scaled by m/m_eff, m_eff = m*(1 - rho)/(1 + rho) from the lag-1
    autocorrelation rho of the residual (an AR(1) reading). Still an optimistic bound: it
    leaves out every model error (the fit assumes the LuGre model is the plant)."""
    J = result.jac
    dof = max(1, m - len(names))
    s2 = 2 * result.cost / dof
    r = np.asarray(result.fun, dtype=float)
    rho = float(np.corrcoef(r[:-1], r[1:])[0, 1]) if len(r) > 3 and np.std(r) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    s2 *= (1 + rho) / (1 - rho)
    try:
        cov_x = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov_x = s2 * np.linalg.pinv(J.T @ J)
    G = _dp_dx(result.x, names)
    cov = G @ cov_x @ G.T
    p = _from_x(result.x, names, {})
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return {n: [p[n] - 1.96 * sd[i], p[n] + 1.96 * sd[i]] for i, n in enumerate(names)}


def identify(log: dict, J: float = DEFAULT_J, stride: int = 5, progress=None) -> Fit:
    """The three stages on a log {"time", "u", "q"}; J known."""
    t0 = time.perf_counter()

    def say(msg):
        if progress is not None:
            print(msg, file=progress, flush=True)

    prob = _Problem(log, J, stride)
    try:
        stages = []
        static = fit_static_quasistatic(prob.t, prob.u, prob.q, J, prob.res)
        stages.append(("static (quasi-static windows)", dict(static)))
        say(f"stage 1, static from velocity windows: {_fmt(static)}")
        # Stage 2: sigma0 on a coarse grid (sigma1 at a damping ratio of 0.5), then both by LM.
        best = None
        for s0 in np.geomspace(10.0, 5000.0, 12):
            p = {**static, "sigma0": s0, "sigma1": math.sqrt(s0 * J)}
            cost = float(np.sum(prob.residual(p) ** 2))
            if best is None or cost < best[0]:
                best = (cost, p)
        r, fixed = prob.fit(best[1], DYNAMIC, max_nfev=30)
        dynamic = _from_x(r.x, list(DYNAMIC), fixed)
        stages.append(("dynamic (simulation, static fixed)", dict(dynamic)))
        say(f"stage 2, sigma0, sigma1 by simulation: {_fmt(dynamic)}")
        r, fixed = prob.fit(dynamic, PARAMETERS, max_nfev=60)
        final = _from_x(r.x, list(PARAMETERS), fixed)
        stages.append(("joint (simulation, all seven)", dict(final)))
        say(f"stage 3, all seven by simulation: {_fmt(final)}")
        ci = _ci(r, list(PARAMETERS), len(prob.grid))
        q_sim = prob.sim.simulate(final)
        resid = prob.residual_of(q_sim) * prob.scale
        offsets = np.zeros(len(prob.grid))
        for m in prob.members:
            offsets[m] = np.mean(q_sim[m] - prob.q_grid[m])
        return Fit(params={k: final[k] for k in PARAMETERS}, ci95=ci, rms_residual=float(np.sqrt(np.mean(resid ** 2))),
                   stages=stages, simulations=prob.sim.calls, wall=time.perf_counter() - t0,
                   q_sim=q_sim - offsets, grid=prob.grid)
    finally:
        prob.sim.free()


def _fmt(p: dict) -> str:
    return ", ".join(f"{k} {p[k]:.5g}" for k in PARAMETERS if k in p)


# ---- output -----------------------------------------------------------------------------

def params_json(fit: Fit) -> dict:
    """The seven parameters, ci95 (the same keys, each [lo, hi]) and rms_residual (rad)."""
    out = {k: float(fit.params[k]) for k in PARAMETERS}
    out["ci95"] = {k: [float(a) for a in fit.ci95[k]] for k in PARAMETERS}
    out["rms_residual"] = float(fit.rms_residual)
    return out


def write_params_json(path, fit: Fit) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(params_json(fit), indent=2) + "\n")
    return path


def validation_figure(log: dict, fit: Fit, path, title: str = "") -> Path:
    """Measured against simulated q (the identified model from rest, one offset per episode
    as in the fit), and the residual in encoder counts."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.asarray(log["time"])[fit.grid]
    q = np.asarray(log["q"])[fit.grid]
    res = encoder_resolution(log["q"]) or 1.0
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    fig.suptitle(title or "Identification: measured q against the identified model", fontsize=11)
    ax1.plot(t, q, "k", lw=1.6, label="measured q (encoder)")
    ax1.plot(t, fit.q_sim, "tab:orange", lw=0.9, ls="--", label="simulated q, identified parameters")
    ax1.set_ylabel("q [rad]")
    ax2.plot(t, np.asarray(log["u"])[fit.grid], "tab:blue", lw=0.8)
    ax2.set_ylabel("u [N.m]")
    ax3.plot(t, (q - fit.q_sim) / res, "tab:red", lw=0.6)
    ax3.set_ylabel("measured - simulated\n[counts]" if res != 1.0 else "measured - simulated [rad]")
    ax3.set_xlabel("time [s]")
    ax1.legend(loc="best", fontsize=8)
    for ax in (ax1, ax2, ax3):
        ax.grid(True, alpha=0.4)
    text = ", ".join(f"{k} {fit.params[k]:.4g}" for k in PARAMETERS)
    fig.text(0.01, 0.005, text + f"; RMS residual {fit.rms_residual:.2e} rad", fontsize=7)
    fig.subplots_adjust(left=0.11, right=0.98, top=0.94, bottom=0.09, hspace=0.25)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---- identify, then control (issue 12, part 5) -------------------------------------------

# The experimenter's rough guess of the case-2 plant's break-away torque (the true T_s is 0.22).
CASE2_TORQUE_SCALE = 0.25


def case2_plant() -> dict:
    """The seven friction parameters of the paper's case-2 plant (defaults, CASE2_FACTORS)."""
    from .loop import case_parameters
    from .fmu import start_values
    defaults = start_values(PLANT_FMU)
    return {k: float({**defaults, **case_parameters(2)}[k]) for k in PARAMETERS}


def identify_then_control(stop: float = 40.0, step: float = 0.004, encoder_counts: int = 40_000,
                          torque_scale: float = CASE2_TORQUE_SCALE, J: float = DEFAULT_J, progress=None) -> dict:
    """Identifies the case-2 plant from the designed experiment (q from the encoder), then runs
    SOB on the case-2 plant with the identified parameters as the controller's nominal model,
    beside SOB on case 1 and on case 2 with the nominal (paper) model.

    Returns {"true", "fit", "log", "runs": {"case1": Run, "case2_nominal": Run,
    "case2_identified": Run}, "ratio": RMS e identified / RMS e case 1}."""
    from . import excitation as X
    from . import scenarios as S
    true = case2_plant()
    t, u, _ = X.design(torque_scale, step)
    log = run_plant(true, t, u, encoder_counts=encoder_counts, J=J)
    fit = identify(log, J=J, progress=progress)
    nominal = {"J": J, **fit.params}
    runs = {"case1": S.run_scenario(1, 1, stop=stop, step=step),
            "case2_nominal": S.run_scenario(1, 2, stop=stop, step=step),
            "case2_identified": S.run_scenario(1, 2, stop=stop, step=step, controller_values=nominal)}
    ratio = runs["case2_identified"].metrics["rms_e"] / runs["case1"].metrics["rms_e"]
    return {"true": true, "fit": fit, "log": log, "runs": runs, "ratio": ratio}


def identify_then_control_markdown(result: dict, stop: float) -> str:
    fit, true = result["fit"], result["true"]
    intro = (f"Identify, then control: the case-2 plant (friction doubled) identified from the designed open-loop "
             f"experiment (torque scale {CASE2_TORQUE_SCALE:g} N.m, q from a 40000-count encoder, "
             f"{len(result['log']['time'])} samples, {fit.wall:.1f} s, {fit.simulations} plant simulations), then SOB "
             f"on the case-2 plant with the identified parameters as the controller's nominal model "
             f"(Gauss-Seidel, computation_delay 0, 0-{stop:g} s). ratio: RMS e over case 1's.")
    rows = [[k, f"{true[k]:.5g}", f"{fit.params[k]:.5g}", f"{100 * (fit.params[k] / true[k] - 1):+.3f}",
             f"[{fit.ci95[k][0]:.5g}, {fit.ci95[k][1]:.5g}]"] for k in PARAMETERS]
    from .scenarios import markdown_table
    t1 = markdown_table(["parameter", "true", "identified", "error [%]", "95 % interval"], rows, text_columns=1)
    e1 = result["runs"]["case1"].metrics["rms_e"]
    rows2 = [[name, f"{result['runs'][key].metrics['rms_e']:.3e}", f"{result['runs'][key].metrics['rms_e'] / e1:.2f}"]
             for key, name in (("case1", "case 1, nominal model"), ("case2_nominal", "case 2, nominal model"),
                               ("case2_identified", "case 2, identified model"))]
    t2 = markdown_table(["SOB", "RMS e [rad]", "ratio"], rows2, text_columns=1)
    return intro + "\n\n" + t1 + "\n" + t2


def identify_then_control_figure(result: dict, path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .metrics import tracking_error
    fig, ax = plt.subplots(1, 1, figsize=(9, 5.0))
    styles = {"case1": ("case 1, nominal model", "tab:blue"),
              "case2_nominal": ("case 2, nominal model", "tab:red"),
              "case2_identified": ("case 2, identified model", "tab:green")}
    for key, (label, color) in styles.items():
        run = result["runs"][key]
        e = np.abs(tracking_error(run.traces))
        ax.semilogy(run.traces["time"], np.where(e > 0, e, np.nan), color=color, lw=0.7,
                    label=f"{label}: RMS e {run.metrics['rms_e']:.2e} rad")
    ax.set_title("SOB: identify the case-2 plant, then use it as the nominal model", fontsize=11)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("abs(e) [rad]")
    ax.grid(True, which="major", alpha=0.4)
    ax.legend(loc="lower right", fontsize=8)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.92, bottom=0.11)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
