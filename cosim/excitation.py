"""A recommended open-loop torque excitation for identifying the LuGre ball-screw
(`python -m cosim identify --design OUT.csv`).

The profile is a plain torque signal u(t) (columns time,u at the sample period) to be applied
open loop to the shaft, with q logged. It is built around one number, `torque_scale`: a rough
guess of the break-away torque (T_s) -- within about +-30 % is enough; a single slow ramp from
rest, read at the instant the shaft starts to move, gives it. Every level is a multiple of it,
so the same design fits machines whose friction differs by any factor.

u is piecewise constant on `tread` (default 20 ms = 5 samples of 4 ms; ramps are staircases
of that tread). The identification simulates the plant on that coarser grid, which makes one
simulation of the whole experiment 5x cheaper than at the sample period; the log is still
written at the sample period.

The experiment is a sequence of episodes, each starting and ending at rest after a zero-torque
dwell (the bristles relax: with u = 0 the pre-sliding spring sigma0 and the damping
sigma1 + sigma2 bring z and qdot back to 0 within the dwell). Because of the dwells the
position drift of the friction-only plant never accumulates into the fit: the identification
gives each episode its own position offset. The parts, and why each is there:

1. **Pre-sliding** (torque steps of 0.25 and 0.5 x torque_scale of both signs, held 1.2 s,
   then a 2 Hz sine of 0.4 x torque_scale): below the Coulomb level the shaft does not slide,
   it deflects the bristles by about u/sigma0 and rings at sqrt(sigma0/J) with a damping set
   by sigma1. This is where sigma0 (stiffness: the displacement per torque) and sigma1 (the
   decay of the ringing) show. The displacements are small (a few encoder counts at 40000
   counts/rev), which is why these two are the least accurate parameters.
2. **Break-away ramps** (from rest, 0 -> 1.5 x torque_scale at 0.5 x torque_scale per second,
   and a second, faster one at 2 x torque_scale per second, each sign): the torque at which the
   shaft breaks away is T_s (slightly rate dependent through sigma0, sigma1: hence two rates),
   and the acceleration just after break-away crosses the falling branch of the Stribeck curve.
3. **Constant-torque plateaus** (after the slow ramp, a descending staircase 1.4, 1.2, 1.05,
   0.95, 0.88, 0.82, 0.76 x torque_scale, 2.5 s each): at a constant torque above the minimum of
   the steady-state friction the shaft settles to a constant velocity where
   u = T_c + (T_s - T_c)*exp(-(v/qdot_s)^i) + sigma2*v: these are the constant-velocity
   segments of the Stribeck curve. Open loop only its rising branch is stable (the falling one
   runs away or stops), so the plateaus give sigma2 and T_c with the tail of the Stribeck term;
   the velocities are read by fitting q over each window, never by differencing counts.
4. **Run-downs** (the fast ramp is followed by a plateau at 0.65 x torque_scale, below the
   minimum of the friction for most machines, and every episode ends with u = 0): the shaft
   decelerates through the falling branch slowly, J*qddot = u - friction(v), which is the
   information on qdot_s and the Stribeck exponent that open loop can give.

Each episode is run in both directions, so asymmetric data would show and the position stays
within a few tens of radians of the start (about 20 rad at the paper's friction: check the
travel of a real screw before running it). Total length about 78 s (19,500 samples at 4 ms).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from .fmu import DEFAULT_STEP, declared

# The paper's T_s (the plant's declared default): the default guess of the break-away torque.
DEFAULT_TORQUE_SCALE = declared("LuGreBallScrew").start_values()["T_s"]
DWELL = 2.0  # s at u = 0 between episodes

PRESLIDING_STEPS = (0.25, 0.5)
PRESLIDING_HOLD = 1.2
PRESLIDING_SINE = (0.4, 2.0, 2.0)  # amplitude x torque_scale, frequency [Hz], duration [s]
SLOW_RAMP = (1.3, 0.5)             # peak x torque_scale, rate x torque_scale per second
PLATEAUS = (1.15, 1.0, 0.9, 0.83, 0.77, 0.72)
PLATEAU_HOLD = 2.0
BRAKE = (0.5, 1.5)                 # level x torque_scale against the motion, duration [s]
FAST_RAMP = (1.2, 2.0, 1.0)        # peak, rate per second, hold at the peak [s]
RUNDOWN = (0.65, 3.0)              # level x torque_scale, duration [s]


def pieces(torque_scale: float = DEFAULT_TORQUE_SCALE) -> list[tuple[str, float, float, float]]:
    """The design as (part, duration [s], u at the start, u at the end), u linear in between."""
    T = float(torque_scale)
    out: list[tuple[str, float, float, float]] = [("dwell", 1.0, 0.0, 0.0)]

    def hold(part, duration, level):
        out.append((part, duration, level, level))

    def ramp(part, start, end, rate):
        out.append((part, abs(end - start) / rate, start, end))

    for sign in (1.0, -1.0):
        for a in PRESLIDING_STEPS:
            hold("pre-sliding step", PRESLIDING_HOLD, sign * a * T)
        hold("dwell", 1.5, 0.0)
    amplitude, freq, duration = PRESLIDING_SINE
    out.append(("pre-sliding sine", duration, amplitude * T, freq))  # special: a sine
    hold("dwell", DWELL, 0.0)
    for sign in (1.0, -1.0):
        peak, rate = SLOW_RAMP
        ramp("break-away ramp", 0.0, sign * peak * T, rate * T)
        for level in PLATEAUS:
            hold("plateau", PLATEAU_HOLD, sign * level * T)
        hold("brake", BRAKE[1], -sign * BRAKE[0] * T)
        hold("dwell", DWELL + 0.5, 0.0)
    for sign in (1.0, -1.0):
        peak, rate, at_peak = FAST_RAMP
        ramp("fast break-away ramp", 0.0, sign * peak * T, rate * T)
        hold("fast break-away ramp", at_peak, sign * peak * T)
        level, duration = RUNDOWN
        hold("run-down", duration, sign * level * T)
        hold("dwell", DWELL, 0.0)
    return out


def design(torque_scale: float = DEFAULT_TORQUE_SCALE, sample_period: float = DEFAULT_STEP,
           tread: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, u, part index) at the sample period; u is held over `tread` samples (a staircase
    on ramps and the sine), parts index `pieces(torque_scale)`."""
    if not torque_scale > 0:
        raise ValueError(f"torque_scale must be > 0, not {torque_scale}")
    if not sample_period > 0 or tread < 1:
        raise ValueError("sample_period must be > 0 and tread >= 1")
    parts = pieces(torque_scale)
    h_block = tread * sample_period
    blocks_u, blocks_part = [], []
    for index, (name, duration, a, b) in enumerate(parts):
        n = max(1, int(round(duration / h_block)))
        s = (np.arange(n) + 0.5) / n  # block midpoints, as a fraction of the piece
        if name == "pre-sliding sine":
            values = a * np.sin(2 * np.pi * b * s * duration)
        else:
            values = a + (b - a) * s
        blocks_u.append(values)
        blocks_part.append(np.full(n, index))
    u = np.repeat(np.concatenate(blocks_u), tread)
    part = np.repeat(np.concatenate(blocks_part), tread)
    t = np.arange(len(u)) * sample_period
    return t, u, part


