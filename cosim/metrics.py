"""Summary metrics of one closed-loop run, pure numpy.

Every function takes plain arrays (a trace sampled at the communication points) and
returns a Python float or a boolean mask, so they work the same on FMU traces and on
synthetic signals in tests.
"""

from __future__ import annotations

import numpy as np

# One period of the paper's reference 0.2*(1 - exp(-2*pi*0.3*t))*sin(2*pi*0.05*t), in s.
REFERENCE_PERIOD = 20.0


def rms(x) -> float:
    """Root mean square sqrt(mean(x^2)) over all samples; nan for an empty trace.

    For a sampled sine of amplitude A over whole periods this is A/sqrt(2).
    """
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return float("nan")
    return float(np.sqrt(np.mean(np.square(x))))


def peak(x) -> float:
    """Peak magnitude max |x| over all samples; nan for an empty trace."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return float("nan")
    return float(np.max(np.abs(x)))


def last_period(time, period: float = REFERENCE_PERIOD):
    """Boolean mask of the samples with t >= t_end - period, t_end the last time.

    With a 40 s run and the 20 s reference period this keeps 20 s .. 40 s (both ends
    included, 5001 samples at 4 ms). A run shorter than one period keeps every sample.
    The comparison allows a rounding slack of 1e-9 s*max(1, |t_end|), so a sample
    computed as k*h that lands a few ulps below t_end - period is still included.
    """
    t = np.asarray(time, dtype=float)
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    t_end = t[-1]
    return t >= t_end - period - 1e-9 * max(1.0, abs(t_end))


def peak_du(u) -> float:
    """Largest change of u between two consecutive samples, max_k |u[k+1] - u[k]|.

    With the communication step equal to the controller's sample period this is the
    largest change per controller sample (the chattering indicator of docs/paper-notes.md:
    below about 0.05 N.m at the defaults, near 2*u_max when the loop chatters).
    0 for a trace of fewer than two samples.
    """
    u = np.asarray(u, dtype=float)
    if u.size < 2:
        return 0.0
    return float(np.max(np.abs(np.diff(u))))


def peak_du_after(time, u, t_from: float = 1.0, t_to: float = np.inf) -> float:
    """Largest change of u per sample over the steps that end in (t_from, t_to]:
    max |u[k+1] - u[k]| over t_from < t[k+1] <= t_to.

    From t_from = 1 s on it leaves out the start-up transient, so that it measures
    chattering only (below about 0.05 N.m when the loop is healthy, 2*u_max = 6 N.m when it
    chatters). 0 when no step ends in the interval.
    """
    t = np.asarray(time, dtype=float)[1:]
    du = np.abs(np.diff(np.asarray(u, dtype=float)))[(t > t_from) & (t <= t_to)]
    return float(np.max(du)) if du.size else 0.0


def window(time, t_from: float, t_to: float):
    """Boolean mask of the samples with t_from <= t <= t_to (rounding slack 1e-9 s*max(1, |t|),
    as in last_period, so that a sample computed as k*h lands in the window it names)."""
    t = np.asarray(time, dtype=float)
    slack = 1e-9 * max(1.0, abs(t_from), abs(t_to))
    return (t >= t_from - slack) & (t <= t_to + slack)


def moving_rms(x, samples: int):
    """Centred moving RMS over `samples` samples (the window shrinks at both ends, so every
    value is the RMS of real samples)."""
    sq = np.square(np.asarray(x, dtype=float))
    kernel = np.ones(samples)
    return np.sqrt(np.convolve(sq, kernel, "same") / np.convolve(np.ones_like(sq), kernel, "same"))


def recovery_time(time, e, e_settled, t_step: float, window_s: float = 1.0, factor: float = 2.0) -> float:
    """Seconds after `t_step` from which the tracking error stays as small as a settled loop's.

    `e_settled` is the error of a reference run on the same time grid that had the
    post-step plant from the start (the same reference, so its error has the same
    velocity-reversal spikes). The loop counts as recovered at the first sample t >= t_step
    from which the centred `window_s` moving RMS of e stays <= `factor` times that of
    `e_settled` up to the end (the last half window left out, where the window is cut).
    Comparing envelopes rather than |e| with a constant keeps the reversal spikes, which
    any loop has, from counting as not recovered. nan if it never recovers.
    """
    t = np.asarray(time, dtype=float)
    samples = max(1, int(round(window_s / np.median(np.diff(t)))))
    ratio = moving_rms(e, samples) / moving_rms(e_settled, samples)
    judged = np.flatnonzero(window(t, t_step, t[-1] - window_s / 2))
    too_large = judged[~(ratio[judged] <= factor)]
    if too_large.size == 0:
        return float(t[judged[0]] - t_step)
    if too_large[-1] == judged[-1]:
        return float("nan")
    return float(t[too_large[-1] + 1] - t_step)


def tracking_error(traces: dict):
    """The true tracking error q_d - q of the plant at each row, when both traces are there.

    Each row holds the outputs at one instant, so ctrl.q_d - plant.q is the error at that
    instant whatever the master. The controller's own output ctrl.e is that only with
    direct feedthrough in a Gauss-Seidel loop (bit for bit): with computation_delay = 1 it
    is the error at the predicted state, and in a Jacobi loop with delay 0 it is read
    before the controller saw the plant's output of that instant.
    """
    if "ctrl.q_d" in traces and "plant.q" in traces:
        return np.asarray(traces["ctrl.q_d"], dtype=float) - np.asarray(traces["plant.q"], dtype=float)
    return np.asarray(traces["ctrl.e"], dtype=float)


def run_metrics(traces: dict, period: float = REFERENCE_PERIOD) -> dict:
    """The study's per-run figures from the traces of `cosim.closed_loop`.

    Needs "time", "ctrl.u", "plant.z", "ctrl.z_hat" and either "ctrl.q_d" and "plant.q"
    or "ctrl.e" (see tracking_error). Returns rms_e, peak_e (whole run), rms_e_last,
    peak_e_last (last `period` seconds), rms_z_err (RMS of z - z_hat), rms_z_err_rel
    (that over RMS z), rms_u, peak_u, peak_du (whole run), peak_du_after_1s.
    """
    t = np.asarray(traces["time"], dtype=float)
    e = tracking_error(traces)
    u = np.asarray(traces["ctrl.u"], dtype=float)
    z = np.asarray(traces["plant.z"], dtype=float)
    z_err = z - np.asarray(traces["ctrl.z_hat"], dtype=float)
    late = last_period(t, period)
    return {
        "rms_e": rms(e),
        "peak_e": peak(e),
        "rms_e_last": rms(e[late]),
        "peak_e_last": peak(e[late]),
        "rms_z_err": rms(z_err),
        "rms_z_err_rel": rms(z_err) / rms(z) if rms(z) > 0 else float("nan"),
        "rms_u": rms(u),
        "peak_u": peak(u),
        "peak_du": peak_du(u),
        "peak_du_after_1s": peak_du_after(t, u, 1.0),
    }
