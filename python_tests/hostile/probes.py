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
"""
import math
import struct
import threading
from ctypes import byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_void_p

from . import fmi, matrix, versions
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


# ------------------------------------------------------------------ non-finite and huge values
def bad_param_probe(where):
    def set_in(fmu, set_value):
        """A fresh instance and the status of set_value(instance), called in `where`."""
        inst = fmi.new(fmu)
        if where == "init":
            inst.enter()
        inst.clear_log()
        return inst, set_value(inst)

    def exit_init(ctx, inst, what):
        """Into Initialization Mode if not yet there, then exit: its status (OK, or Error refused)."""
        if where != "init":
            inst.enter()
        inst.clear_log()
        s3 = inst.exit()
        ctx.status(inst, s3, {OK, ERROR}, what + ": exit")
        if s3 == ERROR:
            ctx.refused(inst, s3, what + ": exit")
        return s3

    def outputs_not_nan(ctx, inst, what):
        s6, vals = inst.get_float(inst.fmu.float_outputs)
        if s6 == OK:
            ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN {vals}")
        return s6

    def run(ctx):
        fmu = ctx.fmu
        for v in fmu.float_params:  # fixed and tunable: before the end of initialisation alike
            for value in (NAN, INF, -INF):
                what = f"set {v.name} = {value} in {where}"
                inst, s = set_in(fmu, lambda i: i.set_float([v.valueReference], [value]))
                ctx.refused(inst, s, what)
                if where != "init":
                    inst.enter()
                s2, back = read_back(inst, v)
                ctx.check(s2 == OK and back == fmu.start(v), f"{what}: refused value not kept out: read {sname(s2)} {back}")
                s3 = inst.exit()
                ctx.check(s3 == OK and inst.step(0.0, fmu.step) == OK, f"{what}: then exit/step failed [{inst.dump(2)}]")
                inst.free()
            for value in (1e308, -1e308):
                what = f"set {v.name} = {value} in {where}"
                inst, s = set_in(fmu, lambda i: i.set_float([v.valueReference], [value]))
                ctx.status(inst, s, {OK, ERROR}, what)
                if exit_init(ctx, inst, what) == ERROR:
                    # the instance stays in initialization mode: a valid value then exit works
                    if fmu.start(v) is not None:
                        s4 = inst.set_float([v.valueReference], [fmu.start(v)])
                        ctx.check(s4 == OK and inst.exit() == OK, f"{what}: cannot recover in init mode [{inst.dump(2)}]")
                else:
                    t, h = 0.0, fmu.step
                    for k in range(3):
                        inst.clear_log()
                        s5 = inst.step(t, h)
                        if s5 == ERROR:
                            ctx.refused(inst, s5, what + ": doStep")
                            break
                        ctx.status(inst, s5, {OK, WARNING}, what + ": doStep")
                        t += h
                        ctx.status(inst, outputs_not_nan(ctx, inst, what), {OK, ERROR}, what + ": get outputs")
                inst.free()
        for v in fmu.int_params:
            for value in (2**31 - 1, -2**31, -1, 1000000):
                what = f"set {v.name} = {value} in {where}"
                inst, s = set_in(fmu, lambda i: i.set_int([v.valueReference], [value]))
                ctx.status(inst, s, {OK, ERROR}, what)
                if exit_init(ctx, inst, what) == OK:
                    ctx.status(inst, inst.step(0.0, fmu.step), {OK, WARNING, ERROR}, what + ": doStep")
                    outputs_not_nan(ctx, inst, what)
                inst.free()
    return run


probe("bad_parameters_before_init", group="values")(bad_param_probe("instantiated"))
probe("bad_parameters_in_init", group="values")(bad_param_probe("init"))


@probe("nonfinite_inputs_every_state", group="values")
def nonfinite_inputs(ctx):
    fmu = ctx.fmu
    T = fmu.table
    for state in ("Instantiated", "InitializationMode", fmi.stepping(fmu)):
        for vr in fmu.float_inputs:
            v = fmu.by_vr[vr]
            for value in (NAN, INF, -INF):
                inst, problem = fmi.drive_to(fmu, state)
                t = state_time(fmu, state)
                inst.clear_log()
                what = f"set input {v.name} = {value} in {state}"
                ctx.refused(inst, inst.set_float([vr], [value]), what)
                if T.legal(fmu.fn("get_float"), state):
                    s, back = read_back(inst, v)
                    ctx.check(s == OK and back == fmu.start(v), f"{what}: value changed to {back}")
                usable(ctx, inst, state, t, what)
                s, vals = inst.get_float(fmu.float_outputs)
                ctx.check(s == OK and all(math.isfinite(x) for x in vals), f"{what}: outputs afterwards {sname(s)} {vals}")
                inst.free()


@probe("huge_inputs_after_init", group="values")
def huge_inputs(ctx):
    fmu = ctx.fmu
    for vr in fmu.float_inputs:
        v = fmu.by_vr[vr]
        for value in (1e308, -1e308, 1e300, 1e30, -1e30):
            inst = stepping_instance(fmu)
            what = f"input {v.name} = {value}"
            t = fmu.step
            ctx.status(inst, inst.set_float([vr], [value]), OK, what + ": set (finite)")
            for k in range(5):
                inst.clear_log()
                s = inst.step(t, fmu.step)
                if s == ERROR:
                    ctx.refused(inst, s, what + ": doStep")
                    # now in Error: reset recovers
                    ctx.check(inst.reset() == OK and fmi.all_ok(inst.init()) and inst.step(0.0, fmu.step) == OK,
                              f"{what}: reset after failed step did not recover [{inst.dump(2)}]")
                    break
                ctx.status(inst, s, {OK, WARNING}, what + ": doStep")
                t += fmu.step
                s2, vals = inst.get_float(fmu.float_outputs)
                ctx.status(inst, s2, {OK, ERROR}, what + ": getReal")
                if s2 == OK:
                    ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN {vals}")
                else:
                    ctx.refused(inst, s2, what + ": getReal")
            inst.free()


@probe("setup_experiment_bad_times", group="values")
def setup_bad(ctx):
    """Non-finite or inconsistent start and stop times (FMI 2.0: fmi2SetupExperiment; FMI 3.0:
    fmi3EnterInitializationMode) are refused and a valid experiment afterwards works; a start
    time other than 0 is the time doStep must continue from."""
    fmu = ctx.fmu
    cases = [(NAN, None), (INF, None), (-INF, None), (0.0, NAN), (0.0, INF), (1.0, 0.5), (0.0, -1.0), (1e308, None)]
    for start, stop in cases:
        inst = fmi.new(fmu)
        inst.clear_log()
        s = inst.enter(start, stop)
        what = f"start the experiment (start={start}, stop={stop})"
        if math.isfinite(start) and (stop is None or (math.isfinite(stop) and stop >= start)):
            ctx.status(inst, s, {OK, ERROR}, what)
            if s == OK:
                inst.reset()
        else:
            ctx.refused(inst, s, what)
        ctx.check(fmi.all_ok(inst.init()) and inst.step(0.0, fmu.step) == OK,
                  f"{what}: a valid experiment afterwards did not work [{inst.dump(2)}]")
        inst.free()
    # tolerance NaN (tolDefined): the FMU may ignore the tolerance; it must not crash
    inst = fmi.new(fmu)
    s = inst.enter(0.0, None, tol=NAN)
    ctx.status(inst, s, {OK, WARNING, ERROR}, "tolerance NaN")
    inst.free()
    # non-zero start time: doStep must use it
    inst = fmi.new(fmu)
    ctx.check(fmi.all_ok(inst.init(start=100.0)), "start 100")
    ctx.refused(inst, inst.step(0.0, fmu.step), "doStep at 0 after start 100")
    ctx.status(inst, inst.step(100.0, fmu.step), OK, "doStep at start time 100")
    s, t = inst.track_time()
    ctx.check(s == OK and t == 100.0 + fmu.step, f"lastSuccessfulTime {t}")
    inst.free()


# ------------------------------------------------------------------ doStep arguments
@probe("do_step_bad_arguments", group="steps")
def do_step_bad(ctx):
    fmu = ctx.fmu
    h = fmu.step
    inst = stepping_instance(fmu)
    t = h
    cases = [("h<0", t, -h), ("h=0", t, 0.0), ("h=-0.0", t, -0.0), ("h=nan", t, NAN), ("h=inf", t, INF),
             ("h=-inf", t, -INF), ("t ahead", t + 1.0, h), ("t behind", t - h, h), ("t far behind", -1e9, h),
             ("t=nan", NAN, h), ("t=inf", INF, h), ("t=-inf", -INF, h), ("t ahead by 10h", t + 10 * h, h)]
    for label, tt, hh in cases:
        inst.clear_log()
        s = inst.step(tt, hh)
        ctx.refused(inst, s, f"doStep {label} (t={tt}, h={hh})")
        s2, lt = inst.track_time()
        ctx.check(s2 == OK and lt == t, f"doStep {label}: lastSuccessfulTime {sname(s2)} {lt}, expected {t}")
        ctx.check(inst.step(t, h) == OK, f"doStep {label}: the next legal doStep failed [{inst.dump(2)}]")
        t += h
    inst.free()


@probe("do_step_beyond_stop_time", group="steps")
def beyond_stop(ctx):
    fmu = ctx.fmu
    h = fmu.step
    inst = fmi.new(fmu)
    ctx.check(fmi.all_ok(inst.init(0.0, stop=2 * h)), "init with stopTime")
    ctx.status(inst, inst.step(0.0, h), OK, "step 1")
    inst.clear_log()
    ctx.refused(inst, inst.step(h, 5 * h), "step past stopTime")
    ctx.status(inst, inst.step(h, h), OK, "step to stopTime")
    inst.free()


def plant_reference(fmu, u, n, h):
    inst = fmi.new(fmu)
    inst.init()
    inst.set_float([fmu.vars["u"].valueReference], [u])
    t = 0.0
    for k in range(n):
        assert inst.step(k * h, h) == OK, inst.dump()
    s, vals = inst.get_float(fmu.float_outputs)
    inst.free()
    return vals


@probe("five_second_step", group="steps")
def five_second_step(ctx):
    fmu = ctx.fmu
    if fmu.model == "plant":
        for u in (0.0, 0.5, -2.0):
            inst = fmi.new(fmu)
            inst.init()
            inst.set_float([fmu.vars["u"].valueReference], [u])
            inst.clear_log()
            s = inst.step(0.0, 5.0)
            if s == ERROR:
                ctx.refused(inst, s, f"plant 5 s step u={u}")
            elif ctx.status(inst, s, {OK, WARNING}, f"plant 5 s step u={u}"):
                _, big = inst.get_float(fmu.float_outputs)
                small = plant_reference(fmu, u, 1250, 0.004)
                names = [fmu.by_vr[v].name for v in fmu.float_outputs]
                for name, a, b in zip(names, big, small):
                    if name == "T_f" or name == "z":
                        scale = 1e-3 if name == "z" else 1.0
                    else:
                        scale = max(1.0, abs(b))
                    ctx.check(abs(a - b) <= 1e-5 * scale, f"plant 5 s step u={u}: {name} = {a!r}, "
                                                          f"1250 x 4 ms gives {b!r}")
                ctx.info[f"u={u}"] = dict(zip(names, big))
            inst.free()
    else:
        inst, _ = fmi.drive_to(fmu, fmi.stepping(fmu), logging_on=True)  # FMI 3.0 logs warnings with loggingOn only
        t = fmu.step
        statuses = []
        inst.clear_log()
        for k in range(3):
            s = inst.step(t, 5.0)
            statuses.append(s)
            t += 5.0
        ctx.check(all(s in (OK, WARNING) for s in statuses) and WARNING in statuses[:1],
                  f"controller 5 s steps: statuses {[sname(s) for s in statuses]}, expected Warning first")
        warnings = [m for m in inst.messages(WARNING)]
        ctx.check(len(warnings) == 1, f"controller 5 s steps: {len(warnings)} warning messages, expected exactly 1: "
                                      f"{[w[:80] for w in warnings]}")
        s, vals = inst.get_float(fmu.float_outputs)
        ctx.check(s == OK and all(math.isfinite(x) for x in vals), f"controller outputs after 5 s steps {sname(s)} {vals}")
        s, lt = inst.track_time()
        ctx.check(lt == t, f"lastSuccessfulTime {lt} expected {t}")
        inst.free()


@probe("many_tiny_steps", group="steps")
def many_tiny_steps(ctx):
    fmu = ctx.fmu
    if fmu.model == "plant":
        n, h = 20000, 2e-6  # 0.04 s
        inst = fmi.new(fmu)
        inst.init()
        inst.set_float([fmu.vars["u"].valueReference], [0.5])
        statuses = set()
        for k in range(n):
            statuses.add(inst.step(k * h, h))
        ctx.check(statuses == {OK}, f"tiny steps statuses {statuses}")
        _, tiny = inst.get_float(fmu.float_outputs)
        ref = plant_reference(fmu, 0.5, 10, 0.004)
        names = [fmu.by_vr[v].name for v in fmu.float_outputs]
        for name, a, b in zip(names, tiny, ref):
            scale = 1e-3 if name == "z" else max(1.0, abs(b))
            ctx.check(abs(a - b) <= 1e-7 * scale, f"{n} steps of {h}: {name} = {a!r}, 10 x 4 ms gives {b!r}")
        # accumulated time (t += h), as a naive master does
        inst2 = fmi.new(fmu)
        inst2.init()
        t = 0.0
        bad = 0
        for k in range(5000):
            if inst2.step(t, 1e-7) != OK:
                bad += 1
            t += 1e-7
        ctx.check(bad == 0, f"accumulated tiny steps: {bad} refused [{inst2.dump(1)}]")
        inst.free()
        inst2.free()
    else:
        sp = fmu.start(fmu.vars["sample_period"])
        ref = run_ctrl(fmu, [(sp, 10)])
        quarter = run_ctrl(fmu, [(sp / 4, 40)])
        ctx.check(quarter[0] == ref[0], f"controller h = sample_period/4 x 40 != sample_period x 10: {quarter[0]} vs {ref[0]}")
        tiny = run_ctrl(fmu, [(sp / 400, 4000)])
        ctx.check(all(s in (OK,) for s in tiny[1]), f"controller tiny steps statuses {tiny[1]}")
        ctx.check(all(abs(a - b) <= 1e-9 * max(1.0, abs(b)) for a, b in zip(tiny[0], ref[0])),
                  f"controller h = sample_period/400 x 4000 != sample_period x 10: {tiny[0]} vs {ref[0]}")


def run_ctrl(fmu, schedule, inputs=(0.01, 0.0)):
    inst = fmi.new(fmu)
    inst.init()
    vq, vqd = fmu.vars["q"].valueReference, fmu.vars["qdot"].valueReference
    inst.set_float([vq, vqd], list(inputs))
    k = 0
    statuses = set()
    t0 = 0.0
    for h, n in schedule:
        for j in range(n):
            statuses.add(inst.step(t0 + j * h, h))
        t0 += n * h
    s, vals = inst.get_float(fmu.float_outputs)
    inst.free()
    return vals, statuses


# ------------------------------------------------------------------ value references
@probe("value_references", group="vrs")
def value_references(ctx):
    fmu = ctx.fmu
    inst = stepping_instance(fmu)
    n = fmu.first_unknown_vr
    out0, in0 = fmu.float_outputs[0], fmu.float_inputs[0]
    ip = fmu.int_params[0].valueReference

    def raw(op, vrs, nvr, values):
        """The get/set function of `op` with raw arguments (nValues = nvr in FMI 3.0)."""
        return inst.array_call(op, vrs, nvr, values, nvr)

    for bad in (n, n + 1, 2**31 - 1, 2**31, 2**32 - 1):
        for op in ("get_float", "get_int", "set_float", "set_int"):
            fn = fmu.fn(op)
            inst.clear_log()
            sentinel = -4242.5 if "float" in op else -4242
            vals = fmi.doubles([sentinel]) if "float" in op else fmi.ints([sentinel])
            ctx.refused(inst, raw(op, fmi.uints([bad]), 1, vals), f"{fn} vr={bad}")
            if op.startswith("get"):
                ctx.check(vals[0] == sentinel, f"{fn} vr={bad}: refused but wrote {vals[0]} to the buffer")
        # mixed valid and invalid
        inst.clear_log()
        ctx.refused(inst, raw("get_float", fmi.uints([out0, bad]), 2, fmi.doubles([0, 0])), f"get [valid, {bad}]")
        inst.clear_log()
        ctx.refused(inst, inst.set_float([in0, bad], [0.25, 0.5]), f"set [valid, {bad}]")
    # duplicates
    s, vals = inst.get_float([out0, out0, out0])
    ctx.check(s == OK and vals[0] == vals[1] == vals[2], f"get duplicate vr: {sname(s)} {vals}")
    s, vals = inst.get_int([ip, ip])
    ctx.check(s == OK and vals[0] == vals[1], f"getInteger duplicate vr: {sname(s)} {vals}")
    s = inst.set_float([in0, in0], [1.0, 2.0])
    ctx.status(inst, s, OK, "set duplicate vr")
    s, vals = inst.get_float([in0])
    ctx.check(vals[0] == 2.0, f"set duplicate vr [1.0, 2.0]: reads {vals[0]}, expected the last (2.0)")
    ctx.check(inst.set_float([in0], [0.0]) == OK, "reset input")
    # nvr = 0 with NULL pointers: OK
    for op in ("get_float", "get_int", "get_bool", "get_string", "set_float", "set_int", "set_bool", "set_string"):
        inst.clear_log()
        ctx.status(inst, raw(op, None, 0, None), OK, f"{fmu.fn(op)} nvr=0 NULL pointers")
    # NULL with nvr > 0: error (no crash)
    for op in ("get_float", "get_int", "set_float", "set_int"):
        fn = fmu.fn(op)
        buf = fmi.doubles([0.0]) if "float" in op else fmi.ints([0])
        vr = out0 if op == "get_float" else (in0 if op == "set_float" else ip)
        inst.clear_log()
        ctx.refused(inst, raw(op, None, 1, buf), f"{fn} vr=NULL nvr=1")
        inst.clear_log()
        ctx.refused(inst, raw(op, fmi.uints([vr]), 1, None), f"{fn} value=NULL nvr=1")
        inst.clear_log()
        ctx.refused(inst, raw(op, None, 1, None), f"{fn} both NULL nvr=1")
    # wrong type
    inst.clear_log()
    ctx.refused(inst, inst.get_int([out0])[0], "get an integer of a Real output")
    inst.clear_log()
    ctx.refused(inst, inst.get_float([ip])[0], "get a Real of an Integer parameter")
    inst.clear_log()
    ctx.refused(inst, inst.set_int([in0], [1]), "set an integer of a Real input")
    # Boolean/String: no such variables -> error with nvr > 0, for any vr, valid pointers
    for op in ("get_bool", "set_bool"):
        for vr in (0, in0, 2**32 - 1):
            inst.clear_log()
            ctx.refused(inst, raw(op, fmi.uints([vr]), 1, fmi.ints([1])), f"{fmu.fn(op)} vr={vr}")
    for op in ("get_string", "set_string"):
        arr = (c_char_p * 1)(b"abc")
        inst.clear_log()
        ctx.refused(inst, raw(op, fmi.uints([0]), 1, arr), f"{fmu.fn(op)} vr=0")
    ctx.check(inst.step(fmu.step, fmu.step) == OK, f"instance not usable after the vr probes [{inst.dump(2)}]")
    inst.free()


@probe("huge_nvr", isolated=True)
def huge_nvr(ctx):
    fmu = ctx.fmu
    inst = stepping_instance(fmu)
    for op in ("get_float", "get_int", "set_float", "set_int", "get_bool", "set_bool", "get_string", "set_string"):
        for nvr in (2**64 - 1, 2**63, 2**32):
            inst.clear_log()
            ctx.refused(inst, inst.array_call(op, None, nvr, None, nvr), f"{fmu.fn(op)} NULL pointers nvr={nvr}")
    ctx.check(inst.step(fmu.step, fmu.step) == OK, "usable afterwards")
    inst.free()


@probe("fixed_parameters_and_outputs", group="vrs")
def fixed_and_outputs(ctx):
    fmu = ctx.fmu
    T = fmu.table
    for state in (fmi.stepping(fmu), "Terminated", "Error"):
        inst, _ = fmi.drive_to(fmu, state)
        for v in fmu.params:
            if T.settable(v, state):  # tunable in StepComplete: see tunable_every_state
                continue
            start = fmu.start(v)
            other = (start + 1) if fmu.is_int(v) else (fmu.tuned(v, 1.25) if v in fmu.tunable else start * 1.5 + 0.1)
            inst.clear_log()
            ctx.refused(inst, set_one(inst, v, other), f"set {v.variability} parameter {v.name} in {state}")
            s, back = read_back(inst, v)
            ctx.check(s == OK and back == start, f"{v.name} after refused set in {state}: {sname(s)} {back}")
        inst.free()
    for state in ("Instantiated", "InitializationMode", fmi.stepping(fmu), "Terminated", "Error"):
        for vr in fmu.float_outputs:
            inst, _ = fmi.drive_to(fmu, state)
            inst.clear_log()
            ctx.refused(inst, inst.set_float([vr], [0.5]), f"set output {fmu.by_vr[vr].name} in {state}")
            if state == T.STEPPING:
                s, vals = inst.get_float([vr])
                ctx.check(s == OK and vals[0] != 0.5, f"output {fmu.by_vr[vr].name} took the refused value")
            usable(ctx, inst, state, state_time(fmu, state),
                   f"set output in {state}")
            inst.free()


# ------------------------------------------------------------------ lifecycle
@probe("terminate_paths", group="life")
def terminate_paths(ctx):
    fmu = ctx.fmu
    inst = stepping_instance(fmu)
    ctx.check(inst.terminated_flag() == (OK, 0), f"terminate flag before terminate: {inst.terminated_flag()}")
    ctx.status(inst, inst.terminate(), OK, "terminate")
    inst.clear_log()
    ctx.refused(inst, inst.step(fmu.step, fmu.step), "doStep after terminate")
    inst.clear_log()
    ctx.refused(inst, inst.terminate(), "terminate twice")
    ctx.check(inst.terminated_flag() == (OK, 0), f"terminate flag after terminate: {inst.terminated_flag()}")
    s, lt = inst.track_time()
    ctx.check(s == OK and lt == fmu.step, f"lastSuccessfulTime after terminate {sname(s)} {lt}")
    s, vals = inst.get_float(fmu.float_outputs)
    ctx.check(s == OK and all(math.isfinite(x) for x in vals), f"getReal after terminate {sname(s)} {vals}")
    inst.free()
    # terminate in initialization mode and instantiated: illegal
    for state in ("Instantiated", "InitializationMode", "Error"):
        inst, _ = fmi.drive_to(fmu, state)
        inst.clear_log()
        ctx.refused(inst, inst.terminate(), f"terminate in {state}")
        inst.free()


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


@probe("reset_reinitialise_bitwise", group="life")
def reset_bitwise(ctx):
    fmu = ctx.fmu
    ref = run_fresh(fmu, demo_inputs(fmu), 50)
    for state in fmu.states:
        inst, problem = fmi.drive_to(fmu, state)
        # change a parameter too, before the reset, where possible
        if state in ("Instantiated", "InitializationMode", "AfterReset"):
            p = fmu.fixed_float_params[0]
            inst.set_float([p.valueReference], [fmu.start(p) * 1.1])
        inst.set_float(fmu.float_inputs, [0.7] * len(fmu.float_inputs))
        ctx.status(inst, inst.reset(), OK, f"reset in {state}")
        # parameters back to their start values
        inst.enter()
        for p in fmu.params:
            s, back = read_back(inst, p)
            ctx.check(s == OK and back == fmu.start(p), f"after reset in {state}: {p.name} = {back}, start {fmu.start(p)}")
        for vr in fmu.float_inputs:
            s, back = inst.get_float([vr])
            ctx.check(s == OK and back[0] == fmu.start(fmu.by_vr[vr]), f"after reset in {state}: input {vr} = {back}")
        inst.reset()
        rows = run_fresh(fmu, demo_inputs(fmu), 50, inst=inst)
        ctx.check(rows == ref, f"reset in {state} then re-initialise: outputs differ from a fresh instance "
                               f"(first difference at step {next(i for i, (a, b) in enumerate(zip(rows, ref)) if a != b) if rows != ref else -1})")
        inst.free()
    # reset twice in a row, and with a non-zero start time afterwards
    inst = fmi.new(fmu)
    ctx.check(inst.reset() == OK and inst.reset() == OK, "reset twice in Instantiated")
    rows = run_fresh(fmu, demo_inputs(fmu), 50, inst=inst)
    ctx.check(rows == ref, "reset twice then run differs")
    inst.free()


@probe("two_instances_interleaved", group="life")
def interleaved(ctx):
    fmu = ctx.fmu
    n = 80
    ia, ib = demo_inputs(fmu, 1.0), demo_inputs(fmu, -0.6)
    ref_a = run_fresh(fmu, ia, n)
    ref_b = run_fresh(fmu, ib, n)
    a = fmi.new(fmu, name=b"a")
    b = fmi.new(fmu, name=b"b")
    a.init()
    b.init()
    h = fmu.step
    rows_a, rows_b = [], []
    for k in range(n):
        a.set_float(fmu.float_inputs, [x * (1 + 0.01 * k) for x in ia])
        b.set_float(fmu.float_inputs, [x * (1 + 0.01 * k) for x in ib])
        sa = a.step(k * h, h)
        sb = b.step(k * h, h)
        ctx.check(sa in (OK, WARNING) and sb in (OK, WARNING), f"step {k}: {sa} {sb}")
        rows_b.append(tuple(struct.pack("<d", v) for v in b.get_float(fmu.float_outputs)[1]))
        rows_a.append(tuple(struct.pack("<d", v) for v in a.get_float(fmu.float_outputs)[1]))
    ctx.check(rows_a == ref_a, "interleaved instance a differs from its solo run")
    ctx.check(rows_b == ref_b, "interleaved instance b differs from its solo run")
    a.free()
    b.free()
    # a neighbour under attack (errors, NaN, bad steps, Error state, reset, free) does not disturb a
    a = fmi.new(fmu, name=b"a")
    a.init()
    rows_a = []
    b = fmi.new(fmu, name=b"victim")
    b.init()
    for k in range(n):
        a.set_float(fmu.float_inputs, [x * (1 + 0.01 * k) for x in ia])
        # hostile calls on b
        b.set_float(fmu.float_inputs, [NAN] * len(fmu.float_inputs))
        b.set_float([2**32 - 1], [1.0])
        b.step(-1.0, NAN)
        if k % 10 == 3:
            fmi.failing_step(b, b.track_time()[1], h)
        if k % 10 == 5:
            b.reset()
            b.init()
        if k % 25 == 7:
            b.free()
            b = fmi.new(fmu, name=b"victim")
            b.init()
        s = a.step(k * h, h)
        ctx.check(s in (OK, WARNING), f"a step {k} {s}")
        rows_a.append(tuple(struct.pack("<d", v) for v in a.get_float(fmu.float_outputs)[1]))
    ctx.check(rows_a == ref_a, "instance next to a hostile neighbour differs from its solo run")
    a.free()
    b.free()


@probe("sixteen_threads", isolated=True)
def sixteen_threads(ctx):
    fmu = ctx.fmu
    n = 150
    inputs = [demo_inputs(fmu, 1.0 + 0.1 * i) for i in range(16)]
    refs = [run_fresh(fmu, inp, n) for inp in inputs]
    results = [None] * 16
    errors = []
    barrier = threading.Barrier(16)

    def worker(i):
        try:
            inst = fmi.new(fmu, name=f"thread{i}".encode())
            barrier.wait()
            for rep in range(3):
                if rep:
                    inst.reset()
                results[i] = run_fresh(fmu, inputs[i], n, inst=inst)
                if results[i] != refs[i]:
                    break
            inst.free()
        except Exception as e:  # noqa: BLE001
            errors.append(f"thread {i}: {e!r}")

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(16)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(60)
    ctx.check(not any(th.is_alive() for th in threads), "a thread hung")
    ctx.check(not errors, f"thread errors: {errors}")
    for i in range(16):
        ctx.check(results[i] == refs[i], f"thread {i}: outputs differ from the solo run")


# ------------------------------------------------------------------ instantiate
@probe("instantiate_refusals", group="inst")
def instantiate_refusals(ctx):
    """A foreign, malformed or NULL GUID / instantiationToken, a NULL instance name, and each
    version's own invalid arguments (fmi2.REFUSED_INSTANTIATIONS, fmi3.REFUSED_INSTANTIATIONS):
    NULL with a message; odd resource locations, loggingOn values and a 1 MB name: accepted."""
    fmu = ctx.fmu
    other = other_fmu(ctx)
    tok = fmu.token
    cases = [
        ("a wrong token", dict(token=b"{00000000-0000-0000-0000-000000000000}"), True),
        ("the other FMU's token", dict(token=other.token.encode()), True),
        ("a token without braces", dict(token=tok.strip("{}").encode()), True),
        ("a token with a trailing space", dict(token=tok.encode() + b" "), True),
        ("an empty token", dict(token=b""), True),
        ("a non-UTF-8 token", dict(token=b"\xff\xfe\x80"), True),
        ("a foreign token", dict(token=b"{bad}"), True),
        ("a NULL instance name", dict(name=None), True),
    ] + [(label, kw(fmu), refused(fmu)) for label, kw, refused in fmu.INSTANCE.REFUSED_INSTANTIATIONS]
    for label, kw, expect_null in cases:
        inst = fmi.new(fmu, **kw)
        what = f"{fmu.fn('instantiate')} with {label}"
        if expect_null == "silent":  # no logger to tell
            ctx.check(not inst.c, f"{what} returned an instance")
        elif not expect_null:
            ctx.check(bool(inst.c) and not inst.errors(), f"{what}: refused {inst.errors()}")
        else:
            ctx.check(not inst.c, f"{what} returned an instance")
            ctx.check(len(inst.errors()) >= 1, f"{what}: no error message logged")
        inst.free()
    # a NULL token (ctypes: None), and FMI 2.0's NULL callbacks struct: NULL, no crash
    inst = fmi.new(fmu, token=None, null_token=True)
    ctx.check(not inst.c and inst.errors(), f"{fmu.fn('instantiate')} with a NULL token: an instance or no message")
    inst.free()
    # NULL / odd resource location and visible / loggingOn values: accepted (unused)
    for res in (None, b"", b"not a uri"):
        inst = fmi.new(fmu, resource=res, null_resource=res is None)
        ctx.check(bool(inst.c) or len(inst.errors()) >= 1, f"resource {res!r}: NULL without a message")
        if inst.c:
            ctx.check(fmi.all_ok(inst.init()), f"resource {res!r}: init")
            inst.free()
    inst = fmi.new(fmu, logging_on=7)
    ctx.check(bool(inst.c), "loggingOn = 7 refused")
    inst.free()
    # a very long instance name
    inst = fmi.new(fmu, name=b"n" * 1_000_000)
    ctx.check(bool(inst.c), "a 1 MB instance name refused")
    if inst.c:
        inst.clear_log()
        inst.get_float([fmu.first_unknown_vr + 5])
        ctx.check(len(inst.records) == 1 and inst.records[0][0] == b"n" * 1_000_000, "long name not passed to the logger")
        inst.free()
    # the right instance still works after all the refusals
    inst = fmi.new(fmu)
    ctx.check(bool(inst.c) and fmi.all_ok(inst.init()), "instantiate after refusals")
    inst.free()


@probe("null_component_everywhere", isolated=True)
def null_component(ctx):
    """Every function taking an instance, with instance = NULL, plausible arguments and then NULL
    pointers: Error, no crash; a real instance works afterwards."""
    fmu = ctx.fmu
    lib = fmu.lib
    for fn in fmu.instance_functions:
        f = getattr(lib, fn)
        if fn == fmu.fn("free"):
            f(None)
            continue
        # plausible non-NULL arguments of the right kind
        args = []
        for t in f.argtypes[1:]:
            if t is c_void_p:
                args.append(fmi.doubles([0.0] * 8))
            elif t is c_double:
                args.append(0.0)
            elif t is c_bool:
                args.append(True)
            else:
                args.append(1 if fn not in ("fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetBooleanStatus") else 2)
        s = f(None, *args)
        ctx.check(s == ERROR, f"{fn}(NULL instance, ...) returned {sname(s)}, expected Error")
        # all-NULL pointers, zeros
        args0 = [None if t is c_void_p else (False if t is c_bool else a) for t, a in zip(f.argtypes[1:], args)]
        s = f(None, *args0)
        ctx.check(s == ERROR, f"{fn}(NULL instance, NULL pointers) returned {sname(s)}, expected Error")
    inst = fmi.new(fmu)
    ctx.check(fmi.all_ok(inst.init()), "a real instance after NULL-instance calls")
    inst.free()


# ------------------------------------------------------------------ status functions
@probe("status_functions", group="status")
def status_functions(ctx):
    fmu = ctx.fmu
    t = h = fmu.step
    inst = stepping_instance(fmu)
    for k in range(5):
        inst.step(t, h)
        t += h
        s, lt = inst.track_time()
        ctx.check(s == OK and lt == t, f"lastSuccessfulTime after step {k}: {sname(s)} {lt}, expected {t}")
    inst.step(t, -1.0)
    s, lt = inst.track_time()
    ctx.check(lt == t, f"lastSuccessfulTime after a refused step: {lt}, expected {t}")
    ctx.check(inst.terminated_flag() == (OK, 0), f"fmi2Terminated: {inst.terminated_flag()}")
    # unknown kinds: error
    for kind in (-1, 4, 5, 99, 2**31 - 1, -2**31):
        for fn, holder in (("fmi2GetStatus", c_int()), ("fmi2GetRealStatus", c_double()),
                           ("fmi2GetIntegerStatus", c_int()), ("fmi2GetBooleanStatus", c_int()),
                           ("fmi2GetStringStatus", c_char_p())):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, kind, byref(holder)), f"{fn}(kind={kind})")
    # kinds of the wrong type for the function: Discard or Error
    for fn, holder, kinds in (("fmi2GetStatus", c_int(), (1, 2, 3)), ("fmi2GetRealStatus", c_double(), (0, 1, 3)),
                              ("fmi2GetBooleanStatus", c_int(), (0, 1, 2)), ("fmi2GetIntegerStatus", c_int(), (0, 1, 2, 3)),
                              ("fmi2GetStringStatus", c_char_p(), (0, 2, 3))):
        for kind in kinds:
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, kind, byref(holder)), f"{fn}(kind={kind})", allow_discard=True)
    # NULL value pointer: error, no crash
    for fn, kind in (("fmi2GetStatus", 0), ("fmi2GetRealStatus", 2), ("fmi2GetBooleanStatus", 3),
                     ("fmi2GetIntegerStatus", 0), ("fmi2GetStringStatus", 1)):
        inst.clear_log()
        ctx.refused(inst, inst.call(fn, kind, None), f"{fn}(kind={kind}, value=NULL)", allow_discard=True)
    ctx.check(inst.step(t, h) == OK, "usable after status probes")
    inst.free()


# ------------------------------------------------------------------ logging
@probe("logger_percent_verbatim", group="log")
def logger_percent(ctx):
    fmu = ctx.fmu
    name = b"x%s%n%d%%%p"
    inst = fmi.new(fmu, name=name, logging_on=1)
    ctx.check(bool(inst.c), "instance named with % refused")
    inst.clear_log()
    inst.get_float([fmu.first_unknown_vr + 3])
    ctx.check(len(inst.records) >= 1 and inst.records[-1][0] == name, f"instance name not verbatim: {inst.records[-1:]}")
    cat = b"cat%s%n%x%%"
    arr = (c_char_p * 1)(cat)
    inst.clear_log()
    s = inst.op("debug_logging", True, 1, arr)
    ctx.refused(inst, s, "setDebugLogging(unknown category with %)")
    ctx.check(any(cat.decode() in m for m in inst.messages()), f"category with % not verbatim in message: {inst.messages()}")
    # logging on: event messages flow, still verbatim names
    inst.clear_log()
    ctx.check(fmi.all_ok(inst.init()), "init with % name")
    ctx.check(all(r[0] == name for r in inst.records), "event messages with a different instance name")
    inst.free()
    # valid category lists
    inst = fmi.new(fmu)
    cats = (c_char_p * 4)(b"logStatusError", b"logStatusWarning", b"logEvents", b"logAll")
    ctx.status(inst, inst.op("debug_logging", True, 4, cats), OK, "all categories")
    ctx.status(inst, inst.op("debug_logging", False, 0, None), OK, "off, no categories")
    # all categories off (errors included, as requested): refused calls stay silent but must not crash
    inst.clear_log()
    ctx.check(inst.get_float([fmu.first_unknown_vr])[0] == ERROR, "error with logging off")
    ctx.check(inst.op("debug_logging", True, 0, None) == OK, "logging back on")
    inst.clear_log()
    ctx.refused(inst, inst.op("debug_logging", True, 3, None), "categories NULL with n=3")
    arr = (c_char_p * 2)(b"logEvents", None)
    inst.clear_log()
    ctx.refused(inst, inst.op("debug_logging", True, 2, arr), "a NULL category name")
    ctx.check(fmi.all_ok(inst.init()), "usable after SetDebugLogging probes")
    inst.free()


@probe("null_logger", isolated=True)
def null_logger(ctx):
    fmu = ctx.fmu
    inst = fmi.new(fmu, logger="null", logging_on=1)
    ctx.check(bool(inst.c), "NULL logger refused")
    if not inst.c:
        return
    # provoke every kind of message: events, errors, warnings
    inst.op("debug_logging", True, 0, None)
    inst.get_float([fmu.first_unknown_vr])
    inst.step(0.0, 1.0)
    ctx.check(fmi.all_ok(inst.init()), "init with NULL logger")
    inst.set_float(fmu.float_inputs, [NAN] * len(fmu.float_inputs))
    inst.step(5.0, fmu.step)
    s = inst.step(0.0, 5.0)  # controller: warning
    ctx.status(inst, s, {OK, WARNING, ERROR}, "5 s step")
    fmi.failing_step(inst, inst.track_time()[1], fmu.step)
    inst.terminate()
    inst.reset()
    ctx.check(fmi.all_ok(inst.init()), "re-init with NULL logger")
    inst.free()
    # refused instantiation with a NULL logger
    bad = fmi.new(fmu, logger="null", token=b"nope")
    ctx.check(not bad.c, "wrong GUID/token with NULL logger accepted")


# ------------------------------------------------------------------ FMU state
@probe("fmu_state", isolated=True)
def fmu_state(ctx):
    fmu = ctx.fmu
    ctx.info["canGetAndSetFMUstate"] = fmu.can_get_set_state
    ctx.info["canSerializeFMUstate"] = fmu.can_serialize
    inst = stepping_instance(fmu)
    h = fmu.step
    if not fmu.can_get_set_state:
        holder = c_void_p()
        for fn, args in (("get_state", (byref(holder),)), ("set_state", (None,)),
                         ("set_state", (fmi.doubles([0.0] * 8),)),
                         ("free_state", (byref(holder),)), ("free_state", (None,))):
            inst.clear_log()
            ctx.refused(inst, inst.op(fn, *args), f"{fmu.fn(fn)} with canGetAndSetFMUstate = false")
        ctx.check(holder.value is None, "getFMUState refused but wrote a state")
    if not (fmu.can_get_set_state and fmu.can_serialize):
        size = c_size_t(12345)
        buf = (fmi.BYTE * 64)()
        for fn, args in (("state_size", (None, byref(size))),
                         ("serialize", (None, buf, 64)),
                         ("deserialize", (buf, 64, byref(c_void_p()))),
                         ("deserialize", (None, 0, None))):
            inst.clear_log()
            ctx.refused(inst, inst.op(fn, *args), f"{fmu.fn(fn)} with canSerializeFMUstate = false")
    if fmu.can_get_set_state:
        fmu_state_roundtrip(ctx, inst)
    ctx.check(inst.step(inst.track_time()[1], h) == OK, f"usable after FMU-state probes [{inst.dump(2)}]")
    inst.free()


def outputs_bits(inst):
    s, v = inst.get_float(inst.fmu.float_outputs)
    return s, tuple(struct.pack("<d", x) for x in v)


def step_bits(inst, t, h, restore=None):
    """The outputs (bitwise) after one step from t, taken after setting the FMU state `restore`."""
    if restore is not None:
        inst.set_fmu_state(restore)
    inst.step(t, h)
    return outputs_bits(inst)[1]


def fmu_state_roundtrip(ctx, inst):
    fmu, h = inst.fmu, inst.fmu.step
    t = inst.track_time()[1]
    inst.set_float(fmu.float_inputs, demo_inputs(fmu))
    s, st = inst.get_fmu_state()
    ctx.status(inst, s, OK, "getFMUState")
    ctx.check(bool(st.value), "getFMUState OK but the state is NULL")
    if s != OK or not st.value:
        return
    _, at_get = outputs_bits(inst)
    traj = []
    for k in range(5):
        inst.step(t + k * h, h)
        traj.append(outputs_bits(inst)[1])
    ctx.status(inst, inst.set_fmu_state(st), OK, "setFMUState")
    ctx.check(outputs_bits(inst)[1] == at_get, "outputs after setFMUState differ from those at getFMUState")
    ctx.check(inst.track_time()[1] == t, f"time after setFMUState {inst.track_time()[1]}, expected {t}")
    again = []
    for k in range(5):
        s = inst.step(t + k * h, h)
        ctx.check(s in (OK, WARNING), f"step after restore {k}: {sname(s)} [{inst.dump(1)}]")
        again.append(outputs_bits(inst)[1])
    ctx.check(again == traj, "trajectory after setFMUState differs from the original")
    # re-use the state holder (overwrite) in getFMUState
    s, st = inst.get_fmu_state(st)
    ctx.status(inst, s, OK, "getFMUState into an existing state")
    t2 = t + 5 * h
    if fmu.can_serialize:
        s, blob = inst.serialize(st)
        ctx.status(inst, s, OK, "serialize")
        if s == OK and blob:
            ds, st2 = inst.deserialize(blob)
            ctx.status(inst, ds, OK, "deserialize")
            if ds == OK:
                inst.step(t2, h)
                ctx.status(inst, inst.set_fmu_state(st2), OK, "set deserialized state")
                ctx.check(inst.track_time()[1] == t2, "time after deserialized set")
                b1 = step_bits(inst, t2, h)
                ctx.check(step_bits(inst, t2, h, restore=st) == b1, "deserialized state does not round-trip")
                inst.free_fmu_state(st2)
            # hostile blobs: truncated, corrupted, foreign, empty, garbage
            other = fmi.load(ctx.root, fmi.other_model(fmu.key))
            foreign = None
            if other.can_get_set_state and other.can_serialize:
                oi, _ = fmi.drive_to(other, fmi.stepping(other))
                os_, ost = oi.get_fmu_state()
                if os_ == OK:
                    _, foreign = oi.serialize(ost)
                    oi.free_fmu_state(ost)
                oi.free()
            bad = [("truncated by 1", blob[:-1]), ("half", blob[: len(blob) // 2]), ("first byte", blob[:1]),
                   ("empty", b""), ("garbage", bytes(range(256)) * 4), ("extended", blob + b"\0" * 8)]
            for i in (0, 4, len(blob) // 2, len(blob) - 1):
                corrupt = bytearray(blob)
                corrupt[i] ^= 0xFF
                bad.append((f"byte {i} flipped", bytes(corrupt)))
            if foreign:
                bad.append(("foreign (other FMU)", foreign))
            for label, b in bad:
                inst.clear_log()
                ds, stx = inst.deserialize(b)
                ctx.refused(inst, ds, f"deserializeFMUState {label} ({len(b)} of {len(blob)} bytes)")
                if ds == OK and stx.value:
                    inst.free_fmu_state(stx)
            # wrong sizes to Serialize
            size = c_size_t(0)
            inst.op("state_size", st, byref(size))
            small = (fmi.BYTE * max(size.value, 1))()
            inst.clear_log()
            ctx.refused(inst, inst.op("serialize", st, small, max(size.value - 1, 0)),
                        "serializeFMUState with size - 1")
            inst.clear_log()
            ctx.refused(inst, inst.op("serialize", st, None, size.value), "serializeFMUState NULL buffer")
            inst.clear_log()
            ctx.refused(inst, inst.op("state_size", st, None), "serializedFMUStateSize NULL size")
            inst.clear_log()
            ctx.refused(inst, inst.op("deserialize", None, 16, byref(c_void_p())), "deserialize NULL bytes")
    # SetFMUstate(NULL) -> error; FreeFMUstate of NULL holder -> OK or Error, no crash
    inst.clear_log()
    ctx.refused(inst, inst.set_fmu_state(None), "setFMUState(NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.op("get_state", None), "getFMUState(NULL pointer)")
    ctx.status(inst, inst.free_fmu_state(st), OK, "freeFMUState")
    ctx.check(st.value is None, "freeFMUState did not set the state to NULL")
    nul = c_void_p()
    ctx.status(inst, inst.free_fmu_state(nul), {OK, ERROR}, "freeFMUState of a NULL state")
    # a state taken in another FMI state restores into StepComplete only if valid; skip (unspecified)
    # states of several instances do not mix up
    a, _ = fmi.drive_to(fmu, fmi.stepping(fmu))
    s, sa = a.get_fmu_state()
    b1 = step_bits(a, h, h)
    ctx.check(step_bits(a, h, h, restore=sa) == b1, "second instance: restore and re-step differs")
    a.free_fmu_state(sa)
    a.free()


# ------------------------------------------------------------------ tiny positive parameters (risky: may hang)
def tiny_parameter(pname):
    def run(ctx):
        fmu = ctx.fmu
        v = fmu.vars[pname]
        for value in (5e-324, 1e-300, 1e-12):
            inst = fmi.new(fmu)
            what = f"{pname} = {value}"
            ctx.status(inst, inst.set_float([v.valueReference], [value]), {OK, ERROR}, what + ": set")
            inst.enter()
            inst.clear_log()
            s = inst.exit()
            ctx.status(inst, s, {OK, ERROR}, what + ": exit")
            if s == OK:
                t, h = 0.0, fmu.step
                for k in range(3):
                    inst.clear_log()
                    s = inst.step(t, h)  # must return (the test's timeout catches a hang)
                    if s == ERROR:
                        ctx.refused(inst, s, what + ": doStep")
                        break
                    ctx.status(inst, s, {OK, WARNING}, what + ": doStep")
                    t += h
                    s2, vals = inst.get_float(fmu.float_outputs)
                    if s2 == OK:
                        ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN")
            else:
                ctx.refused(inst, s, what + ": exit")
            inst.free()
    return run


TINY_PARAMS = {
    "plant": ["J", "sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent", "integrator_tolerance"],
    "ctrl": ["sample_period", "J", "sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent", "c1",
             "c2", "beta", "k1", "eta", "u_max", "rfnn_e_scale", "rfnn_edot_scale", "rfnn_lr_w"],
}
for _m, _names in TINY_PARAMS.items():
    for _p in _names:
        probe(f"tiny_parameter.{_p}", models=(_m,), isolated=True)(tiny_parameter(_p))


# ------------------------------------------------------------------ FMU state: crafted blobs and cross-state restore
def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def split_blob(blob):
    """(header up to and including body length, body) of this project's serialized layout, or None."""
    if blob[:8] != b"FRFMUST\0":
        return None
    at = 12
    for _ in range(2):
        n = struct.unpack_from("<H", blob, at)[0]
        at += 2 + n
    body_len = struct.unpack_from("<Q", blob, at)[0]
    at += 8
    return blob[:at - 8], blob[at:at + body_len]


