"""LuGre parameters from any logged experiment (`python -m cosim identify`), issue 19.

Input: a log with columns time,u,q (optional qdot), a constant sample period of 0.5-10 ms, open
or closed loop (u what the actuator applied, q what the encoder read). Output: the LuGre
parameters T_c, T_s, qdot_s, stribeck_exponent, sigma2, sigma0, sigma1, the inertia J (unless
given) and a constant offset torque T_offset (u_effective = u + T_offset), with 95 % intervals,
the RMS residual, the classic baseline and, on held-out data, the validation.

Stages (docs/identification.md):
1. the classic baseline, Coulomb + viscous + offset with J, by linear least squares
   (cosim.identify_baseline): also the start of T_c, sigma2, J, T_offset;
2. a start grid over qdot_s, T_s/T_c and sigma0 simulated on 0.3 s windows (cosim.identify_fit);
3. multiple shooting on 0.3 s windows: Levenberg-Marquardt on the global parameters and each
   window's initial state (q0, qdot0, z0, estimated from the measured q first);
4. the joint refinement on 0.6 s windows from stage 3's values; its Jacobian gives the intervals.
The model is simulated by cosim.lugre_sim (numpy, vectorised over windows), not the FMU.
Then the diagnosis (`diagnose`): converged? a bound hit? a residual that quantisation and noise
do not explain?
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import identify_fit as F
from . import lugre_sim
from .identify_baseline import fit_baseline
from .identify_log import Log, as_log, encoder_resolution, read_log, smooth_span, write_log  # noqa: F401 (API)
from .loop import PLANT_FMU
from .fmu import DEFAULT_STEP, Slave, declared

FRICTION = ("T_c", "T_s", "qdot_s", "stribeck_exponent", "sigma2", "sigma0", "sigma1")
PARAMETERS = F.PARAMETERS          # the friction seven, J, T_offset
STATIC = FRICTION[:5]
DYNAMIC = FRICTION[5:]
DEFAULT_J = declared("LuGreBallScrew").start_values()["J"]
DEFAULT_BUDGET = 55.0              # s of CPU time for the fit, all stages (identify_fit.clock)
WINDOWS = (0.3, 0.6)               # multiple-shooting window lengths [s]: stage 3, stage 4
UNITS = {"rotary": {"torque": "N.m", "position": "rad", "inertia": "kg.m2"},
         "linear": {"torque": "N", "position": "m", "inertia": "kg"}}


class PoorFit(RuntimeError):
    """The fit cannot be trusted (did not converge, hit a bound, or leaves an unexplained residual)."""


@dataclass
class Fit:
    params: dict
    ci95: dict
    rms_residual: float
    axis: str = "rotary"
    J_fixed: bool = False
    baseline: dict = field(default_factory=dict)
    problems: list = field(default_factory=list)
    converged: bool = True
    expected_residual: float = 0.0
    structured_share: float = 0.0
    stages: list = field(default_factory=list)
    simulations: int = 0
    wall: float = 0.0
    validation: dict | None = None
    validation_traces: dict | None = None


def _say(progress, msg):
    if progress is not None:
        print(msg, file=progress, flush=True)


def identify(log, J: float | None = None, budget: float = DEFAULT_BUDGET, progress=None,
             axis: str = "rotary", windows=WINDOWS, steady_spans: tuple | None = None) -> Fit:
    """The stages above on a log (a Log or {"time", "u", "q"[, "qdot"]}); J identified unless given.

    steady_spans: (before, after) [s], how long the velocity must be constant around a steady
    point beyond its own 0.2 s (identify_fit.steady_sliding; default off, (0, 0))."""
    if axis not in UNITS:
        raise ValueError(f"axis must be 'rotary' or 'linear', not {axis!r}")
    if J is not None and not J > 0:
        raise ValueError(f"J must be > 0, not {J}")
    if not budget > 0:
        raise ValueError(f"budget must be > 0 s, not {budget}")
    wall0 = time.perf_counter()
    t0 = F.clock()
    deadline = t0 + budget
    log = as_log(log)
    res = encoder_resolution(log.q)
    unit = UNITS[axis]["position"]
    _say(progress, f"log: {len(log.time)} samples, {log.h * 1e3:.4g} ms, {log.time[-1] - log.time[0]:.1f} s; "
                   f"encoder count {res:.4g} {unit}" if res else
                   f"log: {len(log.time)} samples, {log.h * 1e3:.4g} ms; q not quantised")
    base = fit_baseline(log, J)
    _say(progress, f"stage 1, baseline (Coulomb + viscous + offset, least squares): "
                   + ", ".join(f"{k} {v:.5g}" for k, v in base.items()))
    if not base["F_c"] > 0 or not base["J"] > 0:
        raise PoorFit(f"the baseline fit gives F_c = {base['F_c']:.4g}, J = {base['J']:.4g}: the log does not "
                      f"show a friction-braked inertia (u and q of the same axis? the sign of u?)")
    scale = res if res > 0 else max(1e-6 * float(np.ptp(log.q)), 1e-12)
    tr = F.Transform(J, base["F_c"])
    st = F.FitState(tr, scale=scale, res=res, sigma_v=3 * scale / (smooth_span(log.h) * log.h), t0=t0)
    start = {"T_c": 0.9 * base["F_c"], "sigma2": max(base["F_v"], 1e-3 * base["F_c"] / max(1e-9, float(np.max(np.abs(np.diff(log.q)))) / log.h)),
             "J": base["J"] if J is None else J, "T_offset": base["T_offset"]}
    # The steady rows (F.steady_points), weighted by the scatter of u about the steady-state fit.
    static = F.steady_state_fit(log, start, steady_spans)
    steady = F.steady_points(log, spans=steady_spans)
    if static is not None and steady is not None:
        r = lugre_sim.steady_friction(static, steady["v"]) + static["J"] * steady["a"] - steady["u"] - static["T_offset"]
        steady["sigma"] = max(1.4826 * float(np.median(np.abs(r - np.median(r)))), 1e-6 * static["T_c"])
        st.steady = steady
        _say(progress, f"stage 2, {len(steady['v'])} steady-sliding points, torque scatter {steady['sigma']:.3g}")
    starts = F.grid_start(st, log, start, windows[0], lambda m: _say(progress, "stage 2," + m), keep=5,
                          spans=steady_spans)
    stages, problems = [], []
    # A few iterations from each of the best grid points (the cost has local minima where
    # the stick-slip of a window depends on sigma0), then on from the best.
    trials = []
    for k, xs in enumerate(starts):
        # Every third window: the trials need the ranking, not the precision.
        trial_deadline = t0 + (0.15 + 0.06 * k) * budget
        r = F.run_stage(st, log, xs, windows[0], trial_deadline, max_iterations=4, every=3)
        trials.append(r)
        _say(progress, f"stage 2, start {k + 1}: cost {r.cost:.6g} after {r.iterations} iterations")
    best = min(trials, key=lambda r: r.cost)
    x, nu = best.x, None
    if static is not None:
        windows = window_lengths({**tr.params(x), **{k: static[k] for k in STATIC}}, windows, log.h)
        _say(progress, f"stage 2, windows {windows[0]:.3g} s and {windows[1]:.3g} s (the falling branch's "
                       f"divergence rate {unstable_rate({**tr.params(x), **{k: static[k] for k in STATIC}}):.3g} 1/s)")
    result = None
    for i, win in enumerate(windows):
        # The short windows bring the parameters close (at most 15 iterations, 70 % of the
        # budget); the joint refinement on the longer ones takes the rest.
        last = i == len(windows) - 1
        stage_deadline = max(t0 + budget * (1.0 if last else 0.7), F.clock() + 0.02 * budget)
        if last and st.steady is not None:
            # The steady rows' scale re-read at the current parameters: their RMS about the
            # simulation fit's friction curve (not the MAD about the steady-state fit's), so
            # that a few points off the LuGre steady state neither pull the fit nor narrow the
            # intervals beyond what their scatter supports.
            r = F._steady_residual(st, x) * st.steady["sigma"]
            st.steady["sigma"] = max(st.steady["sigma"], float(np.sqrt(np.mean(r ** 2))))
            _say(progress, f"stage 4, steady-sliding rows' scatter {st.steady['sigma']:.3g}")
        result = F.run_stage(st, log, x, win, stage_deadline, max_iterations=80 if last else 15,
                             say=lambda m: _say(progress, m), robust=last)
        x = result.x
        p = tr.params(x)
        stages.append((f"multiple shooting, {win:g} s windows", dict(p), result.reason))
        _say(progress, f"stage {3 + i}, {win:g} s windows ({result.iterations} iterations, {result.reason}): "
                       + ", ".join(f"{k} {p[k]:.5g}" for k in PARAMETERS))
    cov, s2, rho = F.covariance(st, result)
    params = tr.params(x)
    sd = dict(zip(tr.names, np.sqrt(np.maximum(np.diag(cov), 0.0))))
    ci = {k: ([params[k] - 1.96 * sd[k], params[k] + 1.96 * sd[k]] if k in sd else [params[k], params[k]])
          for k in PARAMETERS}
    rms = float(np.sqrt(np.mean(result.rq ** 2)))
    fit = Fit(params=params, ci95=ci, rms_residual=rms, axis=axis, J_fixed=J is not None, baseline=base,
              stages=stages, simulations=st.simulations, converged=result.converged)
    diagnose(fit, result, st, tr, log)
    fit.wall = time.perf_counter() - wall0
    for msg in fit.problems:
        _say(progress, "warning: " + msg)
    return fit


DIVERGENCE = 4.0   # e-folds of the falling branch's divergence allowed over the short window


def unstable_rate(p: dict) -> float:
    """The fastest divergence of two nearby trajectories while sliding on the falling branch
    of the Stribeck curve: max over v of -(dG/dv + sigma2)/J (1/s; <= 0 where friction rises
    with speed everywhere), where the bristles relax faster than that (p needs sigma0). There the shaft is unstable without the controller: a window
    simulated open loop from its start state amplifies any error in that state (or in the
    simulation) by exp(rate * t)."""
    v = p["qdot_s"] * np.geomspace(1e-3, 30.0, 400)
    r = (v / p["qdot_s"]) ** p["stribeck_exponent"]
    G = p["T_c"] + (p["T_s"] - p["T_c"]) * np.exp(-r)
    dG = -(p["T_s"] - p["T_c"]) * np.exp(-r) * p["stribeck_exponent"] * r / v
    rate = -(dG + p["sigma2"]) / p["J"]
    # The friction follows its steady-state curve only where the bristles relax faster than
    # that (rate sigma0 |v| / G); slower, near zero speed, the pre-sliding spring holds it.
    return float(np.max(np.minimum(rate, p["sigma0"] * v / G)))


def window_lengths(static: dict | None, windows, h: float) -> tuple:
    """The multiple-shooting windows, shortened where the falling branch diverges fast: the
    short window at most DIVERGENCE e-folds of `unstable_rate`, the longer one in the same
    proportion (at least 8 samples). On a heavy friction's low speeds (2-3x the paper's
    Stribeck drop over a small qdot_s: 20-30 1/s) a 0.3 s window spans 7-10 e-folds: its
    simulated q depends on the start state and the parameters so strongly that the cost is
    ragged and the fit lands off (qdot_s +7 %, or sigma0 +30 % on the linear axis). The
    paper's plant and the case-2 plant (about 2 1/s) keep the defaults."""
    if static is None:
        return tuple(windows)
    rate = unstable_rate(static)
    if not rate * windows[0] > DIVERGENCE:
        return tuple(windows)
    f = DIVERGENCE / (rate * windows[0])
    return tuple(max(w * f, 8 * h) for w in windows)


