"""The LuGre fit by multiple shooting: a simulation-error fit that stays well posed on an
integrating plant over a long log.

The log is cut into short windows (0.3 s, then 1 s in the joint refinement). Each window is
simulated by cosim.lugre_sim from its own initial state (q0, qdot0, z0), estimated from the
measured q (Savitzky-Golay position and velocity, z0 from the quasi-static torque balance)
and then fitted with the global parameters: a drift or a torque-noise excursion in one
window does not carry into the next, so the error surface stays smooth however long the log.
The window states are tied to their estimates by weak priors (qdot0 within ~3 counts per
smoothing span, z0 within T_c/sigma0), which keeps a window where the axis stands still
(z0 unobservable) from making the problem singular.

Solver: Levenberg-Marquardt written out here because of the structure: the Jacobian's
global-parameter columns are dense, each window's three state columns touch only that
window's rows. All of it comes from ONE vectorised simulation per iteration (rows = windows x
(1 + parameters + 2): the base run, each global parameter perturbed, every window's qdot0
perturbed, every window's z0 perturbed; q0 enters linearly). The normal equations (a few
hundred unknowns) are solved dense. A budget of CPU time bounds every stage: the fit always
returns, saying whether it converged.

Global parameters, transformed to be unconstrained where they must be positive:
log T_c, log(T_s/T_c - 1), log qdot_s, log stribeck_exponent (clipped to [0.5, 4]),
log sigma2, log sigma0, log sigma1, log J (unless fixed), T_offset / T_c(start).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import lugre_sim
from .identify_log import Log, derivatives, encoder_resolution, smooth_span

def clock() -> float:
    """The budget's clock: this process's CPU time (all its threads). A fit on a loaded
    machine then does the same work as on an idle one, only later; the wall time is what
    benches/identify_speed.py measures."""
    return time.process_time()


PARAMETERS = ("T_c", "T_s", "qdot_s", "stribeck_exponent", "sigma2", "sigma0", "sigma1", "J", "T_offset")
EXPONENT_BOUNDS = (0.5, 4.0)


class Windows:
    """Consecutive windows of `length` seconds (the tail shorter than one window is dropped)."""

    def __init__(self, log: Log, length: float, every: int = 1):
        h = log.h
        L = max(8, int(round(length / h)))
        n = len(log.time)
        if n < L + 1:
            L = n - 1
        starts = np.arange(0, n - L, L)[::every]
        self.L, self.h, self.starts = L, h, starts
        self.idx = starts[None, :] + np.arange(L + 1)[:, None]
        self.U = log.u[self.idx[:-1]]
        self.Q = log.q[self.idx]
        qs, vs, acc = derivatives(log)
        from scipy.signal import savgol_filter
        # u smoothed as q is: a closed loop's u jumps with every encoder count.
        us = savgol_filter(log.u, smooth_span(h), 2, mode="interp")
        self.q0, self.v0, self.a0, self.u0 = qs[starts], vs[starts], acc[starts], us[starts]
        self.weight = np.ones(len(starts))  # sqrt of each window's weight in the cost

    @property
    def count(self) -> int:
        return len(self.starts)


def z_estimate(p: dict, w: Windows, v0=None) -> np.ndarray:
    """z at each window start from the quasi-static torque balance sigma0*z ~ u + T_offset -
    J*qddot - sigma2*qdot (sigma1*zdot left out), within the bristles' reach +-T_s/sigma0."""
    v0 = w.v0 if v0 is None else v0
    z = (w.u0 + p["T_offset"] - p["J"] * w.a0 - p["sigma2"] * v0) / p["sigma0"]
    return np.clip(z, -p["T_s"] / p["sigma0"], p["T_s"] / p["sigma0"])