def join_blob(header, body):
    out = header + struct.pack("<Q", len(body)) + body
    return out + struct.pack("<Q", fnv1a64(out))


def crafted_blobs(blob, n_values, int_indices, input_index):
    """Checksum-valid blobs with semantically wrong content (postcard body: state variant, values, start,
    stop Option, time, warned, model Option)."""
    parts = split_blob(blob)
    if parts is None:
        return []
    header, body = parts
    if body[1] != n_values:
        return []
    v0 = 2
    vend = v0 + 8 * n_values
    after = body[vend:]
    start = after[:8]
    stop_len = 1 if after[8] == 0 else 9
    time_at = vend + 8 + stop_len
    out = []
    out.append(("state variant 9", join_blob(header, bytes([9]) + body[1:])))
    out.append(("state Instantiated with a model", join_blob(header, bytes([0]) + body[1:])))
    out.append(("one value short", join_blob(header, body[:1] + bytes([n_values - 1]) + body[v0:vend - 8] + after)))
    out.append(("one value extra", join_blob(header, body[:1] + bytes([n_values + 1]) + body[v0:vend] + struct.pack("<d", 0.0) + after)))
    nan_in = bytearray(body)
    struct.pack_into("<d", nan_in, v0 + 8 * input_index, float("nan"))
    out.append(("input NaN", join_blob(header, bytes(nan_in))))
    if int_indices:
        frac = bytearray(body)
        struct.pack_into("<d", frac, v0 + 8 * int_indices[0], 1.5)
        out.append(("integer parameter 1.5", join_blob(header, bytes(frac))))
    t_nan = bytearray(body)
    struct.pack_into("<d", t_nan, time_at, float("inf"))
    out.append(("time inf", join_blob(header, bytes(t_nan))))
    model_tag = time_at + 8 + 1
    if model_tag < len(body) and body[model_tag] == 1:
        out.append(("StepComplete without model", join_blob(header, body[:model_tag] + b"\0")))
        out.append(("model data truncated", join_blob(header, body[:-3])))
        out.append(("model data + junk", join_blob(header, body + b"\x01\x02")))
    return out