def expected_residual(log: Log, rq: np.ndarray, res: float, J: float) -> float:
    """The RMS q residual that the encoder's quantisation and a white torque noise explain.

    Quantisation: res/sqrt(12). Noise: a white torque noise w held per sample moves the second
    difference of the residual by h^2 w / J per sample; its level is read from the residual's
    own second differences (beside the quantisation's 6 res^2/12), and its effect on a
    window's q residual (a random walk of the velocity after the window's q0 and qdot0 are
    fitted) is computed for the window length. Model errors are smooth in time: they add to
    the residual without adding to its second differences, which is what the test sees."""
    L1 = rq.shape[0]
    d2 = np.diff(rq, 2, axis=0)
    var_d2 = float(np.mean(d2 ** 2))
    var_w = max(var_d2 - 0.5 * res ** 2, 0.0)          # of (h^2 w / J): per-sample velocity kicks * h
    # Variance of a window's residual per unit kick variance: the double sum of the kicks with
    # the best straight line (q0, qdot0) removed.
    k = np.arange(L1)
    walk = np.cumsum(np.cumsum(np.random.default_rng(0).standard_normal((400, L1)), axis=1), axis=1)
    A = np.column_stack([np.ones(L1), k])
    resid = walk - (A @ np.linalg.lstsq(A, walk.T, rcond=None)[0]).T
    factor = float(np.mean(resid ** 2))
    return math.sqrt(res ** 2 / 12 + var_w * factor)