class Transform:
    """Global parameters <-> the unconstrained vector x."""

    def __init__(self, fixed_J: float | None, torque_scale: float):
        self.names = [n for n in PARAMETERS if not (n == "J" and fixed_J is not None)]
        self.fixed_J = fixed_J
        self.tscale = torque_scale

    def to_x(self, p: dict) -> np.ndarray:
        out = []
        for n in self.names:
            if n == "T_s":
                out.append(math.log(max(p["T_s"] / p["T_c"] - 1.0, 1e-9)))
            elif n == "T_offset":
                out.append(p["T_offset"] / self.tscale)
            else:
                out.append(math.log(p[n]))
        return np.array(out)

    def clip(self, x: np.ndarray) -> np.ndarray:
        x = x.copy()
        i = self.names.index("stribeck_exponent")
        x[..., i] = np.clip(x[..., i], math.log(EXPONENT_BOUNDS[0]), math.log(EXPONENT_BOUNDS[1]))
        return x

    def params(self, x: np.ndarray) -> dict:
        """Parameters from x; x may be (p,) or (p, rows): then every value is a (rows,) array."""
        v = dict(zip(self.names, x))
        p = {}
        for n in self.names:
            if n == "T_s":
                continue
            p[n] = v[n] * self.tscale if n == "T_offset" else np.exp(v[n])
        p["T_s"] = p["T_c"] * (1.0 + np.exp(v["T_s"]))
        if self.fixed_J is not None:
            p["J"] = self.fixed_J if np.ndim(x) == 1 else np.full(np.shape(x)[1:], self.fixed_J)
        if np.ndim(x) == 1:
            p = {k: float(val) for k, val in p.items()}
        return p

    def dp_dx(self, x: np.ndarray) -> np.ndarray:
        """d(parameters in self.names order)/dx."""
        p = self.params(x)
        k = len(self.names)
        G = np.zeros((k, k))
        for i, n in enumerate(self.names):
            if n == "T_s":
                G[i, self.names.index("T_c")] = p["T_s"]
                G[i, i] = p["T_s"] - p["T_c"]
            elif n == "T_offset":
                G[i, i] = self.tscale
            else:
                G[i, i] = p[n]
        return G


@dataclass
class StageResult:
    window: float
    x: np.ndarray
    nu: np.ndarray           # (windows, 3): q0, qdot0, z0
    cost: float
    iterations: int
    converged: bool
    reason: str
    A: np.ndarray | None = None
    rq: np.ndarray | None = None     # q residual (L + 1, windows), in units of q
    q_sim: np.ndarray | None = None
    scores: np.ndarray | None = None  # (unknowns, windows): each window's gradient J_w^T r_w


@dataclass
class FitState:
    transform: Transform
    scale: float                     # residual unit (q)
    res: float
    sigma_v: float
    steady: dict | None = None       # steady-state friction points: v, u, a, sigma (see steady_points)
    simulations: int = 0
    t0: float = field(default_factory=clock)
    log: list = field(default_factory=list)


def _simulate_rows(tr: Transform, X: np.ndarray, w: Windows, q0, v0, z0, reps: int) -> np.ndarray:
    """q of (L + 1, windows * reps): X (p, windows * reps) per row, u tiled `reps` times."""
    p = tr.params(X)
    U = np.tile(w.U, (1, reps))
    Q, _, _ = lugre_sim.simulate(p, U, w.h, q0, v0, z0)
    return Q


def _residual(st: FitState, w: Windows, x, nu, sigma_z):
    """q residual (L + 1, Nw) / scale and the priors' residuals (2, Nw)."""
    X = np.repeat(x[:, None], w.count, axis=1)
    Q = _simulate_rows(st.transform, X, w, nu[:, 0], nu[:, 1], nu[:, 2], 1)
    st.simulations += 1
    rq = (Q - w.Q) / st.scale * w.weight
    prior = np.vstack([(nu[:, 1] - w.v0) / st.sigma_v, (nu[:, 2] - nu_prior_z(st, w, x)) / sigma_z])
    return rq, prior, Q


def nu_prior_z(st: FitState, w: Windows, x) -> np.ndarray:
    return z_estimate(st.transform.params(x), w)


STEADY_SPAN = 0.2      # s: the averaging span of a steady-sliding point
STEADY_SETTLE = 0.0    # s: how long the velocity must already have been constant before it
STEADY_CLEAR = 0.0     # s: how long it must stay constant after it