@probe("fmu_state_crafted", isolated=True)
def fmu_state_crafted(ctx):
    fmu = ctx.fmu
    if not (fmu.can_get_set_state and fmu.can_serialize):
        ctx.skipped = "canSerializeFMUstate = false"
        return
    inst = stepping_instance(fmu)
    h = fmu.step
    s, st = inst.get_fmu_state()
    s, blob = inst.serialize(st)
    ints_ = [v.valueReference for v in fmu.int_params]
    cases = crafted_blobs(blob, len(fmu.variables) - len(fmu.independent), ints_, fmu.float_inputs[0])
    ctx.check(len(cases) >= 7, f"could not parse the serialized layout ({len(cases)} crafted cases)")
    ctx.info["crafted"] = len(cases)
    _, ref = outputs_bits(inst)
    for label, b in cases:
        inst.clear_log()
        ds, stx = inst.deserialize(b)
        ctx.status(inst, ds, {OK, ERROR}, f"deserialize crafted '{label}'")
        if ds == OK:
            inst.clear_log()
            ss = inst.set_fmu_state(stx)
            ctx.refused(inst, ss, f"setFMUState of crafted '{label}' (checksum valid, content invalid)")
            inst.free_fmu_state(stx)
        else:
            ctx.refused(inst, ds, f"deserialize crafted '{label}'")
        ctx.check(outputs_bits(inst)[1] == ref and inst.track_time()[1] == h,
                  f"crafted '{label}': the instance changed")
    ctx.check(inst.step(h, h) == OK, f"usable after crafted blobs [{inst.dump(2)}]")
    inst.free_fmu_state(st)
    inst.free()