UNEXPLAINED = 3.0   # residual RMS over the expected RMS above which the fit is called poor
STRUCTURED = 0.06   # share of the torque residual that the state explains above which it is a model error


def structured_share(log: Log, result, J: float) -> float:
    """The share of the residual torque J * d2(residual)/dt2 (Savitzky-Golay over 80 ms, per
    window) that a function of the position or of the velocity explains (means over 100
    position bins or 24 velocity bins; the larger share, less what bins explain in noise).

    Noise -- a torque noise, the encoder's quantisation -- is not a function of the state; a
    model error mostly is (a cogging torque of q, a friction law of v the model lacks). This
    tells the two apart where the residual's size cannot: a torque noise large beside the
    encoder's count (a fine linear encoder) makes a residual of many counts that nothing
    explains."""
    from scipy.signal import savgol_filter
    from .identify_log import derivatives
    w = F.Windows(log, result.window)
    r = result.rq
    n = min(max(5, int(round(0.08 / log.h)) | 1), (r.shape[0] - 1) | 1 if r.shape[0] % 2 == 0 else r.shape[0])
    n = n if n % 2 == 1 else n - 1
    if n < 5:
        return 0.0
    tau = J * savgol_filter(r, n, 2, deriv=2, delta=log.h, axis=0)
    _, v, _ = derivatives(log)
    q, vv = w.Q.ravel(), v[w.idx].ravel()
    tau = tau.ravel()
    tau = tau - tau.mean()
    total = float(np.sum(tau ** 2))
    if total <= 0:
        return 0.0
    n_eff = tau.size / n
    shares = []
    for x, bins in ((q, 100), (np.sign(vv) * np.log1p(np.abs(vv) / max(np.percentile(np.abs(vv), 50), 1e-12)), 24)):
        edges = np.quantile(x, np.linspace(0, 1, bins + 1)) if bins == 24 else np.linspace(x.min(), x.max(), bins + 1)
        k = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        sums, counts = np.bincount(k, tau, bins), np.bincount(k, minlength=bins)
        means = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
        shares.append(float(np.sum(counts * means ** 2)) / total - bins / n_eff)
    return max(shares)