def write_design_csv(path, torque_scale: float = DEFAULT_TORQUE_SCALE, sample_period: float = DEFAULT_STEP,
                     tread: int = 5) -> Path:
    """Writes the design as CSV with columns time,u."""
    t, u, _ = design(torque_scale, sample_period, tread)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write("time,u\n")
        f.write("\n".join(f"{a!r},{b!r}" for a, b in zip(t.tolist(), u.tolist())))
        f.write("\n")
    return path


# ---- the closed-loop design (issue 19): a position reference, no torque guess needed ----------

# Rotary defaults (rad/s, rad); a linear axis passes its own (m/s, m).
CL_SPEEDS = (0.002, 1.0)        # slowest and fastest constant-velocity segment
CL_SEGMENTS = 12                # speeds, log-spaced across the range
CL_HOLD = 1.5                   # s at each constant speed, each direction
CL_ACCELERATION = 2.0           # rad/s2: the ramps between speeds (reversals take 2 v / a)
CL_PRESLIDING = 5e-4            # rad: amplitude of the small motions (a few encoder counts)
# A linear axis (m/s, m/s2, m): Stribeck velocities of 0.5-5 mm/s, a 1 um encoder.
CL_LINEAR = dict(speeds=(1e-4, 0.05), acceleration=0.1, presliding=5e-6)