@probe("fmu_state_across_fmi_states", isolated=True)
def fmu_state_across(ctx):
    """A snapshot of the stepping state restores into Error, Terminated and the stepping state; a
    snapshot of any state applied to another instance gives valid statuses; another FMU's state
    pointer is refused."""
    if cannot_get_set_state(ctx):
        return
    fmu, h = ctx.fmu, ctx.fmu.step
    # recover from the Error state by restoring a snapshot taken before the failing step
    for target in ("Error", "Terminated", fmi.stepping(fmu)):
        inst = stepping_instance(fmu)
        inst.set_float(fmu.float_inputs, demo_inputs(fmu))
        s, st = inst.get_fmu_state()
        inst.step(h, h)
        _, expect = outputs_bits(inst)
        if target == "Error":
            ctx.check(fmi.failing_step(inst, 2 * h, h) == ERROR, "failing step")
        elif target == "Terminated":
            inst.terminate()
        inst.clear_log()
        ctx.status(inst, inst.set_fmu_state(st), OK, f"setFMUState ({fmi.stepping(fmu)} snapshot) in {target}")
        ctx.check(inst.track_time() == (OK, h), f"restored in {target}: lastSuccessfulTime {inst.track_time()}")
        ctx.status(inst, inst.step(h, h), OK, f"doStep after restoring in {target}")
        ctx.check(outputs_bits(inst)[1] == expect, f"restored in {target}: the re-run step differs")
        inst.free_fmu_state(st)
        inst.free()
    # snapshots of every state restored into a StepComplete instance: valid statuses, no crash
    for source in ("Instantiated", "InitializationMode", "Terminated", "Error", "AfterReset"):
        src, _ = fmi.drive_to(fmu, source)
        s, st = src.get_fmu_state()
        ctx.status(src, s, OK, f"getFMUState in {source}")
        dst, _ = fmi.drive_to(fmu, fmi.stepping(fmu))
        # a state of one instance applied to another instance of the same FMU
        r = dst.set_fmu_state(st)
        ctx.status(dst, r, {OK, ERROR}, f"{source} snapshot into another instance")
        for op in ("step", "terminate", "exit", "get_float"):
            fn = fmu.fn(op)
            stt, _ = matrix.call_valid(dst, fn, dst.track_time()[1] if dst.track_time()[0] == OK else 0.0,
                                       fmu.table.STEPPING)
            ctx.check(stt in fmi.VALID_STATUSES, f"{fn} after restoring a {source} snapshot: {stt}")
        src.free_fmu_state(st)
        src.free()
        dst.free()
    # another FMU's state pointer (same process) is refused
    other = fmi.load(ctx.root, fmi.other_model(fmu.key))
    if other.can_get_set_state:
        oi, _ = fmi.drive_to(other, fmi.stepping(other))
        _, ost = oi.get_fmu_state()
        inst = stepping_instance(fmu)
        for fn, args in (("set_state", (ost,)), ("state_size", (ost, byref(c_size_t()))),
                         ("free_state", (byref(ost),))):
            inst.clear_log()
            ctx.refused(inst, inst.op(fn, *args), f"{fmu.fn(fn)} with another FMU's state")
        ctx.check(bool(ost.value), "another FMU's state was cleared")
        holder = c_void_p(ost.value)
        inst.clear_log()
        ctx.refused(inst, inst.op("get_state", byref(holder)), "getFMUState into another FMU's state")
        ctx.check(inst.step(h, h) == OK, "usable after foreign states")
        oi.free_fmu_state(ost)
        oi.free()
        inst.free()