def steady_sliding(log: Log, spans: tuple | None = None):
    """(mask, v, u, a): the samples of steady sliding and the velocity, u (smoothed as q is)
    and acceleration averaged over STEADY_SPAN around each sample.

    Steady: over the span the velocity varies by less than 5 % (a constant-velocity segment,
    not a stick-slip cycle or a reversal), and it does so, at the same velocity, over the span
    STEADY_SETTLE earlier and the span STEADY_CLEAR later as well. Both matter:
    - earlier: the LuGre steady state u = sign(v) G(v) + sigma2 v holds only once the bristles
      have relaxed, after the shaft has slid a few bristle lengths G/sigma0 at that speed (a
      time constant G/(sigma0 |v|): 0.04 s at 0.03 rad/s on the case-2 plant);
    - later: at the end of a segment the smoothed velocity and acceleration (40 and 80 ms
      spans) already see the coming reversal, and the friction lags it.
    Such points lie off the steady-state curve by up to 10x the points' scatter. Under a stiff
    controller (SMC: u scatters little, so these rows weigh much) they biased the Stribeck
    exponent by -4 to -6 % on every FMU-pair log; with the steady rows left out, the same logs
    gave it within 0.1 %, and with these conditions within 0.3 %.
    """
    from scipy.ndimage import uniform_filter1d
    from scipy.signal import savgol_filter
    from .identify_baseline import moving_speed
    _, v, a = derivatives(log)
    us = savgol_filter(log.u, smooth_span(log.h), 2, mode="interp")
    n = max(3, int(round(STEADY_SPAN / log.h)))
    vm = uniform_filter1d(v, n)
    vs2 = np.maximum(uniform_filter1d(v * v, n) - vm ** 2, 0.0)
    flat = (np.abs(v) > moving_speed(log, v)) & (np.sqrt(vs2) < 0.05 * np.abs(vm)) & (np.sign(vm) == np.sign(v))
    def agrees(lag):   # [k]: flat at k and at k + lag, at the same velocity (False past the end)
        out = np.zeros_like(flat)
        if 0 < lag < len(flat):
            out[:-lag] = flat[:-lag] & flat[lag:] & (np.abs(vm[:-lag] - vm[lag:]) < 0.05 * np.abs(vm[lag:]))
        return out if lag > 0 else flat.copy()
    settle, clear = (STEADY_SETTLE, STEADY_CLEAR) if spans is None else spans
    after, before = int(round(clear / log.h)), int(round(settle / log.h))
    ok = flat & agrees(after)
    if before > 0:
        prior = np.zeros_like(flat)
        prior[before:] = agrees(before)[:-before]
        ok &= prior
    flat = ok
    return flat, vm, uniform_filter1d(us, n), uniform_filter1d(a, n)


def steady_points(log: Log, min_points: int = 20, spans: tuple | None = None) -> dict | None:
    """Points of steady sliding (steady_sliding), one per STEADY_SPAN (about independent), as
    extra rows of the fit: on a constant-velocity segment a short window's q hardly tells the
    friction level (its free qdot0 absorbs it), while the average torque over the segment
    does. Their weight: the scatter of u over the points after the steady-state fit."""
    steady, vm, um, am = steady_sliding(log, spans)
    n = max(3, int(round(STEADY_SPAN / log.h)))
    idx = np.flatnonzero(steady)
    if idx.size == 0:
        return None
    # One point per run of n samples.
    keep = [idx[0]]
    for k in idx[1:]:
        if k - keep[-1] >= n:
            keep.append(k)
    keep = np.array(keep)
    if keep.size < min_points:
        return None
    # The points of one constant-velocity segment (consecutive, n apart) share its errors --
    # the encoder's quantisation of its velocity, the controller's slow swing -- and count as
    # one cluster in the intervals (covariance).
    segment = np.concatenate([[0], np.cumsum(np.diff(keep) > n)])
    return {"v": vm[keep], "u": um[keep], "a": am[keep], "sigma": None, "segment": segment}


def _steady_residual(st: FitState, x) -> np.ndarray | None:
    """(steady-state friction + J a - u - T_offset) / sigma at the steady points."""
    if st.steady is None:
        return None
    p = st.transform.params(x)
    sp = st.steady
    r = lugre_sim.steady_friction(p, sp["v"]) + p["J"] * sp["a"] - sp["u"] - p["T_offset"]
    return r / sp["sigma"]



def _steady_terms(st: FitState, x):
    """Residual and Jacobian (forward differences, cheap: no simulation) of the steady rows."""
    r = _steady_residual(st, x)
    if r is None:
        return None, None
    J = np.empty((r.size, len(x)))
    for j in range(len(x)):
        xp = x.copy()
        xp[j] += 1e-6
        J[:, j] = (_steady_residual(st, xp) - r) / 1e-6
    return r, J


def _steady_cost(st: FitState, x) -> float:
    r = _steady_residual(st, x)
    return 0.0 if r is None else 0.5 * float(np.sum(r ** 2))


