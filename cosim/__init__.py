"""Co-simulation of the FrictionController and LuGreBallScrew FMUs with fmpy.

`Slave` wraps one FMU instance by variable name; `closed_loop` wires a plant and a
controller as in the interface contract (Gauss-Seidel with direct feedthrough by
default, or Jacobi; parameters can be tuned during the run) and returns the traces of
every output. `study.study` runs the paper's simulation study (3 modes x 2 cases for each
master and computation_delay, and the friction step of `friction_step`) and writes the
summary tables and figures; `metrics` holds the summary measures. Command line:
`python -m cosim {run,study,sensing,identify,bench,sweep}` (cosim/cli.py).
"""

# The one place the package version is written (pyproject.toml reads it).
__version__ = "0.2.0"

# The public names, imported on first use (PEP 562), so that `python -m cosim --fmus DIR` can
# name the FMU folder before cosim.loop resolves the FMU paths.
_EXPORTS = {
    "Slave": "fmu", "instantiate": "fmu", "Archive": "fmu",
    "closed_loop": "loop", "ChangeRefused": "loop", "CASE2_FACTORS": "loop", "case_parameters": "loop",
    "rms": "metrics", "peak": "metrics", "last_period": "metrics", "peak_du": "metrics",
    "peak_du_after": "metrics", "tracking_error": "metrics", "run_metrics": "metrics",
    "MODES": "study", "parse_mode": "study", "resolve_settings": "study", "run_scenario": "study",
}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'cosim' has no attribute {name!r}")
    import importlib
    return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