def closed_loop_pieces(speeds=CL_SPEEDS, segments: int = CL_SEGMENTS, hold: float = CL_HOLD,
                       acceleration: float = CL_ACCELERATION, presliding: float = CL_PRESLIDING) -> list:
    """The closed-loop design as (part, duration, start velocity, end velocity) velocity pieces
    (linear in between), or ("pre-sliding sine", duration, amplitude, frequency).

    1. Small pre-sliding motions: a position sine of `presliding` at 1 Hz, then 3 Hz (the
       controller needs only a fraction of the break-away torque: the bristles deflect, which is
       what sigma0 and sigma1 show).
    2. For each speed (log-spaced across `speeds`, which spans the Stribeck range of most
       machines: 0.002-1 rad/s against qdot_s of 0.01-0.1): a ramp to +v, `hold` seconds at +v
       (a constant-velocity segment: the steady-state friction at v), a reversal through zero
       to -v at `acceleration` (slow at the low speeds: the falling branch and break-away), hold at
       -v, back to 0, a short dwell. The reference moves whatever the friction, so the shaft
       does: no guess of the break-away torque is needed.
    3. Slow reversals: two periods of a 0.2 Hz velocity sine at the geometric mean speed."""
    lo, hi = speeds
    if not (0 < lo < hi) or segments < 2 or hold <= 0 or acceleration <= 0 or presliding < 0:
        raise ValueError("closed-loop design: need 0 < speed_lo < speed_hi, segments >= 2, hold, acceleration > 0")
    out = [("dwell", 0.5, 0.0, 0.0)]
    if presliding > 0:
        out += [("pre-sliding sine", 2.0, presliding, 1.0), ("dwell", 0.3, 0.0, 0.0),
                ("pre-sliding sine", 1.0, presliding, 3.0), ("dwell", 0.3, 0.0, 0.0)]
    for v in np.geomspace(lo, hi, segments):
        ramp = max(v / acceleration, 0.05)
        out += [("ramp", ramp, 0.0, v), ("constant velocity", hold, v, v),
                ("reversal", 2 * ramp, v, -v), ("constant velocity", hold, -v, -v),
                ("ramp", ramp, -v, 0.0), ("dwell", 0.3, 0.0, 0.0)]
    vm = float(np.sqrt(lo * hi))
    out += [("slow reversals", 10.0, vm, 0.2), ("dwell", 0.5, 0.0, 0.0)]
    return out


def closed_loop_design(sample_period: float = DEFAULT_STEP, **kw) -> dict:
    """{"time", "q_ref", "qdot_ref", "qddot_ref"} at the sample period (`closed_loop_pieces`)."""
    if not 0 < sample_period <= 0.1:
        raise ValueError(f"sample_period must be in (0, 0.1] s, not {sample_period}")
    h = sample_period
    vel, pos_extra, acc_extra = [], [], []
    for name, duration, a, b in closed_loop_pieces(**kw):
        n = max(1, int(round(duration / h)))
        s = np.arange(n) * h
        if name == "pre-sliding sine":
            w = 2 * np.pi * b
            vel.append(np.zeros(n))
            pos_extra.append(a * np.sin(w * s) * np.sin(np.pi * s / duration) ** 2)
        elif name == "slow reversals":
            w = 2 * np.pi * b
            vel.append(a * np.sin(w * s))
            pos_extra.append(np.zeros(n))
        else:
            vel.append(a + (b - a) * s / duration)
            pos_extra.append(np.zeros(n))
    v = np.concatenate(vel)
    extra = np.concatenate(pos_extra)
    q = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * h)]) + extra
    qdot = np.gradient(q, h)
    qddot = np.gradient(qdot, h)
    t = np.arange(len(q)) * h
    return {"time": t, "q_ref": q, "qdot_ref": qdot, "qddot_ref": qddot}


def write_closed_loop_csv(path, sample_period: float = DEFAULT_STEP, **kw) -> Path:
    d = closed_loop_design(sample_period, **kw)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write("time,q_ref,qdot_ref,qddot_ref\n")
        f.write("\n".join(f"{a!r},{b!r},{c!r},{e!r}" for a, b, c, e in
                          zip(*(d[k].tolist() for k in ("time", "q_ref", "qdot_ref", "qddot_ref")))))
        f.write("\n")
    return path