def _system(st, w, x, rq, prior, Jt, Jv, Jz, sigma_z):
    """The normal equations with the steady rows added."""
    A, g, S = _normal_equations(st, w, rq, prior, Jt, Jv, Jz, sigma_z)
    r, J = _steady_terms(st, x)
    if r is not None:
        p = len(x)
        A[:p, :p] += J.T @ J
        g[:p] += J.T @ r
        seg = st.steady["segment"]
        Sss = np.zeros((A.shape[0], int(seg.max()) + 1))
        Sss[:p] = np.stack([np.bincount(seg, J[:, j] * r) for j in range(p)])
        S = np.hstack([S, Sss])
    return A, g, S


def _cost(rq, prior) -> float:
    return 0.5 * float(np.sum(rq ** 2) + np.sum(prior ** 2))


def _jacobian(st: FitState, w: Windows, x, nu, sigma_z):
    """Residuals and their Jacobian blocks from one stacked simulation."""
    tr, Nw, p = st.transform, w.count, len(x)
    reps = 1 + p + 2
    X = np.repeat(x[:, None], Nw * reps, axis=1)
    steps = np.full(p, 1e-6)
    for j in range(p):
        X[j, (1 + j) * Nw:(2 + j) * Nw] += steps[j]
    dv = 1e-6 * max(float(np.percentile(np.abs(w.v0), 90)), st.sigma_v, 1e-12)
    zref = tr.params(x)["T_c"] / tr.params(x)["sigma0"]
    dz = 1e-6 * zref
    q0 = np.tile(nu[:, 0], reps)
    v0 = np.tile(nu[:, 1], reps)
    z0 = np.tile(nu[:, 2], reps)
    v0[(1 + p) * Nw:(2 + p) * Nw] += dv
    z0[(2 + p) * Nw:(3 + p) * Nw] += dz
    Q = _simulate_rows(tr, X, w, q0, v0, z0, reps)
    st.simulations += reps
    base = Q[:, :Nw]
    ww = w.weight
    rq = (base - w.Q) / st.scale * ww
    Jt = np.stack([(Q[:, (1 + j) * Nw:(2 + j) * Nw] - base) / (steps[j] * st.scale) * ww for j in range(p)], axis=2)
    Jv = (Q[:, (1 + p) * Nw:(2 + p) * Nw] - base) / (dv * st.scale) * ww
    Jz = (Q[:, (2 + p) * Nw:(3 + p) * Nw] - base) / (dz * st.scale) * ww
    zp = nu_prior_z(st, w, x)
    prior = np.vstack([(nu[:, 1] - w.v0) / st.sigma_v, (nu[:, 2] - zp) / sigma_z])
    # d(prior_z)/dx: the z estimate moves with the parameters; small, left out (Gauss-Newton
    # on a prior of fixed centre within an iteration).
    return rq, prior, Jt, Jv, Jz, base


def _normal_equations(st, w, rq, prior, Jt, Jv, Jz, sigma_z):
    """A = J^T J and g = J^T r over [x (p), nu (Nw x 3: q0, qdot0, z0)]."""
    L1, Nw, p = Jt.shape
    Jq = np.broadcast_to(w.weight / st.scale, (L1, Nw))
    Jn = np.stack([Jq, Jv, Jz], axis=2)                   # (L1, Nw, 3)
    Att = np.einsum("lwi,lwj->ij", Jt, Jt)
    Atn = np.einsum("lwi,lwj->wij", Jt, Jn)               # (Nw, p, 3)
    Ann = np.einsum("lwi,lwj->wij", Jn, Jn)               # (Nw, 3, 3)
    Ann[:, 1, 1] += 1.0 / st.sigma_v ** 2
    Ann[:, 2, 2] += 1.0 / sigma_z ** 2
    gt = np.einsum("lwi,lw->i", Jt, rq)
    gn = np.einsum("lwi,lw->wi", Jn, rq)
    gn[:, 1] += prior[0] / st.sigma_v
    gn[:, 2] += prior[1] / sigma_z
    N = p + 3 * Nw
    A = np.zeros((N, N))
    A[:p, :p] = Att
    for k in range(Nw):
        s = slice(p + 3 * k, p + 3 * k + 3)
        A[:p, s] = Atn[k]
        A[s, :p] = Atn[k].T
        A[s, s] = Ann[k]
    g = np.concatenate([gt, gn.reshape(-1)])
    S = np.zeros((N, Nw))
    S[:p] = np.einsum("lwi,lw->iw", Jt, rq)
    for k in range(Nw):
        S[p + 3 * k:p + 3 * k + 3, k] = gn[k]
    return A, g, S


