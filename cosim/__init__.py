"""Co-simulation of the FrictionController and LuGreBallScrew FMUs with fmpy.

`Slave` wraps one FMU instance by variable name; `closed_loop` wires a plant and a
controller as in the interface contract (Gauss-Seidel with direct feedthrough by
default, or Jacobi; parameters can be tuned during the run) and returns the traces of
every output. `study.study` runs the paper's simulation study (3 modes x 2 cases for each
master and computation_delay, and the friction step of `friction_step`) and writes the
summary tables and figures; `metrics` holds the summary measures. Command line:
`python -m cosim {run,study,bench}`.
"""

from .slave import Slave
from .loop import closed_loop, ChangeRefused, CASE2_FACTORS, case_parameters
from .metrics import rms, peak, last_period, peak_du, peak_du_after, tracking_error, run_metrics
from .study import MODES, parse_mode, resolve_settings, run_scenario

__all__ = ["Slave", "closed_loop", "ChangeRefused", "CASE2_FACTORS", "case_parameters",
           "rms", "peak", "last_period", "peak_du", "peak_du_after", "tracking_error", "run_metrics",
           "MODES", "parse_mode", "resolve_settings", "run_scenario"]
