"""Hostile-caller probes for the two FMUs, FMI 2.0 and FMI 3.0 alike. Each probe is `fn(ctx)`; it
records checks with `ctx.check(...)` and never raises on a failed expectation (an exception is a
probe failure too). Probes speak the neutral calls of fmi.Instance (versions.py names each
version's function); expectations come from the version's state table (fmu.table: table.py,
table3.py).

Registry: PROBES[name] = Probe(fn, model key, group), one entry per model and FMI version: a
probe registered as "x" runs as plant.x, ctrl.x (FMI 2.0) and plant3.x, ctrl3.x (FMI 3.0) unless
ONE_VERSION says it applies to one version only, and why. Probes of one group run in one
subprocess (see probe.py); risky probes (NULL pointers, threads, FMU-state blobs) get a group of
their own.

This module holds the registry and the helpers the probes share; the probes are in matrix.py
(every function in every state), probes_values.py, probes_steps.py, probes_life.py,
probes_state.py and probes_tunable.py.
"""
import struct

from . import fmi, versions
from .fmi import OK, WARNING, DISCARD, ERROR, sname

NAN, INF = float("nan"), float("inf")

# The probes that apply to one FMI version only: probe name -> (version, why).
ONE_VERSION = {
    "status_functions": (2, "FMI 3.0 has no fmi3Get*Status functions (fmi3DoStep returns what they reported)"),
    "event_mode": (3, "FMI 2.0 Co-Simulation has no Event Mode"),
    "model_exchange_and_scheduled_execution": (3, "FMI 2.0 has no fmi2InstantiateModelExchange / "
                                                  "ScheduledExecution entry points (fmuType is covered by "
                                                  "instantiate_refusals)"),
    "values_arguments": (3, "nValues, the independent variable and the types beyond Real/Integer/Boolean/String "
                            "are FMI 3.0's; FMI 2.0's value-reference probes are value_references"),
    "null_pointers_fmi3": (3, "the out-pointers of fmi3DoStep, fmi3UpdateDiscreteStates and "
                              "fmi3GetVariableDependencies exist in FMI 3.0 only"),
}


class Ctx:
    def __init__(self, fmu, root):
        self.fmu = fmu
        self.root = root
        self.failures = []
        self.checks = 0
        self.info = {}
        self.skipped = None

    def check(self, cond, message):
        self.checks += 1
        if not cond:
            self.failures.append(message)
        return bool(cond)

    def status(self, inst, got, expected, what):
        """got in expected (a status or a set of statuses); a status outside the four defined ones
        is always a failure. On Error/Discard a logged message is required."""
        exp = {expected} if isinstance(expected, int) else set(expected)
        ok = self.check(got in exp, f"{what}: expected {'/'.join(sname(e) for e in sorted(exp))}, "
                                    f"got {sname(got)}" + (f" [log: {inst.dump(3)}]" if inst is not None else ""))
        if got not in fmi.VALID_STATUSES:
            self.check(False, f"{what}: undefined or fatal status {got}")
        return ok

    def refused(self, inst, got, what, allow_discard=False):
        """Error (or Discard if allowed) with a message logged since the last clear_log()."""
        exp = {ERROR, DISCARD} if allow_discard else {ERROR}
        ok = self.status(inst, got, exp, what)
        if ok and inst is not None:
            self.check(any(s >= (WARNING if got == DISCARD else ERROR) for _, s, _, _ in inst.records),
                       f"{what}: refused with {sname(got)} but no message was logged")
        return ok


class Probe:
    def __init__(self, fn, model, group):
        self.fn, self.model, self.group = fn, model, group


PROBES = {}


def probe(name, models=("plant", "ctrl"), isolated=False, group=None, versions_=None):
    """Register fn as `name` for every model in `models`, in both FMI versions (see ONE_VERSION;
    versions_: the versions a parametrised probe exists for, such as a state of one version)."""
    only = ONE_VERSION.get(name.split(".")[0])
    vs = versions_ or ((only[0],) if only else (2, 3))

    def deco(fn):
        for v in vs:
            for model in models:
                m = versions.key(model, v)
                full = f"{m}.{name}"
                g = f"{m}.{name}" if isolated else f"{m}.{group or 'main'}"
                PROBES[full] = Probe(fn, m, g)
        return fn
    return deco


# ------------------------------------------------------------------ helpers
def usable(ctx, inst, state, t, what):
    """The legal next call(s) of `state` (a state of the table) succeed: the instance was left
    usable. `t` = instance time."""
    fmu, h = inst.fmu, inst.fmu.step
    T = fmu.table
    if state in (T.INST, "AfterReset"):
        st = inst.init() + [inst.step(0.0, h)]
    elif state == T.INIT:
        st = [inst.exit()] + (inst.leave_event_mode() if inst.event_mode_used else []) + [inst.step(0.0, h)]
    elif state == getattr(T, "EVENT", None):
        st = inst.leave_event_mode() + [inst.step(t, h)]
    elif state == T.STEPPING:
        st = [inst.step(t, h)]
    elif state == T.TERMINATED:
        st = [inst.get_float(fmu.float_outputs)[0], inst.reset()] + inst.init() + [inst.step(0.0, h)]
    elif state == T.ERROR:
        st = [inst.reset()] + inst.init() + [inst.step(0.0, h)]
    else:
        raise ValueError(state)
    return ctx.check(fmi.all_ok(st), f"{what}: instance not usable afterwards in state {state}: "
                                     f"legal next calls gave {[sname(s) for s in st]} [log: {inst.dump(3)}]")