def diagnose(fit: Fit, result, st, tr, log: Log):
    """Fills fit.problems (empty: a fit that can be trusted) and fit.expected_residual."""
    p = fit.params
    if not result.converged:
        fit.problems.append(f"the fit did not converge ({result.reason})")
    lo, hi = F.EXPONENT_BOUNDS
    if p["stribeck_exponent"] <= lo * 1.001 or p["stribeck_exponent"] >= hi * 0.999:
        fit.problems.append(f"stribeck_exponent at its bound ({p['stribeck_exponent']:.3g}, bounds {lo:g}-{hi:g})")
    if p["T_s"] / p["T_c"] - 1 < 1e-3:
        fit.problems.append("T_s at its bound T_c (no Stribeck effect found: qdot_s and the exponent are undetermined)")
    exp = expected_residual(log, result.rq, st.res, p["J"])
    fit.expected_residual = exp
    fit.structured_share = structured_share(log, result, p["J"])
    if fit.rms_residual > UNEXPLAINED * exp and fit.structured_share > STRUCTURED:
        fit.problems.append(f"the residual ({fit.rms_residual:.3g}) is {fit.rms_residual / exp:.1f} x what the "
                            f"encoder's quantisation explains ({exp:.3g}), and {100 * fit.structured_share:.0f} % of the "
                            f"residual torque is a function of the position or the velocity: the model does not "
                            f"explain the data (a torque the LuGre model lacks: cogging, a position-dependent load?)")
    for k in FRICTION + ("J",):
        if k in fit.ci95 and not fit.ci95[k][0] > 0:
            fit.problems.append(f"{k} is not determined by the log (its 95 % interval includes 0)")


def _fmt(p: dict) -> str:
    return ", ".join(f"{k} {p[k]:.5g}" for k in PARAMETERS if k in p)


# ---- output -----------------------------------------------------------------------------

