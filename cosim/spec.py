"""The parameter distributions of a Monte Carlo sweep (`python -m cosim sweep --spec FILE`).

A spec is a JSON object (docs/robustness.md has the format and the default in full):

    {
      "sampling": "lhs",                        # or "random"
      "parameters": [                           # one dimension of the draw each
        {"name": "friction_scale", "dist": "uniform", "low": 0.5, "high": 3.0,
         "scales": ["plant.T_c", "plant.T_s", "plant.sigma0", "plant.sigma1", "plant.sigma2"]},
        {"name": "plant.J", "dist": "uniform", "low": 0.8, "high": 1.2, "relative": true},
        {"name": "plant.encoder_counts", "dist": "choice", "values": [0, 40000, 100000, 1000000],
         "copies": ["ctrl.q_encoder_counts"]},
        {"name": "plant.T_load", "dist": "uniform", "low": -0.3, "high": 0.3, "step_at": "load_time"},
        {"name": "load_time", "dist": "uniform", "low": 0.25, "high": 0.75, "fraction_of_stop": true},
        ...
      ],
      "fixed": {"ctrl.beta": 60},               # set in every run (optional)
      "loop": {"position_output": "q_meas"},    # plant output wired to ctrl.q: q_meas or q
      "success": {"rms_e_max": 1e-4, "du_chatter": 1.0, "chatter_fraction_max": 0.01}
    }

A dimension named `plant.NAME` or `ctrl.NAME` sets that variable (the drawn value, or with
`"relative": true` the drawn value times the FMU's default), and with `"copies": [targets]`
each of those parameters to the same value (the encoder the controller is told of is the
plant's). A dimension with a bare name is
a factor: with `"scales": [targets]` each target is set to its default times the factor;
with `"fraction_of_stop": true` its value is a time, the drawn fraction times --stop. A
dimension on a plant *input* (plant.T_load) with `"step_at": FACTOR` is a step of that input
from 0 to the drawn value at the time FACTOR gives. Distributions: uniform (low, high),
loguniform (low, high > 0), integer (low, high, both included), choice (values).

Draws are a function of (spec, seed, runs) only: `draws(spec, runs, seed, stop)`. With Latin
hypercube sampling each dimension's [0, 1) is cut into `runs` strata, one draw in each, the
strata paired at random across dimensions (numpy PCG64 seeded with `seed`).
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from .fmu import declared

# The plant's declared defaults (its modelDescription), for the texts below.
_PLANT = declared("LuGreBallScrew")
_DEFAULT, _UNIT = _PLANT.start_values(), {n: v.unit for n, v in _PLANT.vars.items()}

# The sweep's names of the modes (its tables and figures).
ALL_MODES = {0: "SMC", 1: "SOB", 2: "SOB+RFNR", 3: "SMC+DOB", 4: "PID", 5: "SOB+map"}

FRICTION = ["plant.T_c", "plant.T_s", "plant.sigma0", "plant.sigma1", "plant.sigma2"]

DEFAULT_SPEC = {
    "sampling": "lhs",
    "parameters": [
        {"name": "friction_scale", "dist": "uniform", "low": 0.5, "high": 3.0, "scales": FRICTION,
         "doc": "real friction varies 2-3x with temperature, lubrication and wear: T_c, T_s, sigma0, sigma1 "
                "and sigma2 of the plant scaled together (case 2 of the paper is 2x)"},
        {"name": "plant.J", "dist": "uniform", "low": 0.8, "high": 1.2, "relative": True,
         "doc": f"inertia +-20 % around {_DEFAULT['J']} {_UNIT['J']}"},
        {"name": "plant.qdot_s", "dist": "uniform", "low": 0.5, "high": 1.5, "relative": True,
         "doc": f"Stribeck velocity +-50 % around {_DEFAULT['qdot_s']} {_UNIT['qdot_s']}"},
        {"name": "plant.stribeck_exponent", "dist": "uniform", "low": 1.0, "high": 2.0,
         "doc": "exponent i of eq. 4 (the paper: 2)"},
        {"name": "plant.encoder_counts", "dist": "choice", "values": [0, 40000, 100000, 1000000],
         "copies": ["ctrl.q_encoder_counts"],
         "doc": "counts per revolution, 0 = ideal sensor; the loop is closed on q_meas, and the controller is "
                "told the encoder (ctrl.q_encoder_counts, the same value): it takes the middle of the count, "
                "which leaves an RMS e of about res/sqrt(12) (4.5e-5 rad at 40000) instead of res/2"},
        {"name": "ctrl.sample_period", "dist": "uniform", "low": 0.001, "high": 0.010,
         "doc": "controller sample period, s; the communication step of the run is the same"},
        {"name": "ctrl.velocity_source", "dist": "choice", "values": [0, 2],
         "doc": "0 = the plant's exact qdot; 2 = the controller's velocity observer on q_meas"},
        {"name": "ctrl.computation_delay", "dist": "choice", "values": [0, 1],
         "doc": "0 = direct feedthrough; 1 = u from the previous sample's inputs with a one-sample prediction"},
        {"name": "plant.T_load", "dist": "uniform", "low": -0.3, "high": 0.3, "step_at": "load_time",
         "doc": "a load torque step, N.m, on the plant's T_load input (friction is about 0.1-0.3 N.m)"},
        {"name": "load_time", "dist": "uniform", "low": 0.25, "high": 0.75, "fraction_of_stop": True,
         "doc": "when the load step comes, as a fraction of --stop (the column holds seconds)"},
    ],
    "fixed": {},
    "loop": {"position_output": "q_meas"},
    "success": {"rms_e_max": 1e-4, "du_chatter": 1.0, "chatter_fraction_max": 0.01,
                "doc": "a run succeeds when it finished, RMS(q_d - q) over the run is below rms_e_max rad, and "
                       "at most chatter_fraction_max of its samples after 1 s change u by more than du_chatter N.m"},
}

DISTRIBUTIONS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "integer": ("low", "high"),
                 "choice": ("values",)}
DIMENSION_KEYS = {"name", "dist", "low", "high", "values", "relative", "scales", "copies", "step_at", "fraction_of_stop",
                  "doc"}
# Driven by the closed loop, or chosen by --modes: never drawn.
LOOP_DRIVEN = {"plant.u", "ctrl.q", "ctrl.qdot", "ctrl.mode"}
POSITION_OUTPUTS = ("q", "q_meas")


class SpecError(ValueError):
    """A spec that does not describe a sweep of these FMUs; the message says where."""


def default_spec() -> dict:
    return copy.deepcopy(DEFAULT_SPEC)


def load_spec(path) -> dict:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise SpecError(f"spec {path}: {exc.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SpecError(f"spec {path}: not JSON: {exc}") from None


@lru_cache(maxsize=None)
def _variables(fmu_path: str) -> dict:
    from fmpy import read_model_description
    return {v.name: v for v in read_model_description(fmu_path).modelVariables}


@dataclass
class Dimension:
    name: str
    dist: str
    args: dict
    relative: bool = False
    scales: list = field(default_factory=list)
    copies: list = field(default_factory=list)
    step_at: str | None = None
    fraction_of_stop: bool = False
    integer: bool = False

    def value(self, u: float):
        """The drawn value for u in [0, 1)."""
        a = self.args
        if self.dist == "uniform":
            return a["low"] + u * (a["high"] - a["low"])
        if self.dist == "loguniform":
            return float(math.exp(math.log(a["low"]) + u * (math.log(a["high"]) - math.log(a["low"]))))
        if self.dist == "integer":
            return int(a["low"] + min(int(u * (a["high"] - a["low"] + 1)), a["high"] - a["low"]))
        values = a["values"]
        return values[min(int(u * len(values)), len(values) - 1)]


@dataclass
class Spec:
    """A checked spec: the dimensions in order, and what each draw sets."""
    raw: dict
    sampling: str
    dimensions: list
    fixed: dict
    position_output: str
    success: dict
    defaults: dict  # "plant.T_c" -> the FMU's start value, for relative and scaled targets

    def columns(self) -> list[str]:
        """The result columns of the draws, in order: each dimension, then each scaled target."""
        out = []
        for d in self.dimensions:
            out.append(d.name)
            out += [t for t in d.scales if t not in out]
        return out

    def integer_columns(self) -> set:
        return {d.name for d in self.dimensions if d.integer}


def _qualified(name: str):
    prefix, _, bare = name.partition(".")
    if prefix in ("plant", "ctrl") and bare:
        return prefix, bare
    return None


def check_spec(raw: dict, plant_fmu, controller_fmu) -> Spec:
    """Validates `raw` against the FMUs' model descriptions; raises SpecError naming the problem."""
    if not isinstance(raw, dict):
        raise SpecError("a spec is a JSON object with 'parameters'")
    unknown = set(raw) - {"sampling", "parameters", "fixed", "loop", "success", "doc"}
    if unknown:
        raise SpecError(f"unknown spec keys {sorted(unknown)}")
    fmus = {"plant": _variables(str(plant_fmu)), "ctrl": _variables(str(controller_fmu))}
    sampling = raw.get("sampling", "lhs")
    if sampling not in ("lhs", "random"):
        raise SpecError(f"sampling must be 'lhs' or 'random', not {sampling!r}")
    entries = raw.get("parameters")
    if not isinstance(entries, list) or not entries:
        raise SpecError("'parameters' must be a non-empty list of dimensions")
    defaults = {}

    def target_var(where: str, name: str, inputs_ok: bool = False):
        q = _qualified(name)
        if q is None or q[1] not in fmus[q[0]]:
            raise SpecError(f"{where}: {name!r} is not plant.NAME or ctrl.NAME of a variable of the FMUs")
        if name in LOOP_DRIVEN:
            raise SpecError(f"{where}: {name} is driven by the loop or chosen by --modes")
        var = fmus[q[0]][q[1]]
        allowed = ("parameter", "input") if inputs_ok else ("parameter",)
        if var.causality not in allowed or var.variability == "constant":
            raise SpecError(f"{where}: {name} is an {var.causality}, not a parameter")
        return var

    dims, names = [], set()
    for i, e in enumerate(entries):
        where = f"parameters[{i}]"
        if not isinstance(e, dict) or "name" not in e or "dist" not in e:
            raise SpecError(f"{where}: a dimension needs 'name' and 'dist'")
        name = e["name"]
        where = f"parameters[{i}] ({name})"
        bad = set(e) - DIMENSION_KEYS
        if bad:
            raise SpecError(f"{where}: unknown keys {sorted(bad)}")
        if name in names:
            raise SpecError(f"{where}: drawn twice")
        names.add(name)
        dist = e["dist"]
        if dist not in DISTRIBUTIONS:
            raise SpecError(f"{where}: dist must be one of {', '.join(DISTRIBUTIONS)}, not {dist!r}")
        missing = [k for k in DISTRIBUTIONS[dist] if k not in e]
        if missing:
            raise SpecError(f"{where}: {dist} needs {', '.join(missing)}")
        args = {k: e[k] for k in DISTRIBUTIONS[dist]}
        if dist == "choice":
            vals = args["values"]
            if not isinstance(vals, list) or not vals or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vals):
                raise SpecError(f"{where}: values must be a non-empty list of finite numbers")
        else:
            lo, hi = args["low"], args["high"]
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in (lo, hi)):
                raise SpecError(f"{where}: low and high must be finite numbers")
            if not lo <= hi:
                raise SpecError(f"{where}: low {lo} > high {hi}")
            if dist == "loguniform" and not lo > 0:
                raise SpecError(f"{where}: loguniform needs low > 0")
            if dist == "integer" and not (float(lo).is_integer() and float(hi).is_integer()):
                raise SpecError(f"{where}: integer needs whole low and high")
            if dist == "integer":
                args = {"low": int(lo), "high": int(hi)}
        integer = dist == "integer" or (dist == "choice" and all(isinstance(v, int) for v in args["values"]))
        d = Dimension(name, dist, args, relative=bool(e.get("relative", False)), scales=list(e.get("scales", [])),
                      copies=list(e.get("copies", [])),
                      step_at=e.get("step_at"), fraction_of_stop=bool(e.get("fraction_of_stop", False)),
                      integer=integer)
        q = _qualified(name)
        if q is not None:
            if d.scales or d.fraction_of_stop:
                raise SpecError(f"{where}: 'scales' and 'fraction_of_stop' are for factors (bare names)")
            var = target_var(where, name, inputs_ok=True)
            if d.step_at is not None and var.causality != "input":
                raise SpecError(f"{where}: step_at is for inputs; {name} is a {var.causality}")
            if var.causality == "input" and d.step_at is None:
                raise SpecError(f"{where}: {name} is an input: give 'step_at' (a factor holding the step time)")
            if var.type == "Integer" and not integer:
                raise SpecError(f"{where}: {name} is an Integer: use dist integer or choice of whole numbers")
            for t in d.copies:
                copy = target_var(f"{where} copies", t)
                if d.step_at is not None or copy.type != var.type:
                    raise SpecError(f"{where}: copies {t} must be a parameter of the same type ({var.type}) "
                                    "as the drawn one, and the dimension not a step")
            if d.relative:
                if var.start is None:
                    raise SpecError(f"{where}: relative, but {name} has no default")
                if var.type == "Integer":
                    raise SpecError(f"{where}: relative is for Real variables")
                defaults[name] = float(var.start)
        else:
            if "." in name:
                raise SpecError(f"{where}: {name!r}: a target is plant.NAME or ctrl.NAME; a factor has no dot")
            if d.relative or d.step_at or d.copies:
                raise SpecError(f"{where}: 'relative', 'step_at' and 'copies' are for targets (plant.NAME, ctrl.NAME)")
            for t in d.scales:
                var = target_var(f"{where} scales", t)
                if var.type != "Real" or var.start is None:
                    raise SpecError(f"{where}: can only scale Real parameters with a default, not {t}")
                defaults[t] = float(var.start)
        dims.append(d)
    by_name = {d.name: d for d in dims}
    targets = ([d.name for d in dims if _qualified(d.name)] + [t for d in dims for t in d.scales]
               + [t for d in dims for t in d.copies])
    dup = sorted({t for t in targets if targets.count(t) > 1})
    if dup:
        raise SpecError(f"set by more than one dimension: {', '.join(dup)}")
    for d in dims:
        if d.step_at is not None:
            f = by_name.get(d.step_at)
            if f is None or _qualified(f.name):
                raise SpecError(f"{d.name}: step_at {d.step_at!r} is not a factor of the spec")
    fixed = raw.get("fixed", {}) or {}
    if not isinstance(fixed, dict):
        raise SpecError("'fixed' must map plant.NAME / ctrl.NAME to values")
    for name, value in fixed.items():
        var = target_var(f"fixed {name}", name)
        if name in targets:
            raise SpecError(f"fixed {name}: also drawn")
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            raise SpecError(f"fixed {name}: {value!r} is not a finite number")
        if var.type == "Integer" and not float(value).is_integer():
            raise SpecError(f"fixed {name}: an Integer needs a whole number")
    loop = raw.get("loop", {}) or {}
    if set(loop) - {"position_output", "doc"}:
        raise SpecError(f"unknown loop keys {sorted(set(loop) - {'position_output', 'doc'})}")
    position = loop.get("position_output", "q_meas")
    if position not in POSITION_OUTPUTS:
        raise SpecError(f"loop.position_output must be q or q_meas, not {position!r}")
    success = {**DEFAULT_SPEC["success"], **(raw.get("success") or {})}
    success.pop("doc", None)
    if set(success) - {"rms_e_max", "du_chatter", "chatter_fraction_max"}:
        raise SpecError(f"unknown success keys {sorted(set(success) - set(DEFAULT_SPEC['success']))}")
    for k, v in success.items():
        if not isinstance(v, (int, float)) or not v >= 0:
            raise SpecError(f"success.{k} must be a number >= 0")
    return Spec(raw, sampling, dims, dict(fixed), position, success, defaults)


