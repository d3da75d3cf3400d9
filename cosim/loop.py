"""The closed loop of the interface contract: plant.q -> ctrl.q, plant.qdot -> ctrl.qdot,
ctrl.u -> plant.u, one communication step for both (or plant.q_meas -> ctrl.q, for sensing)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from fmpy.fmi1 import FMICallException

from .fmu import DEFAULT_STEP, Slave, declared, start_values, study_case

ROOT = Path(__file__).resolve().parents[1]


def fmu_folder() -> Path:
    """Where the FMUs are: $FRICTIONFMU_DIST (set by `python -m cosim --fmus DIR`), else the
    dist/ of the checkout this package runs from (an editable install), else ./dist."""
    if os.environ.get("FRICTIONFMU_DIST"):
        return Path(os.environ["FRICTIONFMU_DIST"])
    checkout = ROOT / "dist"
    return checkout if checkout.is_dir() else Path("dist")


DIST = fmu_folder()


def require_fmus(parser, *paths):
    """A command line's check that the FMUs it runs are there: parser.error naming the folder."""
    for p in paths:
        if not Path(p).is_file():
            parser.error(f"{Path(p).name} is not in the FMU folder {Path(p).parent}: build the FMUs with "
                         "`cargo run --release --bin package` in the repository, or name the folder that holds "
                         "them with --fmus DIR or FRICTIONFMU_DIST")
PLANT_FMU = DIST / "LuGreBallScrew.fmu"
CONTROLLER_FMU = DIST / "FrictionController.fmu"

PLANT_OUTPUTS = ["q", "qdot", "z", "T_f", "q_meas"]
CONTROLLER_OUTPUTS = ["u", "q_d", "e", "s", "z_hat", "T_z_hat", "T_d_hat", "U_hat"]

# Case 2 of the paper: the plant's friction torques scaled, the controller keeps nominal values;
# {parameter: factor} as the plant's description declares it.
CASE2_FACTORS = study_case(declared("LuGreBallScrew"), "case2")


def case_parameters(case: int, plant_fmu=PLANT_FMU) -> dict:
    """Plant start values of case 1 (defaults) or case 2 (the plant's defaults, friction doubled)."""
    if case == 1:
        return {}
    if case == 2:
        defaults = start_values(plant_fmu)
        return {k: defaults[k] * f for k, f in study_case(plant_fmu, "case2").items()}
    raise ValueError(f"case must be 1 or 2, not {case}")


# The master orderings closed_loop knows.
SCHEMES = ("gauss-seidel", "jacobi", "plant-first")


def closed_loop(stop: float = 40.0, step: float = DEFAULT_STEP, mode: int = 2, case: int = 1,
                plant_values: dict | None = None, controller_values: dict | None = None,
                scheme: str = "gauss-seidel", plant_fmu=PLANT_FMU, controller_fmu=CONTROLLER_FMU,
                plant_outputs=PLANT_OUTPUTS, controller_outputs=CONTROLLER_OUTPUTS,
                points=None, changes: dict | None = None, position_output: str = "q",
                order: str | None = None) -> dict:
    """Runs the loop from 0 to `stop` and returns {"time": ..., "plant.q": ..., "ctrl.u": ...}.

    scheme "gauss-seidel": at t_k the controller reads the plant's outputs at t_k and the
    plant receives u evaluated at t_k (direct feedthrough). "jacobi": both read the other's
    outputs of t_k as they stood before the exchange, so u reaches the plant one step later.
    "plant-first": a sequential master that steps the plant first: after the exchange at t_0,
    each step runs plant.doStep(t_k, h), sets the controller's inputs to the plant's outputs at
    t_k+1, runs ctrl.doStep(t_k, h) and passes the u it then reads to the plant (for the
    controller's input_timing = 1). `order` is the same choice under the name of the issue
    and the CLI (--order); it wins over `scheme` when given.

    `points`: the communication points t_0 < t_1 < ... to use instead of k*step (another
    master's time grid, to reproduce it exactly); `stop` and `step` are then ignored.

    `position_output`: the plant output wired to ctrl.q: "q" (the contract's loop) or "q_meas"
    (the encoder reading, q quantised by the plant's encoder_counts; with the controller's
    velocity_source 1 or 2 its qdot input is then ignored). It must be in `plant_outputs`.

    `changes`: {time: {"plant.T_c": 0.176, "ctrl.beta": 40, ...}}, parameters tuned during
    the run. Each group is set (fmi2SetReal/fmi2SetInteger on the live instances) at the
    first communication point t >= time, before that point's exchange, so the FMUs use
    it from that step on; a value the FMU refuses raises ChangeRefused with the FMU's
    message. The result then also holds "changes": [(t, "plant.T_c", value the FMU
    reports after the set), ...].
    """
    scheme = order or scheme
    if scheme not in SCHEMES:
        raise ValueError(f"unknown order {scheme!r}: one of {', '.join(SCHEMES)}")
    stop_time = stop if points is None else float(points[-1])
    plant = Slave(plant_fmu, "plant", {**case_parameters(case, plant_fmu), **(plant_values or {})}, stop_time=stop_time)
    ctrl = Slave(controller_fmu, "controller", {"mode": mode, **(controller_values or {})}, stop_time=stop_time)
    try:
        if points is None:
            # As a fixed-step master: t_k = start + k*h and every step exactly h.
            n = int(np.floor(stop / step + 1e-9))
            points = np.arange(n + 1) * step
            steps = np.full(n, step)
        else:
            steps = np.diff(points)
        slaves = {"plant": plant, "ctrl": ctrl}
        changes_at = changes_by_step(changes or {}, points, slaves)
        traces, applied = exchange(plant, ctrl, points, steps, scheme, plant_outputs, controller_outputs,
                                   position_output, changes_at)
        result = {"time": np.asarray(points, dtype=float)}
        result.update(traces)
        result["messages"] = plant.messages + ctrl.messages
        if changes is not None:
            result["changes"] = applied
        return result
    finally:
        plant.free()
        ctrl.free()


