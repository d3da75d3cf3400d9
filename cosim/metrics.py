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
    largest change per controller sample (the chattering indicator of PAPER_NOTES:
    below about 0.05 N.m at the defaults, near 2*u_max when the loop chatters).
    0 for a trace of fewer than two samples.
    """
    u = np.asarray(u, dtype=float)
    if u.size < 2:
        return 0.0
    return float(np.max(np.abs(np.diff(u))))


def run_metrics(traces: dict, period: float = REFERENCE_PERIOD) -> dict:
    """The study's per-run figures from the traces of `cosim.closed_loop`.

    Needs "time", "ctrl.e", "ctrl.u", "plant.z" and "ctrl.z_hat". Returns
    rms_e, peak_e (whole run), rms_e_last, peak_e_last (last `period` seconds),
    rms_z_err (RMS of z - z_hat), rms_u, peak_u, peak_du.
    """
    t = np.asarray(traces["time"], dtype=float)
    e = np.asarray(traces["ctrl.e"], dtype=float)
    u = np.asarray(traces["ctrl.u"], dtype=float)
    late = last_period(t, period)
    return {
        "rms_e": rms(e),
        "peak_e": peak(e),
        "rms_e_last": rms(e[late]),
        "peak_e_last": peak(e[late]),
        "rms_z_err": rms(np.asarray(traces["plant.z"]) - np.asarray(traces["ctrl.z_hat"])),
        "rms_u": rms(u),
        "peak_u": peak(u),
        "peak_du": peak_du(u),
    }