def unit_samples(n: int, d: int, seed: int, sampling: str) -> np.ndarray:
    """n x d points in [0, 1): Latin hypercube (each column one point per stratum [i/n, (i+1)/n))
    or plain uniform random; numpy PCG64 seeded with `seed`."""
    rng = np.random.Generator(np.random.PCG64(seed))
    if sampling == "random":
        return rng.random((n, d))
    u = np.empty((n, d))
    for j in range(d):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


@dataclass
class Draw:
    """One parameter draw: its result columns and what it sets."""
    index: int
    columns: dict   # column name -> value (the drawn values; scaled targets as set)
    plant: dict     # start values of the plant
    ctrl: dict      # start values of the controller
    steps: list     # [(time, "plant.T_load", value)]


def draws(spec: Spec, runs: int, seed: int, stop: float) -> list[Draw]:
    """The `runs` draws of a sweep, a function of (spec, runs, seed, stop) only."""
    u = unit_samples(runs, len(spec.dimensions), seed, spec.sampling)
    out = []
    for i in range(runs):
        raw = {d.name: d.value(float(u[i, j])) for j, d in enumerate(spec.dimensions)}
        cols, values, steps = {}, dict(spec.fixed), []
        for d in spec.dimensions:
            v = raw[d.name]
            if d.fraction_of_stop:
                v = v * stop
            if d.relative:
                v = v * spec.defaults[d.name]
            cols[d.name] = v
            if d.step_at is not None:
                continue
            if _qualified(d.name):
                values[d.name] = v
            for t in d.copies:
                values[t] = v
            for t in d.scales:
                cols[t] = values[t] = spec.defaults[t] * v
        for d in spec.dimensions:
            if d.step_at is not None:
                by = next(x for x in spec.dimensions if x.name == d.step_at)
                steps.append((float(cols[by.name]), d.name, float(cols[d.name])))
        plant = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("plant.")}
        ctrl = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("ctrl.")}
        out.append(Draw(i, cols, plant, ctrl, steps))
    return out


def success_mask(results: dict, success: dict):
    """Runs that finished with RMS e below success["rms_e_max"] and no chattering (at most
    success["chatter_fraction_max"] of the samples after 1 s change u by more than du_chatter)."""
    ok = results["status"] == "ok"
    with np.errstate(invalid="ignore"):
        return ok & (results["rms_e"] < success["rms_e_max"]) & (results["chatter"] <= success["chatter_fraction_max"])
