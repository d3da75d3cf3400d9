"""Co-simulation of the FrictionController and LuGreBallScrew FMUs with fmpy.

`Slave` wraps one FMU instance by variable name; `closed_loop` wires a plant and a
controller as in the interface contract (Gauss-Seidel with direct feedthrough by
default) and returns the traces of every output. `study.study` runs the paper's simulation
study (3 modes x 2 cases) and writes the summary table and figures; `metrics` holds
the summary measures. Command line: `python -m cosim {run,study,bench}`.
"""

from .slave import Slave
from .loop import closed_loop, CASE2_FACTORS, case_parameters
from .metrics import rms, peak, last_period, peak_du, run_metrics
from .study import MODES, parse_mode, resolve_settings, run_scenario

__all__ = ["Slave", "closed_loop", "CASE2_FACTORS", "case_parameters",
           "rms", "peak", "last_period", "peak_du", "run_metrics",
           "MODES", "parse_mode", "resolve_settings", "run_scenario"]