@probe("fmu_state_extreme_integers", isolated=True)
def fmu_state_extreme_integers(ctx):
    """A state holding an Integer value that fmi2SetInteger accepted must be restorable."""
    fmu = ctx.fmu
    if cannot_get_set_state(ctx):
        return
    for p in fmu.int_params:
        for value in (-2**31, 2**31 - 1):
            inst = fmi.new(fmu)
            s = inst.set_int([p.valueReference], [value])
            if s != OK:
                inst.free()
                continue
            s, st = inst.get_fmu_state()
            ctx.status(inst, s, OK, f"getFMUState with {p.name} = {value}")
            inst.clear_log()
            r = inst.set_fmu_state(st)
            ctx.status(inst, r, OK, f"Instantiated; fmi2SetInteger({p.name} = {value}) -> OK; getFMUState -> OK; "
                                    f"setFMUState(that state)")
            if fmu.can_serialize:
                s, blob = inst.serialize(st)
                ds, st2 = inst.deserialize(blob or b"")
                ctx.status(inst, ds, OK, f"serialize/deserialize with {p.name} = {value}")
                if ds == OK:
                    ctx.status(inst, inst.set_fmu_state(st2), OK, f"set deserialized state with {p.name} = {value}")
                    inst.free_fmu_state(st2)
            inst.free_fmu_state(st)
            inst.free()


def huge_step(h):
    def run(ctx):
        """One doStep of h seconds from t = 0: it must return (OK/Warning, or Error with a message);
        the test's timeout turns a hang into a failure."""
        fmu = ctx.fmu
        inst = fmi.new(fmu)
        inst.init()
        inst.set_float(fmu.float_inputs, demo_inputs(fmu))
        inst.clear_log()
        s = inst.step(0.0, h)
        if s == ERROR:
            ctx.refused(inst, s, f"doStep(0, {h})")
        else:
            ctx.status(inst, s, {OK, WARNING}, f"doStep(0, {h})")
            s2, vals = inst.get_float(fmu.float_outputs)
            if s2 == OK:
                ctx.check(not any(math.isnan(x) for x in vals), f"doStep(0, {h}): OK outputs with NaN")
        inst.free()
    return run


for _h in ("1e4", "1e9", "1e300"):
    probe(f"huge_step.h={_h}", isolated=True)(huge_step(float(_h)))


# ------------------------------------------------------------------ tunable parameters (v2)
def invalid_tunings(fmu, v):
    """Finite values the model refuses for the tunable parameter `v` (all are > 0 or >= 0; T_c <= T_s)."""
    bad = [-1.0, -1e-300, -1e308]
    if v.name == "T_c":
        bad.append(2.0 * fmu.start(fmu.vars["T_s"]))
    if v.name == "T_s":
        bad.append(0.5 * fmu.start(fmu.vars["T_c"]))
    return bad


def twin_rows(fmu, n=3):
    """Outputs after n steps from StepComplete at t = h with demo inputs: what an instance that was
    never tuned gives (bitwise)."""
    inst = stepping_instance(fmu)
    rows = steps_from(inst, fmu.step, n)
    inst.free()
    return rows


def steps_from(inst, t, n):
    fmu, h = inst.fmu, inst.fmu.step
    inst.set_float(fmu.float_inputs, demo_inputs(fmu))
    rows = []
    for k in range(n):
        s = inst.step(t + k * h, h)
        rows.append((s, outputs_bits(inst)[1]))
    return rows


@probe("tunable_every_state", group="tunable")
def tunable_every_state(ctx):
    """Valid, invalid and non-finite values of every tunable parameter in every state: accepted
    where the standard allows (T.settable), refused with a message elsewhere; a refused value
    leaves the value and the trajectory as they were."""
    fmu = ctx.fmu
    if not fmu.tunable_float_params:
        ctx.skipped = "no tunable parameters"
        return
    T = fmu.table
    untouched = twin_rows(fmu)
    for state in fmu.states:
        st = T.fmi_state(state)
        readable = T.legal(fmu.fn("get_float"), state)
        for v in fmu.tunable_float_params:
            vr, start = v.valueReference, fmu.start(v)
            # a valid value
            inst = reach(ctx, fmu, state)
            if inst is None:
                return
            t = state_time(fmu, st)
            value = fmu.tuned(v, 1.25)
            what = f"set tunable {v.name} = {value} in {state}"
            inst.clear_log()
            s = inst.set_float([vr], [value])
            if T.settable(v, state):
                ctx.status(inst, s, OK, what)
                if readable:
                    ctx.check(read_back(inst, v) == (OK, value), f"{what}: reads {read_back(inst, v)}")
            else:
                ctx.refused(inst, s, what + " (not settable in this state)")
                ctx.check(any(v.name in m or st in m for m in inst.errors()),
                          f"{what}: the message names neither {v.name} nor the state: {inst.dump(1)}")
                if readable:
                    ctx.check(read_back(inst, v) == (OK, start), f"{what}: refused but reads {read_back(inst, v)}")
            usable(ctx, inst, st, t, what)
            if st == T.STEPPING:
                ctx.check(read_back(inst, v) == (OK, value), f"{what}: after a step reads {read_back(inst, v)}")
            inst.free()
            # non-finite: refused in every state, nothing changes
            for x in (NAN, INF, -INF):
                inst, _ = fmi.drive_to(fmu, state)
                what = f"set tunable {v.name} = {x} in {state}"
                inst.clear_log()
                ctx.refused(inst, inst.set_float([vr], [x]), what)
                if readable:
                    ctx.check(read_back(inst, v) == (OK, start), f"{what}: reads {read_back(inst, v)}")
                if st == T.STEPPING:
                    rows = steps_from(inst, fmu.step, len(untouched))
                    ctx.check(rows == untouched, f"{what}: the trajectory after the refused set differs")
                else:
                    usable(ctx, inst, st, t, what)
                inst.free()
            # finite values the model refuses
            for x in invalid_tunings(fmu, v):
                inst, _ = fmi.drive_to(fmu, state)
                what = f"set tunable {v.name} = {x} in {state}"
                inst.clear_log()
                s = inst.set_float([vr], [x])
                if st == T.STEPPING:
                    ctx.refused(inst, s, what + " (invalid value after initialisation)")
                    ctx.check(any(v.name in m for m in inst.errors()), f"{what}: the message does not name {v.name}: {inst.dump(1)}")
                    ctx.check(read_back(inst, v) == (OK, start), f"{what}: reads {read_back(inst, v)}")
                    rows = steps_from(inst, fmu.step, len(untouched))
                    ctx.check(rows == untouched, f"{what}: the trajectory after the refused set differs")
                elif st in (T.INST, T.INIT):
                    # before the end of initialisation values are checked by fmi2ExitInitializationMode
                    ctx.status(inst, s, {OK, ERROR}, what)
                    if s == ERROR:
                        ctx.refused(inst, s, what)
                    if st == T.INST:
                        inst.enter()
                    inst.clear_log()
                    e = inst.exit()
                    if s == OK:
                        ctx.refused(inst, e, what + ": fmi2ExitInitializationMode")
                        ctx.check(any(v.name in m for m in inst.errors()), f"{what}: exit message does not name {v.name}: {inst.dump(1)}")
                        ctx.check(inst.set_float([vr], [start]) == OK and inst.exit() == OK,
                                  f"{what}: no recovery with the start value [{inst.dump(2)}]")
                    else:
                        ctx.status(inst, e, OK, what + ": exit after the refused set")
                    ctx.check(inst.step(0.0, fmu.step) == OK, f"{what}: step after recovery [{inst.dump(2)}]")
                else:
                    ctx.refused(inst, s, what + " (not settable in this state)")
                    usable(ctx, inst, st, t, what)
                inst.free()