def params_json(fit: Fit) -> dict:
    """Item 6 of issue 19: the nine parameters, axis, ci95 (the same keys), rms_residual, and
    validation when there is one."""
    out = {k: float(fit.params[k]) for k in PARAMETERS}
    out["axis"] = fit.axis
    out["ci95"] = {k: [float(a) for a in fit.ci95[k]] for k in PARAMETERS}
    out["rms_residual"] = float(fit.rms_residual)
    if fit.validation is not None:
        out["validation"] = fit.validation
    return out


def write_params_json(path, fit: Fit) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(params_json(fit), indent=2) + "\n")
    return path


def identify_and_validate(log, J: float | None = None, axis: str = "rotary", holdout: float | None = None,
                          validation_log=None, budget: float = DEFAULT_BUDGET, progress=None) -> Fit:
    """identify() on the training data (the log, or its first 1 - holdout), then the held-out
    validation of LuGre against the baseline (cosim.identify_validate) when there is held-out
    data; without it, the same figures on the training log go to the figure only."""
    from . import identify_validate as V
    log = as_log(log)
    train, held = log, None
    if validation_log is not None:
        held = as_log(validation_log)
    elif holdout is not None:
        cut = int(round(len(log.time) * (1 - holdout)))
        if cut < 50 or len(log.time) - cut < 50:
            raise ValueError(f"--holdout {holdout}: both parts need at least 50 samples")
        train, held = log.slice(0, cut), log.slice(cut, len(log.time))
    fit = identify(train, J=J, budget=budget, progress=progress, axis=axis)
    base = {k: fit.baseline[k] for k in ("J", "F_v", "F_c", "T_offset")}
    if held is not None:
        fit.validation, traces = V.simulation_errors(held, fit.params, base)
        fit.validation_traces = {"log": held, "traces": traces, "held_out": True}
    else:
        _, traces = V.simulation_errors(train, fit.params, base)
        fit.validation_traces = {"log": train, "traces": traces, "held_out": False}
    return fit


def validation_figure(log, fit: Fit, path, title: str = "") -> Path:
    """The figure of `figure` (cosim.study calls it by this name)."""
    return figure(fit, log, path, title)


def figure(fit: Fit, log, path, title: str = "") -> Path:
    """Both models against the measurement (held-out data when there is some)."""
    from . import identify_validate as V
    base = {k: fit.baseline[k] for k in ("J", "F_v", "F_c", "T_offset")}
    if fit.validation_traces is None:
        log = as_log(log)
        fit.validation_traces = {"log": log, "traces": V.simulation_errors(log, fit.params, base)[1], "held_out": False}
    vt = fit.validation_traces
    validation = fit.validation
    if validation is None:
        validation, _ = V.simulation_errors(vt["log"], fit.params, base)
    what = "held-out data" if vt["held_out"] else "the training log (no held-out data given)"
    return V.figure(vt["log"], validation, vt["traces"], path, unit=UNITS[fit.axis]["position"],
                    title=title or f"Measured q against LuGre (identified) and Coulomb + viscous + offset, on {what}")


def run_plant(params: dict, time_, u, encoder_counts: int = 40_000, J: float = DEFAULT_J,
              plant_fmu=PLANT_FMU) -> dict:
    """The open-loop experiment on the plant FMU: u[k] held on [t_k, t_k+1), q_meas logged at
    every t_k. Returns {"time", "u", "q", "q_true"}."""
    time_ = np.asarray(time_, dtype=float)
    u = np.asarray(u, dtype=float)
    values = {k: v for k, v in params.items() if k != "T_offset"}
    plant = Slave(plant_fmu, "experiment", {"J": J, "encoder_counts": encoder_counts, **values},
                  stop_time=float(time_[-1]))
    try:
        uin, out = plant.reals(["u", "T_load"]), plant.reals(["q_meas", "q"])
        q = np.empty((len(time_), 2))
        q[0] = out.read()
        off = float(params.get("T_offset", 0.0))
        for k in range(len(time_) - 1):
            uin.write((u[k], off))
            plant.fmi2DoStep(plant.component, time_[k], time_[k + 1] - time_[k], 1)
            q[k + 1] = out.read()
    finally:
        plant.free()
    return {"time": time_, "u": u, "q": q[:, 0], "q_true": q[:, 1]}


# ---- identify, then control (issue 12, part 5; issue 19: from a closed-loop log) ---------------