def _arrow_blocks(A: np.ndarray, p: int, extra=None):
    """The blocks of the normal matrix: globals (p x p), globals-window (p, Nw, 3) and the
    windows' own 3 x 3 blocks (Nw, 3, 3) -- the windows do not couple to each other."""
    Nw = (A.shape[0] - p) // 3
    idx = p + 3 * np.arange(Nw)[:, None] + np.arange(3)[None, :]
    D = A[idx[:, :, None], idx[:, None, :]].copy()
    B = A[:p, p:].reshape(p, Nw, 3)
    Att = A[:p, :p].copy()
    if extra is not None:
        Att[np.diag_indices(p)] += extra[:p]
        D[:, np.arange(3), np.arange(3)] += extra[p:].reshape(Nw, 3)
    return Att, B, D


def arrow_solve(A: np.ndarray, g: np.ndarray, p: int, damping: np.ndarray) -> np.ndarray:
    """(A + diag(damping))^-1 g by the Schur complement on the globals: each window's 3 x 3
    block is eliminated on its own, so the cost grows linearly with the number of windows
    (short windows -- an unstable Stribeck branch, see identify.window_lengths -- make many)."""
    Att, B, D = _arrow_blocks(A, p, damping)
    Nw = D.shape[0]
    Di = np.linalg.inv(D)                                   # (Nw, 3, 3)
    gn = g[p:].reshape(Nw, 3)
    BDi = np.einsum("pwi,wij->pwj", B, Di)
    S = Att - np.einsum("pwj,qwj->pq", BDi, B)
    rt = g[:p] - np.einsum("pwj,wj->p", BDi, gn)
    xt = np.linalg.solve(S, rt)
    xn = np.einsum("wij,wj->wi", Di, gn - np.einsum("pwi,p->wi", B, xt))
    return np.concatenate([xt, xn.reshape(-1)])


def arrow_inverse_rows(A: np.ndarray, p: int) -> np.ndarray:
    """The first p rows of A^-1 (the globals' rows), by the same elimination."""
    Att, B, D = _arrow_blocks(A, p)
    Nw = D.shape[0]
    try:
        Di = np.linalg.inv(D)
    except np.linalg.LinAlgError:
        Di = np.linalg.pinv(D)
    BDi = np.einsum("pwi,wij->pwj", B, Di)
    S = Att - np.einsum("pwj,qwj->pq", BDi, B)
    try:
        Si = np.linalg.inv(S)
    except np.linalg.LinAlgError:
        Si = np.linalg.pinv(S)
    return np.hstack([Si, -(Si @ BDi.reshape(p, 3 * Nw))])