@probe("tunable_between_steps", group="tunable")
def tunable_between_steps(ctx):
    """All tunable parameters at once between steps, a call mixing valid and invalid values (all
    refused), tuned values through fmi2Get/SetFMUstate and serialization, and fmi2Reset."""
    fmu = ctx.fmu
    if not fmu.tunable_float_params:
        ctx.skipped = "no tunable parameters"
        return
    h = fmu.step
    params = fmu.tunable_float_params
    vrs = [v.valueReference for v in params]
    starts = [fmu.start(v) for v in params]
    for factor in (0.5, 0.9, 1.1, 2.0):
        inst = stepping_instance(fmu)
        values = [fmu.tuned(v, factor) for v in params]
        inst.clear_log()
        ctx.status(inst, inst.set_float(vrs, values), OK, f"all tunables x {factor}")
        ctx.check(inst.get_float(vrs) == (OK, values), f"all tunables x {factor}: read back {inst.get_float(vrs)}")
        rows = steps_from(inst, h, 20)
        ctx.check(all(s in (OK, WARNING) for s, _ in rows), f"steps after tuning x {factor}: {[sname(s) for s, _ in rows]}")
        s, out = inst.get_float(fmu.float_outputs)
        ctx.check(s == OK and all(math.isfinite(x) for x in out), f"outputs after tuning x {factor}: {sname(s)} {out}")
        # a valid and an invalid value in one call: both refused
        inst.clear_log()
        mixed = [fmu.tuned(params[0], 1.2), -1.0] if len(params) > 1 else [-1.0]
        ctx.refused(inst, inst.set_float(vrs[:len(mixed)], mixed), "valid and invalid tunables in one call")
        ctx.check(inst.get_float(vrs) == (OK, values), f"after the refused mixed call: {inst.get_float(vrs)}")
        inst.free()
    if not fmu.can_get_set_state:
        return
    # FMU state: a snapshot before tuning restores the start values, one after tuning the tuned ones
    inst = stepping_instance(fmu)
    inst.set_float(fmu.float_inputs, demo_inputs(fmu))
    s, before = inst.get_fmu_state()
    values = [fmu.tuned(v, 1.5) for v in params]
    ctx.status(inst, inst.set_float(vrs, values), OK, "tune for the FMU-state checks")
    s, after = inst.get_fmu_state()
    ref = steps_from(inst, h, 5)
    ctx.status(inst, inst.set_fmu_state(before), OK, "restore the untuned snapshot")
    ctx.check(inst.get_float(vrs) == (OK, starts), f"untuned snapshot restored: {inst.get_float(vrs)}")
    ctx.status(inst, inst.set_fmu_state(after), OK, "restore the tuned snapshot")
    ctx.check(inst.get_float(vrs) == (OK, values), f"tuned snapshot restored: {inst.get_float(vrs)}")
    ctx.check(steps_from(inst, h, 5) == ref, "tuned snapshot: the trajectory differs")
    if fmu.can_serialize:
        s, blob = inst.serialize(after)
        ctx.status(inst, s, OK, "serialize the tuned snapshot")
        fresh = fmi.new(fmu)  # Instantiated, default values
        ds, st2 = fresh.deserialize(blob or b"")
        ctx.status(fresh, ds, OK, "deserialize into a fresh instance")
        if ds == OK:
            ctx.status(fresh, fresh.set_fmu_state(st2), OK, "set the tuned state in a fresh instance")
            ctx.check(fresh.get_float(vrs) == (OK, values), f"fresh instance: {fresh.get_float(vrs)}")
            ctx.check(steps_from(fresh, h, 5) == ref, "fresh instance from the tuned blob: the trajectory differs")
            fresh.free_fmu_state(st2)
        fresh.free()
    inst.free_fmu_state(before)
    inst.free_fmu_state(after)
    # reset: back to the start values
    ctx.status(inst, inst.reset(), OK, "reset after tuning")
    inst.enter()
    ctx.check(inst.get_float(vrs) == (OK, starts), f"after reset: {inst.get_float(vrs)}")
    inst.free()


# ------------------------------------------------------------------ computation_delay and call order (controller)
@probe("computation_delay_at_init", models=("ctrl",), group="tunable")
def computation_delay_at_init(ctx):
    fmu = ctx.fmu
    v = fmu.vars["computation_delay"]
    vr, h = v.valueReference, fmu.step
    for where in ("Instantiated", "InitializationMode"):
        for value in (0, 1, 2, -1, 2**31 - 1, -2**31):
            inst = fmi.new(fmu)
            what = f"computation_delay = {value} set in {where}"
            if where == "InitializationMode":
                inst.enter()
            ctx.status(inst, inst.set_int([vr], [value]), OK, what + ": set (checked at exit)")
            if where == "Instantiated":
                inst.enter()
            ctx.check(inst.get_int([vr]) == (OK, [value]), f"{what}: reads {inst.get_int([vr])}")
            inst.clear_log()
            e = inst.exit()
            if value in (0, 1):
                ctx.status(inst, e, OK, what + ": exit")
                inst.set_float(fmu.float_inputs, demo_inputs(fmu))
                statuses = [inst.step(k * h, h) for k in range(5)]
                ctx.check(statuses == [OK] * 5, f"{what}: steps {[sname(s) for s in statuses]} [{inst.dump(2)}]")
                inst.clear_log()
                ctx.refused(inst, inst.set_int([vr], [1 - value]), f"{what}: set after initialisation")
                ctx.check(any("computation_delay" in m for m in inst.errors()), f"{what}: message {inst.dump(1)}")
                ctx.check(inst.get_int([vr]) == (OK, [value]), f"{what}: after the refused set {inst.get_int([vr])}")
            else:
                ctx.refused(inst, e, what + ": exit")
                ctx.check(any("computation_delay" in m for m in inst.errors()),
                          f"{what}: the message does not name computation_delay: {inst.dump(1)}")
                ctx.check(inst.set_int([vr], [1]) == OK and inst.exit() == OK and inst.step(0.0, h) == OK,
                          f"{what}: no recovery with computation_delay = 1 [{inst.dump(2)}]")
            inst.free()


def call_order_run(fmu, delay, order, n=30):
    """n steps of one controller instance in the given call order; (statuses, instance log)."""
    inst = fmi.new(fmu, logging_on=True)  # FMI 3.0 logs warnings with loggingOn only
    inst.set_int([fmu.vars["computation_delay"].valueReference], [delay])
    assert fmi.all_ok(inst.init()), inst.dump()
    h = fmu.step
    vin = fmu.float_inputs
    vu = [fmu.vars["u"].valueReference]
    beta = fmu.vars["beta"].valueReference
    statuses = []
    for k in range(n):
        x = demo_inputs(fmu, 1.0 + 0.05 * k)
        if order == "jacobi":
            inst.get_float(vu)
            inst.set_float(vin, x)
        elif order == "gauss-seidel":
            inst.set_float(vin, x)
            inst.get_float(vu)
        elif order == "jacobi, hostile in between":
            inst.get_float(vu)
            inst.set_float(vin, [NAN] * len(vin))  # refused: the inputs stay those read with
            inst.set_float([fmu.first_unknown_vr], [1.0])      # refused
            inst.set_float([beta], [-1.0])         # refused
            inst.set_float([beta], [fmu.tuned(fmu.vars["beta"], 1.0 + 0.01 * k)])
            inst.set_float(vin, x)
        elif order == "read, tune, step":  # inputs set before the read: no Jacobi pattern
            inst.set_float(vin, x)
            inst.get_float(vu)
            inst.set_float([beta], [fmu.tuned(fmu.vars["beta"], 1.0 + 0.01 * k)])
        elif order == "read, same inputs again":
            inst.set_float(vin, x)
            inst.get_float(vu)
            inst.set_float(vin, list(x))
        statuses.append(inst.step(k * h, h))
    log = list(inst.records)
    inst.free()
    return statuses, log


@probe("call_order_jacobi_pattern", models=("ctrl",), group="tunable")
def call_order_jacobi_pattern(ctx):
    """The Jacobi pattern (u read, then the inputs of that instant changed, then doStep) with delay
    0: fmi2Warning on every such step, one logStatusWarning naming Jacobi and computation_delay = 1;
    with delay 1, and in every other order: fmi2OK and no message. Never Error or Fatal."""
    fmu = ctx.fmu
    orders = ("jacobi", "gauss-seidel", "jacobi, hostile in between", "read, tune, step", "read, same inputs again")
    for delay in (0, 1):
        for order in orders:
            statuses, log = call_order_run(fmu, delay, order)
            what = f"computation_delay = {delay}, order '{order}'"
            warnings = [(s, c, m.decode("utf-8", "replace")) for _, s, c, m in log if s == WARNING]
            pattern = delay == 0 and order.startswith("jacobi")
            if pattern:
                ctx.check(statuses == [WARNING] * len(statuses), f"{what}: doStep statuses {[sname(s) for s in statuses]}")
                ctx.check(len(warnings) == 1, f"{what}: {len(warnings)} warnings, expected 1: {[w[2][:80] for w in warnings]}")
                if warnings:
                    s, c, m = warnings[0]
                    ctx.check(c == b"logStatusWarning" and "Jacobi" in m and "computation_delay = 1" in m,
                              f"{what}: the warning {c!r} {m[:200]!r}")
            else:
                ctx.check(statuses == [OK] * len(statuses), f"{what}: doStep statuses {[sname(s) for s in statuses]}")
                ctx.check(not warnings, f"{what}: unexpected warnings {[w[2][:80] for w in warnings]}")
    # the call-order warning and the slow-master warning are separate topics: each once
    inst = fmi.new(fmu, logging_on=True)
    inst.init()
    h = fmu.step
    vu = [fmu.vars["u"].valueReference]
    t = 0.0
    statuses = []
    for k in range(4):
        inst.get_float(vu)
        inst.set_float(fmu.float_inputs, demo_inputs(fmu, 1.0 + 0.1 * k))
        statuses.append(inst.step(t, h))
        t += h
    for k in range(3):
        statuses.append(inst.step(t, 0.1))  # 25 samples per step: the slow-master warning
        t += 0.1
    msgs = inst.messages(WARNING)
    ctx.check(statuses == [WARNING] * 7, f"two topics: statuses {[sname(s) for s in statuses]}, expected Warning "
                                         f"on every step that raises one (4 Jacobi-pattern steps, 3 slow steps)")
    ctx.check(len(msgs) == 2 and sum("Jacobi" in m for m in msgs) == 1 and sum("sample_period" in m for m in msgs) >= 1,
              f"two topics: expected one warning each, got {[m[:80] for m in msgs]}")
    # fmi2Reset forgets the topics: the pattern warns again
    inst.reset()
    inst.init()
    inst.clear_log()
    inst.get_float(vu)
    inst.set_float(fmu.float_inputs, demo_inputs(fmu, 2.0))
    ctx.status(inst, inst.step(0.0, h), WARNING, "Jacobi pattern after reset")
    ctx.check(sum("Jacobi" in m for m in inst.messages(WARNING)) == 1, f"after reset: {inst.dump(2)}")
    inst.free()


