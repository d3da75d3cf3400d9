"""Co-simulation of the FrictionController and LuGreBallScrew FMUs with fmpy.

`Slave` wraps one FMU instance by variable name; `closed_loop` wires a plant and a
controller as in the interface contract (Gauss-Seidel with direct feedthrough by
default) and returns the traces of every output.
"""

from .slave import Slave
from .loop import closed_loop, CASE2_FACTORS, case_parameters

__all__ = ["Slave", "closed_loop", "CASE2_FACTORS", "case_parameters"]