def exchange(plant, ctrl, points, steps, scheme: str = "gauss-seidel", plant_outputs=PLANT_OUTPUTS,
             controller_outputs=CONTROLLER_OUTPUTS, position_output: str = "q",
             changes_at: dict | None = None):
    """The master's loop over initialized instances (closed_loop's, and the sweep's on its
    reused pair): at each of the communication `points` the changes due, the exchange of
    `scheme`, then both step by `steps[k]` (a fixed-step master passes h itself, not the
    difference of its points). Returns ({"plant.q": ..., "ctrl.u": ...}, the changes applied)."""
    times, steps = np.asarray(points, dtype=float).tolist(), np.asarray(steps, dtype=float).tolist()
    n = len(times) - 1
    slaves = {"plant": plant, "ctrl": ctrl}
    changes_at = changes_at or {}
    applied = []
    plant_out = plant.reals(plant_outputs)
    ctrl_out = ctrl.reals(controller_outputs)
    ctrl_in = ctrl.reals(["q", "qdot"])
    plant_in = plant.reals(["u"])
    iq, iqd = plant_outputs.index(position_output), plant_outputs.index("qdot")
    iu = controller_outputs.index("u")
    traces = np.empty((n + 1, len(plant_outputs) + len(controller_outputs)))
    # numpy views of the buffers the reads fill: a row is recorded by one copy of each.
    y_row, c_row = np.ctypeslib.as_array(plant_out.values), np.ctypeslib.as_array(ctrl_out.values)
    ctrl_step, plant_step = ctrl.fmi2DoStep, plant.fmi2DoStep
    plant_first = scheme == "plant-first"
    for k in range(n + 1):
        t = times[k]
        if k in changes_at:
            applied += _apply_changes(changes_at[k], slaves, t)
        if not plant_first or k == 0:
            # Plant-first exchanges like Gauss-Seidel at t_0, then within each step below.
            y = plant_out.read()
            if scheme == "jacobi":
                c = ctrl_out.read()
                ctrl_in.write((y[iq], y[iqd]))
            else:
                ctrl_in.write((y[iq], y[iqd]))
                c = ctrl_out.read()
            plant_in.write((c[iu],))
        traces[k, :len(plant_outputs)] = y_row
        traces[k, len(plant_outputs):] = c_row
        if k < n:
            h = steps[k]
            if plant_first:
                plant_step(plant.component, t, h, 1)
                y = plant_out.read()
                ctrl_in.write((y[iq], y[iqd]))
                ctrl_step(ctrl.component, t, h, 1)
                c = ctrl_out.read()
                plant_in.write((c[iu],))
            else:
                ctrl_step(ctrl.component, t, h, 1)
                plant_step(plant.component, t, h, 1)
    result = {f"plant.{name}": traces[:, i] for i, name in enumerate(plant_outputs)}
    result.update({f"ctrl.{name}": traces[:, len(plant_outputs) + i] for i, name in enumerate(controller_outputs)})
    return result, applied


class ChangeRefused(ValueError):
    """A parameter change during the run that the FMU refused (fmi2Error); the FMU keeps
    the old value."""


def _split_name(qualified: str, slaves: dict):
    prefix, _, name = qualified.partition(".")
    if prefix not in slaves or not name:
        raise KeyError(f"change {qualified!r}: write plant.NAME or ctrl.NAME")
    slaves[prefix].vr(name)  # raises KeyError naming the FMU for an unknown variable
    return prefix, name


def changes_by_step(changes: dict, points, slaves: dict) -> dict:
    """{step index k: {"plant": {name: value}, ...}} for the first points[k] >= each time
    (the same rounding slack as metrics.window); names checked before the run starts."""
    by_step: dict = {}
    for when, values in sorted(changes.items()):
        later = np.flatnonzero(points >= when - 1e-9 * max(1.0, abs(when)))
        if later.size == 0:
            raise ValueError(f"change at t = {when:g} s is after the last communication point {points[-1]:g} s")
        for qualified, value in values.items():
            prefix, name = _split_name(qualified, slaves)
            by_step.setdefault(int(later[0]), {}).setdefault(prefix, {})[name] = value
    return by_step


def _apply_changes(changes: dict, slaves: dict, t: float) -> list:
    """Sets each FMU's changed Reals in one fmi2SetReal call and its Integers in one
    fmi2SetInteger call, so that values checked together (T_s >= T_c) can move together."""
    applied = []
    for prefix, values in changes.items():
        slave = slaves[prefix]
        for var_type, setter in (("Real", slave.setReal), ("Integer", slave.setInteger)):
            names = [n for n in values if (slave.variables[n].type == "Integer") == (var_type == "Integer")]
            if not names:
                continue
            cast = int if var_type == "Integer" else float
            logged = len(slave.messages)
            try:
                setter([slave.vr(n) for n in names], [cast(values[n]) for n in names])
            except FMICallException as exc:
                said = "; ".join(m[2] for m in slave.messages[logged:]) or str(exc)
                asked = ", ".join(f"{prefix}.{n} = {values[n]!r}" for n in names)
                raise ChangeRefused(f"t = {t:g} s: {asked} refused: {said}") from exc
            applied += [(t, f"{prefix}.{n}", slave.get(n)) for n in names]
    return applied