# ------------------------------------------------------------------ extreme initial states (plant)
@probe("extreme_initial_state", models=("plant",), group="values")
def extreme_initial_state(ctx):
    """Finite but extreme initial states: fmi2ExitInitializationMode either refuses them (fmi2Error
    with a message) or the instance behaves: outputs read with fmi2OK are not NaN, and the FMU
    restores its own snapshot (getFMUState then setFMUState)."""
    fmu = ctx.fmu
    for name in ("q0", "qdot0", "z0"):
        for x in (1e308, -1e308, 1e300):
            inst = fmi.new(fmu)
            what = f"{name} = {x}"
            ctx.status(inst, inst.set_float([fmu.vars[name].valueReference], [x]), {OK, ERROR}, what + ": set")
            inst.enter()
            inst.clear_log()
            e = inst.exit()
            if e == ERROR:
                ctx.refused(inst, e, what + ": exit")
                inst.free()
                continue
            ctx.status(inst, e, OK, what + ": exit")
            s, out = inst.get_float(fmu.float_outputs)
            names = [fmu.by_vr[v].name for v in fmu.float_outputs]
            if s == OK:
                ctx.check(not any(math.isnan(v) for v in out),
                          f"enter; set {what}; exit -> OK; fmi2GetReal(outputs) -> OK with NaN: {dict(zip(names, out))}")
            else:
                ctx.refused(inst, s, what + ": fmi2GetReal(outputs)")
            if fmu.can_get_set_state:
                gs, snap = inst.get_fmu_state()
                ctx.status(inst, gs, OK, what + ": getFMUState")
                inst.clear_log()
                ctx.status(inst, inst.set_fmu_state(snap), OK,
                           f"set {what}; init; fmi2GetReal(outputs); getFMUState -> OK; setFMUState(that state)")
                inst.free_fmu_state(snap)
            inst.clear_log()
            st = inst.step(0.0, fmu.step)
            if st == ERROR:
                ctx.refused(inst, st, what + ": doStep")
            else:
                ctx.status(inst, st, {OK, WARNING}, what + ": doStep")
            inst.free()



