"""The friction-step scenario: the loop starts on the nominal plant (case 1) and at
STEP_TIME the plant's T_c, T_s, sigma0, sigma1, sigma2 are doubled by tuning the live
plant FMU, so after the step it is the plant of case 2. The controller keeps its nominal
model and whatever it has learned by then; the question is how fast each mode gets back
to the error a loop shows that had the doubled friction from the start (case 2).

Run with computation_delay = 1, where Gauss-Seidel and Jacobi masters give the same loop.
"""

from __future__ import annotations

import numpy as np

from .loop import CASE2_FACTORS, PLANT_FMU
from .metrics import peak_du_after, recovery_time, rms, window
from .fmu import start_values

STEP_TIME = 20.0
MASTER = "gauss-seidel"
COMPUTATION_DELAY = 1
# Seconds of the windows judged after the step, and before it.
JUST_AFTER = 1.0
SETTLING = 5.0
# Recovery: the 1 s moving RMS of e within 2x that of the settled case-2 run from then on.
RECOVERY_WINDOW = 1.0
RECOVERY_FACTOR = 2.0


def shortest_stop() -> float:
    """The friction step needs SETTLING seconds before the step and 2*SETTLING after it."""
    return STEP_TIME + 2 * SETTLING


def changes(plant_fmu=PLANT_FMU) -> dict:
    """{STEP_TIME: {"plant.T_c": CASE2_FACTORS["T_c"]*T_c, ...}}, from the plant's declared start values, for
    closed_loop(changes=...)."""
    defaults = start_values(plant_fmu)
    return {STEP_TIME: {f"plant.{name}": defaults[name] * f for name, f in CASE2_FACTORS.items()}}


def windows(stop: float) -> dict:
    """{key: (from, to)} of the RMS windows, in seconds (40 s run: 15-20, 20-21, 21-25, 35-40)."""
    return {
        "before": (STEP_TIME - SETTLING, STEP_TIME),
        "just_after": (STEP_TIME, STEP_TIME + JUST_AFTER),
        "settling": (STEP_TIME + JUST_AFTER, STEP_TIME + SETTLING),
        "end": (stop - SETTLING, stop),
    }


def step_metrics(time, e, e_settled, u, stop: float) -> dict:
    """From the true errors q_d - q of the step run and of the settled run on the same time
    grid, and the step run's u: RMS e over each of `windows(stop)` (rms_e_<key>), the
    settled run's RMS e over the end window (rms_e_settled_end), their ratio
    (end_over_settled), the recovery time after the step (metrics.recovery_time), the
    largest du per sample in the second after the step (peak_du_step: the answer to the
    torque step) and after 1 s outside it (peak_du_elsewhere: chattering)."""
    t = np.asarray(time, dtype=float)
    e = np.asarray(e, dtype=float)
    e_settled = np.asarray(e_settled, dtype=float)
    out = {f"rms_e_{key}": rms(e[window(t, *span)]) for key, span in windows(stop).items()}
    end = window(t, *windows(stop)["end"])
    out["rms_e_settled_end"] = rms(e_settled[end])
    out["end_over_settled"] = out["rms_e_end"] / out["rms_e_settled_end"]
    out["recovery_time"] = recovery_time(t, e, e_settled, STEP_TIME, RECOVERY_WINDOW, RECOVERY_FACTOR)
    step_end = STEP_TIME + JUST_AFTER
    out["peak_du_step"] = peak_du_after(t, u, STEP_TIME, step_end)
    out["peak_du_elsewhere"] = max(peak_du_after(t, u, 1.0, STEP_TIME), peak_du_after(t, u, step_end))
    return out