def run_stage(st: FitState, log: Log, x: np.ndarray, window: float, deadline: float,
              max_iterations: int = 40, nu: np.ndarray | None = None, say=None,
              free_globals: bool = True, every: int = 1, robust: bool = False) -> StageResult:
    """Levenberg-Marquardt on the global parameters and every window's state."""
    tr = st.transform
    w = Windows(log, window, every)
    p0 = tr.params(x)
    sigma_z = p0["T_s"] / p0["sigma0"]
    if nu is None:
        nu = np.column_stack([w.q0, w.v0, z_estimate(p0, w)])
    lam = 1e-3
    nu = best_window_states(st, w, x, nu)
    rq, prior, Jt, Jv, Jz, base = _jacobian(st, w, x, nu, sigma_z)
    if robust:
        # Windows whose residual is far above the typical one (a stick-slip window that a
        # torque noise sent elsewhere) weigh less: Huber-like weights per window, fixed for the
        # stage, so that Levenberg-Marquardt minimises one cost.
        rms = np.sqrt(np.mean(rq ** 2, axis=0))
        c = 2.0 * float(np.median(rms))
        w.weight = np.sqrt(np.minimum(1.0, c / np.maximum(rms, 1e-300)))
        rq, prior, Jt, Jv, Jz, base = _jacobian(st, w, x, nu, sigma_z)
    cost = _cost(rq, prior) + _steady_cost(st, x)
    converged, reason, it = False, "iteration limit", 0
    A = S = None
    p = len(x)
    while it < max_iterations:
        it += 1
        A, g, _ = _system(st, w, x, rq, prior, Jt, Jv, Jz, sigma_z)
        if not free_globals:  # the window states only (the globals held)
            A[:p, :] = 0.0
            A[:, :p] = 0.0
            A[:p, :p] = np.eye(p)
            g[:p] = 0.0
        d = np.diag(A).copy()
        d = np.maximum(d, 1e-12 * max(float(d.max()), 1e-300))
        accepted = False
        while lam < 1e12:
            if clock() > deadline:
                break
            try:
                step = -arrow_solve(A, g, p, lam * d)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            x_new = tr.clip(x + step[:p])
            nu_new = nu + step[p:].reshape(-1, 3)
            pn = tr.params(x_new)
            zmax = pn["T_s"] / pn["sigma0"]  # the bristles' reach: |z| <= g/sigma0 <= T_s/sigma0
            nu_new[:, 2] = np.clip(nu_new[:, 2], -zmax, zmax)
            rq_n, prior_n, _ = _residual(st, w, x_new, nu_new, sigma_z)
            cost_n = _cost(rq_n, prior_n) + _steady_cost(st, x_new) if np.all(np.isfinite(rq_n)) else np.inf
            if cost_n < cost:
                accepted = True
                break
            lam *= 4.0
        if not accepted:
            if clock() > deadline:
                reason = "computation budget spent"
            else:
                # No decrease at any damping: a minimum (to the resolution of the simulation).
                converged, reason = True, "no further decrease"
            break
        decrease = (cost - cost_n) / max(cost, 1e-300)
        small_step = free_globals and float(np.max(np.abs(step[:p]))) < 1e-4
        x, nu, cost = x_new, nu_new, cost_n
        lam = max(lam / 3.0, 1e-9)
        if say is not None:
            say(f"  window {window:g} s, iteration {it}: cost {cost:.6g}, damping {lam:.1e}, "
                f"{clock() - st.t0:.1f} s CPU")
        if clock() > deadline:
            reason = "computation budget spent"
            rq, prior, Jt, Jv, Jz, base = _jacobian(st, w, x, nu, sigma_z)
            A, _, S = _system(st, w, x, rq, prior, Jt, Jv, Jz, sigma_z)
            break
        rq, prior, Jt, Jv, Jz, base = _jacobian(st, w, x, nu, sigma_z)
        if decrease < 1e-5 or small_step:
            converged, reason = True, "converged"
            A, _, S = _system(st, w, x, rq, prior, Jt, Jv, Jz, sigma_z)
            break
    if S is None:
        A, _, S = _system(st, w, x, rq, prior, Jt, Jv, Jz, sigma_z)
    return StageResult(window, x, nu, cost, it, converged, reason, A, rq / w.weight * st.scale, base, S)


def best_window_states(st: FitState, w: Windows, x, nu) -> np.ndarray:
    """Each window's z0 chosen from (its estimate, 0, +-T_s/(2 sigma0), +-T_s/sigma0) by the
    q error over the window: where the axis sticks and slips the simulation depends strongly
    on z0 and the quasi-static estimate can be far off."""
    tr, Nw = st.transform, w.count
    p = tr.params(x)
    zmax = p["T_s"] / p["sigma0"]
    options = [nu[:, 2], np.zeros(Nw)] + [np.full(Nw, f * zmax) for f in (-1.0, -0.5, 0.5, 1.0)]
    K = len(options)
    X = np.repeat(x[:, None], Nw * K, axis=1)
    Q = _simulate_rows(tr, X, w, np.tile(nu[:, 0], K), np.tile(nu[:, 1], K), np.concatenate(options), K)
    st.simulations += K
    err = Q - np.tile(w.Q, (1, K))
    err = err - err.mean(axis=0, keepdims=True)
    cost = np.where(np.isfinite(err), err, 1e6) ** 2
    cost = cost.sum(axis=0).reshape(K, Nw)
    best = np.argmin(cost, axis=0)
    out = nu.copy()
    out[:, 2] = np.stack(options)[best, np.arange(Nw)]
    return out