ITC_STEADY_SPANS = (0.2, 0.2)  # s: identify_then_control's steady-row selection (see there)
CASE2_TORQUE_SCALE = 0.25   # kept for callers of the open-loop design (the study no longer uses it)


def case2_plant() -> dict:
    """The friction parameters of the paper's case-2 plant (defaults, CASE2_FACTORS), its J and
    T_offset 0."""
    from .loop import case_parameters
    from .fmu import start_values
    defaults = start_values(PLANT_FMU)
    out = {k: float({**defaults, **case_parameters(2)}[k]) for k in FRICTION + ("J",)}
    out["T_offset"] = 0.0
    return out


def identify_then_control(stop: float = 40.0, step: float = DEFAULT_STEP, encoder_counts: int = 40_000,
                          torque_scale: float = CASE2_TORQUE_SCALE, J: float | None = None, progress=None,
                          budget: float = DEFAULT_BUDGET, design_kw: dict | None = None) -> dict:
    """Identifies the case-2 plant from a closed-loop log (the controller FMU in mode 0, SMC,
    tracking the closed-loop design of cosim.excitation on the case-2 plant FMU, q from the
    encoder; no guess of the friction needed), J identified unless given, then runs SOB on the
    case-2 plant with the identified parameters (and J) as the controller's nominal model,
    beside SOB on case 1 and on case 2 with the nominal (paper) model.

    `torque_scale` is kept for the callers of issue 12's signature and not used: the closed-loop
    design needs no guess of the friction.

    Returns {"true", "fit", "log", "runs": {"case1": Run, "case2_nominal": Run,
    "case2_identified": Run}, "ratio": RMS e identified / RMS e case 1}."""
    from . import excitation as X
    from . import scenarios as S
    from .identify_closed_loop import run_closed_loop
    true = case2_plant()
    # 8 speeds held 1 s (37 s): on this plant SOB came out better from it than from the 60 s
    # default (RMS e 1.98x against 2.85x case 1 without bandwidth_cap, 2.11x with it;
    # docs/identification.md).
    design = X.closed_loop_design(step, **(design_kw if design_kw is not None else {"segments": 8, "hold": 1.0}))
    plant = {k: true[k] for k in FRICTION + ("J",)}
    log = run_closed_loop(design, plant, mode=0, encoder_counts=encoder_counts)
    # The steady rows' selection of identify_fit.steady_sliding with 0.2 s before and after:
    # on this SMC log it takes the Stribeck exponent from -6 % to within 0.2 %
    # (docs/identification.md, "Accuracy", the FMU pair's exponent).
    fit = identify(log, J=J, progress=progress, budget=budget, steady_spans=ITC_STEADY_SPANS)
    nominal = {k: fit.params[k] for k in FRICTION + ("J",)}
    runs = {"case1": S.run_scenario(1, 1, stop=stop, step=step),
            "case2_nominal": S.run_scenario(1, 2, stop=stop, step=step),
            "case2_identified": S.run_scenario(1, 2, stop=stop, step=step, controller_values=nominal)}
    ratio = runs["case2_identified"].metrics["rms_e"] / runs["case1"].metrics["rms_e"]
    return {"true": true, "fit": fit, "log": log, "runs": runs, "ratio": ratio}


def _error_text(k, true, found) -> str:
    if true[k] == 0:
        return f"{found[k]:+.2e} (abs)"
    return f"{100 * (found[k] / true[k] - 1):+.3f}"


def identify_then_control_markdown(result: dict, stop: float) -> str:
    fit, true = result["fit"], result["true"]
    intro = (f"Identify, then control: the case-2 plant (friction doubled) identified from a closed-loop log "
             f"(SMC tracking the closed-loop design, q from a 40000-count encoder, {len(result['log']['time'])} "
             f"samples; J and T_offset identified; {fit.wall:.1f} s, {fit.simulations} window simulations"
             f"{'; warnings: ' + '; '.join(fit.problems) if fit.problems else ''}), then SOB "
             f"on the case-2 plant with the identified parameters as the controller's nominal model "
             f"(Gauss-Seidel, computation_delay 0, 0-{stop:g} s). ratio: RMS e over case 1's.")
    rows = [[k, f"{true[k]:.5g}", f"{fit.params[k]:.5g}", _error_text(k, true, fit.params),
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