# ------------------------------------------------------------------ NULL pointers
@probe("null_pointers", isolated=True)
def null_pointers(ctx):
    """NULL for each pointer argument of the value and FMU-state functions and of setDebugLogging:
    Error with a message, nothing changed (a step after the refusal gives the same outputs as
    without it)."""
    fmu = ctx.fmu
    h = fmu.step
    out, ins = fmu.float_outputs, fmu.float_inputs
    ip = fmu.int_params[0].valueReference

    def raw(i, op, vrs, values):
        return i.array_call(op, vrs, 1, values, 1)

    cases = [
        ("get Real/Float64 (vr NULL)", lambda i: raw(i, "get_float", None, fmi.doubles([0.0]))),
        ("get Real/Float64 (values NULL)", lambda i: raw(i, "get_float", fmi.uints(out[:1]), None)),
        ("set Real/Float64 (vr NULL)", lambda i: raw(i, "set_float", None, fmi.doubles([0.5]))),
        ("set Real/Float64 (values NULL)", lambda i: raw(i, "set_float", fmi.uints(ins[:1]), None)),
        ("get Integer/Int32 (values NULL)", lambda i: raw(i, "get_int", fmi.uints([ip]), None)),
        ("set Integer/Int32 (vr NULL)", lambda i: raw(i, "set_int", None, fmi.ints([0]))),
        ("setDebugLogging(categories NULL, n = 2)", lambda i: i.op("debug_logging", True, 2, None)),
        ("setDebugLogging(a category NULL)", lambda i: i.op("debug_logging", True, 1, (c_char_p * 1)(None))),
        ("setDebugLogging(unknown category)", lambda i: i.op("debug_logging", True, 1, (c_char_p * 1)(b"%s%n"))),
        ("getFMUState(NULL)", lambda i: i.op("get_state", None)),
        ("setFMUState(NULL)", lambda i: i.op("set_state", None)),
        ("serializedFMUStateSize(state NULL)", lambda i: i.op("state_size", None, byref(c_size_t()))),
        ("serializeFMUState(state NULL)", lambda i: i.op("serialize", None, (fmi.BYTE * 16)(), 16)),
        ("deserializeFMUState(bytes NULL)", lambda i: i.op("deserialize", None, 16, byref(c_void_p()))),
        ("deserializeFMUState(state NULL)", lambda i: i.op("deserialize", (fmi.BYTE * 16)(), 16, None)),
    ]
    refused_keeps_trajectory(ctx, cases)
    # with holders: size NULL, bytes NULL, freeFMUState(&NULL) is a no-op
    inst = stepping_instance(fmu)
    s, holder = inst.get_fmu_state()
    inst.clear_log()
    ctx.refused(inst, inst.op("state_size", holder, None), "serializedFMUStateSize(size NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.op("serialize", holder, None, 16), "serializeFMUState(bytes NULL)")
    ctx.status(inst, inst.op("free_state", byref(c_void_p())), {OK, ERROR}, "freeFMUState(&NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.op("free_state", None), "freeFMUState(NULL)")
    ctx.status(inst, inst.free_fmu_state(holder), OK, "free the state")
    ctx.check(holder.value is None, "freeFMUState did not set the state to NULL")
    inst.free()


def refused_keeps_trajectory(ctx, cases):
    """Each (label, call(instance)) on a fresh instance in the stepping state at t = h: refused
    with a message, and the next step gives the outputs an untouched instance gives."""
    fmu = ctx.fmu
    h, out = fmu.step, fmu.float_outputs

    def fresh():
        inst, problem = fmi.drive_to(fmu, fmi.stepping(fmu))
        ctx.check(problem is None, problem)
        inst.clear_log()
        return inst

    ref = fresh()
    ref.step(h, h)
    expected = ref.get_float(out)
    ref.free()
    for what, fn in cases:
        inst = fresh()
        ctx.refused(inst, fn(inst), what)
        ctx.check(inst.step(h, h) == OK and inst.get_float(out) == expected,
                  f"{what}: the refused call changed the trajectory [{inst.dump(2)}]")
        inst.free()


@probe("null_pointers_fmi3", isolated=True)
def null_pointers_fmi3(ctx):
    """NULL for the out-pointers of fmi3DoStep, fmi3UpdateDiscreteStates and the dependency
    functions: fmi3Error with a message, nothing changed."""
    fmu = ctx.fmu
    h, out0 = fmu.step, fmu.float_outputs[0]
    b, d = byref(c_bool()), byref(c_double())
    refused_keeps_trajectory(ctx, [
        ("fmi3DoStep(eventHandlingNeeded NULL)", lambda i: i.call("fmi3DoStep", h, h, True, None, b, b, d)),
        ("fmi3DoStep(terminateSimulation NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, None, b, d)),
        ("fmi3DoStep(earlyReturn NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, b, None, d)),
        ("fmi3DoStep(lastSuccessfulTime NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, b, b, None)),
        ("fmi3GetNumberOfVariableDependencies(NULL)", lambda i: i.call("fmi3GetNumberOfVariableDependencies", out0, None)),
        ("fmi3GetVariableDependencies(arrays NULL)",
         lambda i: i.call("fmi3GetVariableDependencies", out0, None, None, None, None, 2)),
    ])
    # UpdateDiscreteStates with NULL out-pointers, in Event Mode
    for k in range(6):
        inst, _ = fmi.drive_to(fmu, "EventMode")
        inst.clear_log()
        args = [byref(c_bool()) for _ in range(5)] + [byref(c_double())]
        args[k] = None
        ctx.refused(inst, inst.call("fmi3UpdateDiscreteStates", *args), f"fmi3UpdateDiscreteStates(argument {k} NULL)")
        usable(ctx, inst, fmu.table.EVENT, 0.0, f"fmi3UpdateDiscreteStates(argument {k} NULL)")
        inst.free()


# ------------------------------------------------------------------ FMI 3.0 only
@probe("model_exchange_and_scheduled_execution", group="inst")
def model_exchange_and_scheduled_execution(ctx):
    """The plant provides Model Exchange (an instance, no error), the controller does not (NULL
    with a message), as their modelDescriptions say; Scheduled Execution: NULL with a message for
    both; a Co-Simulation instance with a NULL logger and resource path works; fmi3DoStep with
    NULL out-pointers in Instantiated is refused; fmi3FreeInstance(NULL) is ignored."""
    from . import fmi3
    fmu = ctx.fmu
    T = fmu.table
    env, records = fmi.new_environment(b"x")
    c = fmu.lib.fmi3InstantiateCoSimulation(b"x", fmu.token.encode(), None, False, True, False, False, None, 0,
                                            None, None, None)
    ctx.check(bool(c), "fmi3InstantiateCoSimulation with NULL logger and resource path returned NULL")
    if c:
        ctx.check(fmu.lib.fmi3DoStep(c, 0.0, 0.004, True, None, None, None, None) == ERROR,
                  "fmi3DoStep with NULL out-pointers in Instantiated, NULL logger")
        fmu.lib.fmi3FreeInstance(c)
    me = fmu.key in T.MODEL_EXCHANGE_MODELS
    ctx.check((fmu.md.modelExchange is not None) == me,
              f"modelDescription declares ModelExchange = {fmu.md.modelExchange is not None}, expected {me}")
    c = fmu.lib.fmi3InstantiateModelExchange(b"x", fmu.token.encode(), None, False, False, env, fmi3._LOGGER)
    if me:
        ctx.check(bool(c) and not any(s >= ERROR for _, s, _, _ in records),
                  f"fmi3InstantiateModelExchange returned {'an instance' if c else 'NULL'}, messages {records}")
        if c:
            n = c_size_t(99)
            ctx.check(fmu.lib.fmi3GetNumberOfContinuousStates(c, byref(n)) == OK and n.value == len(fmu.md.derivatives),
                      f"fmi3GetNumberOfContinuousStates of the ME instance: {n.value}, "
                      f"modelDescription has {len(fmu.md.derivatives)} derivatives")
            records.clear()
            b, last = c_bool(), c_double()
            ctx.check(fmu.lib.fmi3DoStep(c, 0.0, 0.004, True, byref(b), byref(b), byref(b), byref(last)) == ERROR
                      and any(s >= ERROR for _, s, _, _ in records),
                      f"fmi3DoStep on a Model Exchange instance: not Error with a message: {records}")
            fmu.lib.fmi3FreeInstance(c)
    else:
        ctx.check(not c, "fmi3InstantiateModelExchange returned an instance")
        ctx.check(any("Co-Simulation" in m.decode() for _, _, _, m in records),
                  f"fmi3InstantiateModelExchange: no message: {records}")
        if c:
            fmu.lib.fmi3FreeInstance(c)
    records.clear()
    c = fmu.lib.fmi3InstantiateScheduledExecution(b"x", fmu.token.encode(), None, False, False, env, fmi3._LOGGER,
                                                  None, None, None)
    ctx.check(not c, "fmi3InstantiateScheduledExecution returned an instance")
    ctx.check(any("Co-Simulation" in m.decode() for _, _, _, m in records),
              f"fmi3InstantiateScheduledExecution: no message: {records}")
    fmu.lib.fmi3FreeInstance(None)  # ignored
    ctx.check(True, "fmi3FreeInstance(NULL) survived")


@probe("values_arguments", group="main")
def values_arguments(ctx):
    """Wrong nValues, value references out of range or of another type, the independent variable,
    outputs and fixed parameters where not settable, non-finite values: fmi3Error with a message,
    nothing set (the values read back are those before the call)."""
    fmu = ctx.fmu
    T = fmu.table
    ins, outs = fmu.float_inputs, fmu.float_outputs
    ip = fmu.int_params[0]
    bad_vrs = [fmu.max_vr + 1, 2**31, 2**32 - 1]
    for state in ("Instantiated", "InitializationMode", "EventMode", "StepMode"):
        inst, problem = fmi.drive_to(fmu, state)
        ctx.check(problem is None, problem)
        before = inst.get_float(ins)
        before_i = inst.get_int([ip.valueReference])
        cases = []
        n = len(ins)
        for nv in (0, n - 1, n + 1, 2 * n, 2**40):
            cases.append((f"fmi3SetFloat64(inputs, nValues = {nv} != {n})", lambda nv=nv: inst.set_float(ins, [0.3] * n, nv)))
            cases.append((f"fmi3GetFloat64(inputs, nValues = {nv} != {n})", lambda nv=nv: inst.get_float(ins, nv)[0]))
        cases.append(("fmi3SetInt32(nValues = 2 != 1)", lambda: inst.set_int([ip.valueReference], [fmu.start(ip)], 2)))
        cases.append(("fmi3GetInt32(nValues = 0 != 1)", lambda: inst.get_int([ip.valueReference], 0)[0]))
        cases.append(("fmi3GetFloat64(nValueReferences = 2**40)",
                      lambda: inst.call("fmi3GetFloat64", fmi.uints([0]), 2**40, fmi.doubles([0.0]), 2**40)))
        for vr in bad_vrs:
            cases.append((f"fmi3SetFloat64([{ins[0]}, {vr}])", lambda vr=vr: inst.set_float([ins[0], vr], [0.3, 1.0])))
            cases.append((f"fmi3GetFloat64([{vr}])", lambda vr=vr: inst.get_float([vr])[0]))
            cases.append((f"fmi3SetInt32([{vr}])", lambda vr=vr: inst.set_int([vr], [1])))
            cases.append((f"fmi3GetInt32([{vr}])", lambda vr=vr: inst.get_int([vr])[0]))
        cases.append(("fmi3GetFloat64(an Int32 variable)", lambda: inst.get_float([ip.valueReference])[0]))
        cases.append(("fmi3SetInt32(a Float64 input)", lambda: inst.set_int([ins[0]], [1])))
        cases.append(("fmi3SetFloat64(an Int32 variable)", lambda: inst.set_float([ip.valueReference], [1.0])))
        cases.append(("fmi3GetBoolean(vr 0)", lambda: inst.call("fmi3GetBoolean", fmi.uints([0]), 1, (c_bool * 1)(), 1)))
        cases.append(("fmi3SetString(vr 0)", lambda: inst.call("fmi3SetString", fmi.uints([0]), 1, (c_char_p * 1)(b"a"), 1)))
        cases.append(("fmi3GetBinary(vr 0)", lambda: inst.call("fmi3GetBinary", fmi.uints([0]), 1, (c_size_t * 1)(), (c_void_p * 1)(), 1)))
        for v in fmu.independent:
            cases.append((f"fmi3SetFloat64(independent {v.name})", lambda v=v: inst.set_float([ins[0], v.valueReference], [0.3, 1.0])))
        cases.append(("fmi3SetFloat64(an output)", lambda: inst.set_float([ins[0], outs[0]], [0.3, 1.0])))
        for x in (NAN, INF, -INF):
            cases.append((f"fmi3SetFloat64(inputs, {x})", lambda x=x: inst.set_float(ins, [0.3] * (n - 1) + [x])))
        if T.fmi_state(state) in (T.EVENT, T.STEP) and fmu.fixed_float_params:
            p = fmu.fixed_float_params[0]
            cases.append((f"fmi3SetFloat64(fixed {p.name}) after initialisation",
                          lambda p=p: inst.set_float([ins[0], p.valueReference], [0.3, fmu.start(p)])))
            cases.append((f"fmi3SetInt32(fixed {ip.name}) after initialisation",
                          lambda: inst.set_int([ip.valueReference], [fmu.start(ip)])))
        for what, call in cases:
            inst.clear_log()
            ctx.refused(inst, call(), f"{what} in {state}")
            ctx.check(inst.get_float(ins) == before and inst.get_int([ip.valueReference]) == before_i,
                      f"{what} in {state}: a refused call changed values")
        # the independent variable can be read: the current time
        st = T.fmi_state(state)
        for v in fmu.independent:
            s, tv = inst.get_float([v.valueReference])
            ctx.check(s == OK and tv == [state_time(fmu, st)], f"fmi3GetFloat64({v.name}) in {state}: {sname(s)} {tv}")
        usable(ctx, inst, st, state_time(fmu, st), f"values probes in {state}")
        inst.free()


@probe("event_mode", group="main")
def event_mode(ctx):
    """eventModeUsed = true: Event Mode after initialisation; event instants between steps do not
    change the trajectory (no events in these models); eventModeUsed = false: fmi3EnterEventMode
    refused with a message naming eventModeUsed."""
    fmu = ctx.fmu
    h = fmu.step
    outs = fmu.float_outputs

    def run(emu, events):
        inst = fmi.new(fmu, event_mode_used=emu)
        st = inst.init()
        rows = []
        for k in range(10):
            inst.set_float(fmu.float_inputs, [0.02 * (k + 1)] * len(fmu.float_inputs))
            if events and k % 3 == 1:
                st += [inst.call("fmi3EnterEventMode"), inst.update_discrete_states()[0],
                       inst.update_discrete_states()[0], inst.call("fmi3EnterStepMode")]
            rows.append((inst.step(k * h, h), inst.get_float(outs)))
        inst.free()
        return st, rows

    st0, ref = run(False, False)
    st1, rows = run(True, True)
    ctx.check(fmi.all_ok(st0 + st1), f"statuses {st0} {st1}")
    ctx.check(rows == ref, "event instants between steps changed the trajectory")
    inst, _ = fmi.drive_to(fmu, "StepMode")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi3EnterEventMode"), "fmi3EnterEventMode with eventModeUsed = false")
    ctx.check(any("eventModeUsed" in m for m in inst.errors()), f"message {inst.dump(1)}")
    usable(ctx, inst, fmu.table.STEP, h, "fmi3EnterEventMode refused")
    inst.free()


# ------------------------------------------------------------------ serialized blobs, across versions
@probe("fmu_state_blobs", isolated=True)
def fmu_state_blobs(ctx):
    """Serialized FMU states: intact ones restore the trajectory bit for bit in another instance;
    truncated, bit-flipped, extended ones, another model's, and the other FMI version's blob of the
    same model are refused with Error, a message and no state; our blob is refused by the other
    version's binary; a state pointer of another model is refused."""
    fmu = ctx.fmu
    h = fmu.step
    outs = fmu.float_outputs
    inst, problem = fmi.drive_to(fmu, fmi.stepping(fmu))
    ctx.check(problem is None, problem)
    inst.set_float(fmu.float_inputs, [0.01 * (k + 1) for k in range(len(fmu.float_inputs))])
    for k in range(1, 6):
        inst.step(k * h, h)
    s, holder = inst.get_fmu_state()
    s, blob = inst.serialize(holder)
    ctx.status(inst, s, OK, "serialize")
    ref = [(inst.step((6 + k) * h, h), inst.get_float(outs)) for k in range(5)]
    # intact, into a fresh instance
    fresh = fmi.new(fmu)
    ds, st2 = fresh.deserialize(blob)
    ctx.status(fresh, ds, OK, "deserialize intact")
    ctx.status(fresh, fresh.set_fmu_state(st2), OK, "set the deserialized state in an Instantiated instance")
    got = [(fresh.step((6 + k) * h, h), fresh.get_float(outs)) for k in range(5)]
    ctx.check(got == ref, "the deserialized state does not continue the trajectory bit for bit")
    fresh.free_fmu_state(st2)
    fresh.free()

    def refused_blob(target, data, what):
        target.clear_log()
        ds, st = target.deserialize(data)
        if ctx.refused(target, ds, what):
            ctx.check(not st.value, f"{what}: refused but a state was returned")
        elif st.value:
            target.free_fmu_state(st)

    n = len(blob)
    lengths = sorted(set([0, 1, 3, 4, 8, 16, n // 2, n - 9, n - 8, n - 1]) | set(range(0, n, max(1, n // 40))))
    for m in lengths:
        refused_blob(inst, blob[:m], f"deserialize truncated to {m} of {n} bytes")
    refused_blob(inst, blob + b"\0", "deserialize with one byte appended")
    step = max(1, n // 150)
    for i in range(0, n, step):
        b = bytearray(blob)
        b[i] ^= 1 << (i % 8)
        refused_blob(inst, bytes(b), f"deserialize with bit {i % 8} of byte {i} flipped")
    # another model's blob, same version
    other = other_fmu(ctx)
    o, _ = fmi.drive_to(other, fmi.stepping(other))
    s, oh = o.get_fmu_state()
    s, oblob = o.serialize(oh)
    o.free_fmu_state(oh)
    refused_blob(inst, oblob, f"deserialize a {other.ident} blob")
    # the other version's blob of the same model, and ours given to it
    f2 = fmi.load(ctx.root, fmi.other_version(fmu.key))
    i2, problem = fmi.drive_to(f2, fmi.stepping(f2))
    ctx.check(problem is None, problem)
    s, h2 = i2.get_fmu_state()
    s, blob2 = i2.serialize(h2)
    ctx.status(i2, s, OK, f"serialize with the FMI {f2.version}.0 binary")
    refused_blob(inst, blob2, f"deserialize an FMI {f2.version}.0 blob of the same model with {fmu.fn('deserialize')}")
    i2.clear_log()
    ds, st3 = i2.deserialize(blob)
    ctx.refused(i2, ds, f"deserialize an FMI {fmu.version}.0 blob with {f2.fn('deserialize')}")
    # a state pointer from another instance of the other model
    inst.clear_log()
    s, oh2 = o.get_fmu_state()
    ctx.refused(inst, inst.set_fmu_state(oh2), f"setFMUState with a state of {other.ident}")
    o.free_fmu_state(oh2)
    # still usable: the kept state restores the reference
    ctx.status(inst, inst.set_fmu_state(holder), OK, "set the kept state after the refusals")
    got = [(inst.step((6 + k) * h, h), inst.get_float(outs)) for k in range(5)]
    ctx.check(got == ref, "after the refused blobs, the kept state does not reproduce the trajectory")
    inst.free_fmu_state(holder)
    i2.free_fmu_state(h2)
    for x in (inst, o, i2):
        x.free()
    ctx.info["blob_bytes"] = n


# ------------------------------------------------------------------ a state the FMU saved is one it restores
@probe("own_state_restorable", models=("ctrl",), group="main")
def own_state_restorable(ctx):
    """A state the FMU saved with getFMUState returning OK is one it restores: after absurd but
    finite inputs set before initialisation (accepted) and an initialisation that succeeds,
    getFMUState then setFMUState of that very state returns OK (found by the fuzzer: with
    computation_delay = 1 and qdot = -1e308, setFMUState returned Error "saved predictor state is
    not finite"). Since then the FMU refuses such an initialisation instead: exitInitializationMode
    returns Error naming the non-finite first command and the instance stays in Initialization
    Mode (a valid input, then exit, succeeds); that refusal, and only that one, is accepted here."""
    fmu = ctx.fmu
    vr = {n: v.valueReference for n, v in fmu.vars.items()}
    for delay in (0, 1):
        for name, x in (("qdot", -1e308), ("qdot", 1e308), ("q", 1e308), ("qdot", 1e200)):
            what = f"FMI {fmu.version}.0, computation_delay = {delay}, {name} = {x} before initialisation"
            inst = fmi.new(fmu)
            st = [inst.set_int([vr["computation_delay"]], [delay]), inst.set_float([vr[name]], [x])] + inst.init()
            if st[:-1] == [OK] * (len(st) - 1) and st[-1] == ERROR:
                st[-1] = first_command_refused(ctx, inst, delay, what, fmu.fn("exit"),
                                               lambda: inst.set_float([vr[name]], [0.0]), inst.exit)
            if fmi.all_ok(st):
                s, holder = inst.get_fmu_state()
                if s == OK:
                    inst.clear_log()
                    ctx.status(inst, inst.set_fmu_state(holder), OK,
                               f"{what}: init OK, getFMUState OK, setFMUState(that state)")
                    inst.free_fmu_state(holder)
            inst.free()


def first_command_refused(ctx, inst, delay, what, fn, fix, exit_init):
    """An exitInitializationMode refused after absurd inputs: only with computation_delay = 1, naming
    the non-finite first command; the instance is still in Initialization Mode, so a valid input and a
    second exit succeed. Returns the status of that second exit."""
    ctx.check(delay == 1 and any(fn in m and "with computation_delay = 1 the first command" in m and "NaN" in m
                                 for m in inst.errors()),
              f"{what}: {fn} refused other than for a non-finite first command: {inst.dump(2)}")
    inst.clear_log()
    if not ctx.status(inst, fix(), OK, f"{what}: set a valid input after the refused exit"):
        return ERROR
    s = exit_init()
    ctx.status(inst, s, OK, f"{what}: {fn} again after a valid input")
    return s