def steady_state_fit(log: Log, start: dict, spans: tuple | None = None) -> dict | None:
    """T_c, T_s, qdot_s, stribeck_exponent, sigma2 and T_offset from the steady-state friction
    curve: u + T_offset - J*qddot = sign(v)*G(v) + sigma2*v on the sliding samples (smoothed u,
    q; J from the baseline), soft-L1 robust least squares (the samples where the bristles lag,
    after reversals, are outliers of this static model), multi-start over qdot_s and the
    exponent. On a closed-loop log the constant-velocity segments make this the Stribeck curve
    itself; it is a start for the simulation fit, None when too few samples slide."""
    from scipy.optimize import least_squares
    from scipy.signal import savgol_filter
    from .identify_baseline import moving_speed
    _, v, a = derivatives(log)
    us = savgol_filter(log.u, smooth_span(log.h), 2, mode="interp")
    sliding = np.abs(v) > moving_speed(log, v)
    steady, vm, um, am = steady_sliding(log, spans)
    if steady.sum() >= 50:
        v, F = vm[steady], um[steady] - start["J"] * am[steady]
    elif sliding.sum() >= 50:
        v, F = v[sliding], us[sliding] - start["J"] * a[sliding]
    else:
        return None
    Tc0 = start["T_c"]

    def model(x):
        Tc, Ts, vs, ex, s2 = np.exp(x[0]), np.exp(x[0]) * (1 + np.exp(x[1])), np.exp(x[2]), np.exp(x[3]), np.exp(x[4])
        G = Tc + (Ts - Tc) * np.exp(-(np.abs(v) / vs) ** ex)
        return np.sign(v) * G + s2 * v - x[5] * Tc0

    best = None
    vmax = float(np.percentile(np.abs(v), 95))
    for vs in np.geomspace(np.percentile(np.abs(v), 5), np.percentile(np.abs(v), 70), 4):
        for ex in (1.0, 2.0):
            x0 = [math.log(Tc0), math.log(0.3), math.log(vs), math.log(ex),
                  math.log(max(start["sigma2"], 1e-3 * Tc0 / max(vmax, 1e-12))), start["T_offset"] / Tc0]
            r = least_squares(lambda x: (model(x) - F) / Tc0, x0, loss="soft_l1", f_scale=0.02,
                              bounds=([-np.inf, -12, -np.inf, math.log(EXPONENT_BOUNDS[0]), -np.inf, -np.inf],
                                      [np.inf, 5, np.inf, math.log(EXPONENT_BOUNDS[1]), np.inf, np.inf]))
            if best is None or r.cost < best.cost:
                best = r
    x = best.x
    Tc = float(np.exp(x[0]))
    return {"T_c": Tc, "T_s": Tc * (1 + float(np.exp(x[1]))), "qdot_s": float(np.exp(x[2])),
            "stribeck_exponent": float(np.exp(x[3])), "sigma2": float(np.exp(x[4])),
            "T_offset": float(x[5] * Tc0), "J": start["J"]}


def grid_start(st: FitState, log: Log, start: dict, window: float, say=None, keep: int = 3,
               spans: tuple | None = None) -> list:
    """The best of a grid over (qdot_s, T_s/T_c, pre-sliding distance T_c/sigma0) around the
    baseline, and over the pre-sliding distance around the steady-state fit, every candidate
    simulated in one stacked run with the window states from the estimates."""
    tr = st.transform
    w = Windows(log, window, 2)
    _, v, _ = derivatives(log)
    moving = np.abs(v) > 0
    speeds = np.abs(v[moving]) if moving.any() else np.array([1e-3])
    vs_grid = np.geomspace(max(np.percentile(speeds, 10), 1e-9), max(np.percentile(speeds, 90), 2e-9), 5)
    ratio_grid = (1.15, 1.5, 2.2)
    res = st.res if st.res > 0 else 1e-4 * max(float(np.std(log.q)), 1e-12)
    dist_grid = res * np.geomspace(1.0, 100.0, 5)
    cands = []
    for vs in vs_grid:
        for ratio in ratio_grid:
            for dist in dist_grid:
                s0 = start["T_c"] / dist
                cands.append({**start, "qdot_s": vs, "T_s": ratio * start["T_c"], "sigma0": s0,
                              "sigma1": math.sqrt(s0 * start["J"]), "stribeck_exponent": 2.0})
    static = steady_state_fit(log, start, spans)
    if static is not None:
        if say is not None:
            say(" steady-state friction curve: " + ", ".join(f"{k} {v:.4g}" for k, v in static.items()))
        for dist in res * np.geomspace(1.0, 100.0, 9):
            s0 = static["T_c"] / dist
            for zeta in (0.5, 1.5):
                cands.append({**static, "sigma0": s0, "sigma1": zeta * math.sqrt(s0 * static["J"])})
    K, Nw = len(cands), w.count
    # Every candidate with each window's z0 from 5 options (see best_window_states); the
    # candidate's cost takes each window's best option.
    zf = (None, 0.0, -0.5, 0.5, 1.0, -1.0)
    X, Z0 = [], []
    for f in zf:
        for c in cands:
            X.append(np.repeat(tr.to_x(c)[:, None], Nw, axis=1))
            Z0.append(z_estimate(c, w) if f is None else np.full(Nw, f * c["T_s"] / c["sigma0"]))
    R = len(zf) * K
    Q = _simulate_rows(tr, np.concatenate(X, axis=1), w, np.tile(w.q0, R), np.tile(w.v0, R), np.concatenate(Z0), R)
    st.simulations += R
    err = (Q - np.tile(w.Q, (1, R))) / st.scale
    # Each window's q0 is free in the fit: judge the candidates after removing each window's mean.
    err = err - err.mean(axis=0, keepdims=True)
    cost = np.sum(np.where(np.isfinite(err), err, 1e6) ** 2, axis=0).reshape(len(zf), K, Nw)
    cost = cost.min(axis=0).sum(axis=1)
    order = np.argsort(cost)
    picked = []
    for i in order:  # the best candidates, no two with the same sigma0 and qdot_s
        c = cands[int(i)]
        if all(not (c["sigma0"] == cands[j]["sigma0"] and c["qdot_s"] == cands[j]["qdot_s"]) for j in picked):
            picked.append(int(i))
        if len(picked) == keep:
            break
    if say is not None:
        say(f" start grid ({K} candidates x 6 bristle states per window), the best: " + "; ".join(
            f"qdot_s {cands[i]['qdot_s']:.3g}, T_s/T_c {cands[i]['T_s'] / cands[i]['T_c']:.3g}, "
            f"sigma0 {cands[i]['sigma0']:.4g}" for i in picked))
    return [tr.to_x(cands[i]) for i in picked]