def state_time(fmu, state):
    """The time of an instance drive_to left in `state` (a state of the table)."""
    T = fmu.table
    return fmu.step if state in (T.STEPPING, T.TERMINATED, T.ERROR) else 0.0


def stepping_instance(fmu, **kw):
    """A fresh instance after one step (StepComplete, Step Mode) at t = h."""
    return fmi.drive_to(fmu, fmi.stepping(fmu), **kw)[0]


def cannot_get_set_state(ctx):
    """Whether the FMU says canGetAndSetFMUstate = false (the probe is then skipped)."""
    if not ctx.fmu.can_get_set_state:
        ctx.skipped = "canGetAndSetFMUstate = false"
        return True
    return False


def reach(ctx, fmu, state):
    """A fresh instance in `state`, or None (a failed check) if drive_to cannot reach it."""
    inst, problem = fmi.drive_to(fmu, state)
    if problem:
        ctx.check(False, f"cannot reach {state}: {problem}")
        inst.free()
        return None
    return inst


def read_back(inst, v):
    return inst.read_back(v)


def set_one(inst, v, value):
    return inst.set_one(v, value)


def other_fmu(ctx):
    """The other model, same version."""
    return fmi.load(ctx.root, fmi.other_model(ctx.fmu.key))


def _register_state_matrix():
    from .fmi2 import Fmu2
    from .fmi3 import Fmu3
    from .matrix import state_matrix
    for state in dict.fromkeys(Fmu2.STATES + Fmu3.STATES):
        vs = tuple(v for v, cls in ((2, Fmu2), (3, Fmu3)) if state in cls.STATES)
        probe(f"state_matrix.{state}", group="matrix", versions_=vs)(state_matrix(state))


_register_state_matrix()


@probe("free_without_terminate_in_every_state")
def free_in_every_state(ctx):
    fmu = ctx.fmu
    for state in fmu.states:
        inst, problem = fmi.drive_to(fmu, state)
        ctx.check(problem is None, f"{state}: {problem}")
        inst.free()  # must not crash; nothing to check but survival
    # and a fresh instance still works afterwards
    inst = fmi.new(fmu)
    ctx.check(fmi.all_ok(inst.init()) and inst.step(0.0, fmu.step) == OK, "instance after frees not usable")
    inst.free()


@probe("version_and_platform")
def version_and_platform(ctx):
    fmu = ctx.fmu
    got = getattr(fmu.lib, fmu.fn("get_version"))()
    ctx.check(got == versions.fact(fmu.version, "version_string"), f"{fmu.fn('get_version')} = {got!r}")
    if fmu.version == 2:  # FMI 3.0 dropped fmiGetTypesPlatform
        ctx.check(fmu.lib.fmi2GetTypesPlatform() == b"default", f"fmi2GetTypesPlatform = {fmu.lib.fmi2GetTypesPlatform()!r}")


def run_fresh(fmu, inputs, n, name=b"run", inst=None, start=0.0):
    """Outputs after each of n steps with the given input vector; bitwise comparable."""
    own = inst is None
    if own:
        inst = fmi.new(fmu, name=name)
    st = inst.init(start)
    assert fmi.all_ok(st), (st, inst.dump())
    rows = []
    h = fmu.step
    for k in range(n):
        inst.set_float(fmu.float_inputs, [x * (1 + 0.01 * k) for x in inputs])
        s = inst.step(start + k * h, h)
        assert s in (OK, WARNING), (s, inst.dump())
        s, vals = inst.get_float(fmu.float_outputs)
        rows.append(tuple(struct.pack("<d", v) for v in vals))
    if own:
        inst.free()
    return rows


def demo_inputs(fmu, scale=1.0):
    return [0.3 * scale * (i + 1) * (0.1 if fmu.model == "ctrl" else 1.0) for i in range(len(fmu.float_inputs))]


def outputs_bits(inst):
    s, v = inst.get_float(inst.fmu.float_outputs)
    return s, tuple(struct.pack("<d", x) for x in v)


def step_bits(inst, t, h, restore=None):
    """The outputs (bitwise) after one step from t, taken after setting the FMU state `restore`."""
    if restore is not None:
        inst.set_fmu_state(restore)
    inst.step(t, h)
    return outputs_bits(inst)[1]


# The probes register themselves in PROBES when their modules are imported.
from . import probes_values, probes_steps, probes_life, probes_state, probes_tunable  # noqa: E402,F401