CLUSTER_SPAN = 2.0   # s of log per cluster of the sandwich estimate (covariance)


def covariance(st: FitState, r: StageResult) -> tuple[np.ndarray, float, float]:
    """Covariance of the global parameters (names order), the residual variance and the lag-1
    correlation of the residual.

    Two estimates, the larger variance of each parameter kept: (1) the classical one, the
    residual's own variance (so the model error is in it, not only the quantisation and the
    noise) times the inverse normal matrix, inflated by (1 + rho)/(1 - rho) for the residual's
    lag-1 correlation; (2) the window-clustered sandwich A^-1 (sum_w s_w s_w^T) A^-1 from each
    window's gradient s_w, summed over clusters of consecutive windows (CLUSTER_SPAN), which
    holds whatever correlation a torque noise or a model error puts into the residual within
    a cluster (clusters taken as independent)."""
    p = len(r.x)
    rq = r.rq / st.scale
    Nw = rq.shape[1]
    m = rq.size
    dof = max(1, m - p - 3 * Nw)
    s2 = float(np.sum(rq ** 2)) / dof
    a, b = rq[:-1].ravel(), rq[1:].ravel()
    rho = float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.995)
    s2 *= (1 + rho) / (1 - rho)
    inv = arrow_inverse_rows(r.A, p)   # the globals' rows of A^-1
    cov_classic = s2 * inv[:, :p]
    # Clusters of CLUSTER_SPAN seconds of consecutive windows (and the steady segments): in
    # closed loop a torque noise moves u and q for longer than one window (the controller
    # answers it), so neighbouring windows' errors are not independent.
    per = max(1, int(math.ceil(CLUSTER_SPAN / r.window - 1e-9)))
    Sw, Ss = r.scores[:, :Nw], r.scores[:, Nw:]
    Sw = np.add.reduceat(Sw, np.arange(0, Nw, per), axis=1)
    scores = np.hstack([Sw, Ss])
    nc = scores.shape[1]
    M = inv @ scores
    cov_sandwich = (M @ M.T) * nc / max(nc - p, 1)
    d = np.sqrt(np.maximum(np.diag(cov_classic), np.diag(cov_sandwich)))
    dc = np.sqrt(np.maximum(np.diag(cov_classic), 1e-300))
    # The classical correlation structure, scaled to the larger variances.
    cov_x = cov_classic / np.outer(dc, dc) * np.outer(d, d)
    G = st.transform.dp_dx(r.x)
    return G @ cov_x @ G.T, s2 * st.scale ** 2, rho
