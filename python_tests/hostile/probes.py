"""Hostile-caller probes for the two FMUs. Each probe is `fn(ctx)`; it records checks with
`ctx.check(...)` and never raises on a failed expectation (an exception is a probe failure too).

Registry: PROBES[name] = Probe(fn, model key, group). Probes of one group run in one subprocess
(see probe.py); risky probes (NULL pointers, threads, FMU-state blobs) get a group of their own.
"""
import math
import struct
import threading
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p, POINTER, cast

from . import fmi, table as T
from .fmi import OK, WARNING, DISCARD, ERROR, sname

NAN, INF = float("nan"), float("inf")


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
        is always a failure. On fmi2Error/fmi2Discard a logged message is required."""
        exp = {expected} if isinstance(expected, int) else set(expected)
        ok = self.check(got in exp, f"{what}: expected {'/'.join(sname(e) for e in sorted(exp))}, "
                                    f"got {sname(got)}" + (f" [log: {inst.dump(3)}]" if inst is not None else ""))
        if got not in fmi.VALID_STATUSES:
            self.check(False, f"{what}: undefined or fatal status {got}")
        return ok

    def refused(self, inst, got, what, allow_discard=False):
        """fmi2Error (or fmi2Discard if allowed) with a message logged since the last clear_log()."""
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


def probe(name, models=("plant", "ctrl"), isolated=False, group=None):
    def deco(fn):
        for m in models:
            full = f"{m}.{name}"
            g = f"{m}.{name}" if isolated else f"{m}.{group or 'main'}"
            PROBES[full] = Probe(fn, m, g)
        return fn
    return deco


# ------------------------------------------------------------------ helpers
def track_time(inst):
    """(status, time) from fmi2GetRealStatus(fmi2LastSuccessfulTime)."""
    return inst.real_status(fmi.LAST_SUCCESSFUL_TIME)


def usable(ctx, inst, state, t, what):
    """The legal next call(s) of `state` succeed: the instance was left usable. `t` = instance time."""
    fmu, h = inst.fmu, inst.fmu.step
    out = fmu.real_outputs
    if state in (T.INST, "AfterReset"):
        st = inst.init()
        st.append(inst.step(0.0, h))
    elif state == T.INIT:
        st = [inst.exit(), inst.step(0.0, h)]
    elif state == T.COMPLETE:
        st = [inst.step(t, h)]
    elif state == T.TERMINATED:
        st = [inst.get_real(out)[0], inst.reset()] + inst.init() + [inst.step(0.0, h)]
    elif state == T.ERROR:
        st = [inst.reset()] + inst.init() + [inst.step(0.0, h)]
    else:
        raise ValueError(state)
    return ctx.check(all(s == OK for s in st), f"{what}: instance not usable afterwards in state {state}: "
                                               f"legal next calls gave {[sname(s) for s in st]} [log: {inst.dump(3)}]")


def state_time(state, h):
    return {T.COMPLETE: h, T.TERMINATED: h, T.ERROR: h}.get(state, 0.0)


# ------------------------------------------------------------------ calls with valid arguments
def call_valid(inst, fn, t):
    """Call `fn` with valid arguments. Returns (status, extra dict)."""
    fmu, h = inst.fmu, inst.fmu.step
    out0 = fmu.real_outputs[0]
    in0 = fmu.real_inputs[0]
    ip = fmu.int_params[0]
    extra = {}
    if fn == "fmi2SetDebugLogging":
        return inst.call(fn, 1, 0, None), extra
    if fn == "fmi2FreeInstance":
        raise ValueError
    if fn == "fmi2SetupExperiment":
        return inst.setup(0.0), extra
    if fn in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
              "fmi2CancelStep"):
        return inst.call(fn), extra
    if fn == "fmi2GetReal":
        s, v = inst.get_real([out0])
        extra["value"] = v[0]
        return s, extra
    if fn == "fmi2GetInteger":
        s, v = inst.get_int([ip.valueReference])
        extra["value"] = v[0]
        return s, extra
    if fn in ("fmi2GetBoolean", "fmi2GetString", "fmi2SetBoolean", "fmi2SetString", "fmi2SetInteger"):
        return inst.call(fn, None, 0, None), extra
    if fn == "fmi2SetReal":
        return inst.set_real([in0], [0.1]), extra
    if fn == "fmi2GetFMUstate":
        s, holder = inst.get_fmu_state()
        if s == OK and holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi2SetFMUstate":
        if inst.fmu.can_get_set_state:
            s0, holder = inst.get_fmu_state()
            s = inst.call(fn, holder)
            if holder.value:
                inst.free_fmu_state(holder)
            return s, extra
        return inst.call(fn, None), extra
    if fn == "fmi2FreeFMUstate":
        holder = c_void_p()
        if inst.fmu.can_get_set_state:
            inst.get_fmu_state(holder)
        return inst.call(fn, byref(holder)), extra
    if fn in ("fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate"):
        holder = c_void_p()
        if inst.fmu.can_get_set_state:
            inst.get_fmu_state(holder)
        size = c_size_t(0)
        s = inst.call("fmi2SerializedFMUstateSize", holder, byref(size))
        if fn == "fmi2SerializeFMUstate":
            buf = (fmi.ctypes_char * max(size.value, 16))()
            s = inst.call(fn, holder, buf, size.value if s == OK else 16)
        if holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi2DeSerializeFMUstate":
        blob = b"\0" * 16
        if inst.fmu.can_get_set_state and inst.fmu.can_serialize:
            s0, holder = inst.get_fmu_state()
            s1, blob = inst.serialize(holder)
            inst.free_fmu_state(holder)
            blob = blob or b"\0" * 16
        s, holder = inst.deserialize(blob)
        if s == OK and holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi2GetDirectionalDerivative":
        dv = fmi.doubles([1.0])
        res = fmi.doubles([0.0])
        return inst.call(fn, fmi.uints([out0]), 1, fmi.uints([in0]), 1, dv, res), extra
    if fn == "fmi2SetRealInputDerivatives":
        return inst.call(fn, fmi.uints([in0]), 1, fmi.ints([1]), fmi.doubles([0.0])), extra
    if fn == "fmi2GetRealOutputDerivatives":
        res = fmi.doubles([0.0])
        return inst.call(fn, fmi.uints([out0]), 1, fmi.ints([1]), res), extra
    if fn == "fmi2DoStep":
        return inst.step(t, h), extra
    if fn == "fmi2GetStatus":
        s, v = inst.status_status(fmi.DO_STEP_STATUS)
        return s, extra
    if fn == "fmi2GetRealStatus":
        s, v = inst.real_status(fmi.LAST_SUCCESSFUL_TIME)
        extra["value"] = v
        return s, extra
    if fn == "fmi2GetIntegerStatus":
        v = c_int(0)
        return inst.call(fn, fmi.DO_STEP_STATUS, byref(v)), extra
    if fn == "fmi2GetBooleanStatus":
        s, v = inst.bool_status(fmi.TERMINATED_KIND)
        extra["value"] = v
        return s, extra
    if fn == "fmi2GetStringStatus":
        v = c_char_p()
        return inst.call(fn, fmi.PENDING_STATUS, byref(v)), extra
    raise ValueError(fn)


def capability_refusal(fmu, fn):
    """Functions this FMU refuses whatever the state, because of a capability flag."""
    if fn in ("fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate"):
        return not fmu.can_get_set_state
    if fn in ("fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate"):
        return not (fmu.can_get_set_state and fmu.can_serialize)
    if fn == "fmi2GetDirectionalDerivative":
        return not fmu.md.coSimulation.providesDirectionalDerivative
    if fn == "fmi2SetRealInputDerivatives":
        return not fmu.md.coSimulation.canInterpolateInputs
    if fn == "fmi2GetRealOutputDerivatives":
        return not (fmu.md.coSimulation.maxOutputDerivativeOrder or 0)
    if fn == "fmi2CancelStep":
        return True
    return False


# Status functions whose kind cannot be answered (no asynchronous step): fmi2Discard per the standard
# ("if a status is required which cannot be retrieved by the slave it returns fmi2Discard"), or Error.
UNANSWERABLE = {"fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetStringStatus"}

MATRIX_FUNCTIONS = [f for f in fmi.COMPONENT_FUNCTIONS if f != "fmi2FreeInstance"]


def state_matrix(state):
    def run(ctx):
        fmu = ctx.fmu
        st = T.fmi_state(state)
        n_legal = n_illegal = 0
        for fn in MATRIX_FUNCTIONS:
            inst, problem = fmi.drive_to(fmu, state)
            if problem:
                ctx.check(False, f"cannot reach {state}: {problem}")
                inst.free()
                return
            t = state_time(st, fmu.step)
            inst.clear_log()
            what = f"{fn} in state {state}"
            legal = T.legal(fn, state)
            status, extra = call_valid(inst, fn, t)
            new_state = st
            if not legal:
                n_illegal += 1
                ctx.refused(inst, status, what + " (illegal call sequence)")
                if status == ERROR:
                    usable(ctx, inst, st, t, what)
            else:
                n_legal += 1
                if capability_refusal(fmu, fn):
                    if ctx.refused(inst, status, what + " (capability flag false)"):
                        usable(ctx, inst, st, t, what)
                elif fn in UNANSWERABLE:
                    ctx.refused(inst, status, what + " (nothing to report)", allow_discard=True)
                    usable(ctx, inst, st, t, what)
                elif fn == "fmi2GetReal" and st == T.ERROR:
                    # footnote 7: allowed, values for debugging only
                    ctx.status(inst, status, {OK, ERROR}, what)
                    if status == OK:
                        ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                else:
                    if ctx.status(inst, status, OK, what + " (legal)"):
                        if fn == "fmi2GetRealStatus":
                            ctx.check(extra["value"] == t, f"{what}: fmi2LastSuccessfulTime = {extra['value']}, "
                                                           f"expected {t}")
                        if fn == "fmi2GetBooleanStatus":
                            ctx.check(extra["value"] == 0, f"{what}: fmi2Terminated = {extra['value']}, expected false")
                        if fn == "fmi2GetReal":
                            ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                        new_state = T.TRANSITION.get(fn) or st
                        if fn == "fmi2DoStep":
                            t += fmu.step
                        if fn == "fmi2Reset":
                            t = 0.0
                        usable(ctx, inst, new_state, t, what + " then")
            inst.free()
        ctx.info["legal"] = n_legal
        ctx.info["illegal"] = n_illegal
    return run


for _s in fmi.STATES:
    probe(f"state_matrix.{_s}", group="matrix")(state_matrix(_s))


@probe("free_without_terminate_in_every_state")
def free_in_every_state(ctx):
    for state in fmi.STATES:
        inst, problem = fmi.drive_to(ctx.fmu, state)
        ctx.check(problem is None, f"{state}: {problem}")
        inst.free()  # must not crash; nothing to check but survival
    # and a fresh instance still works afterwards
    inst = fmi.Instance(ctx.fmu)
    ctx.check(inst.init() == [OK] * 3 and inst.step(0.0, ctx.fmu.step) == OK, "instance after frees not usable")
    inst.free()


@probe("version_and_platform")
def version_and_platform(ctx):
    lib = ctx.fmu.lib
    ctx.check(lib.fmi2GetVersion() == b"2.0", f"fmi2GetVersion = {lib.fmi2GetVersion()!r}")
    ctx.check(lib.fmi2GetTypesPlatform() == b"default", f"fmi2GetTypesPlatform = {lib.fmi2GetTypesPlatform()!r}")


# ------------------------------------------------------------------ non-finite and huge values
def read_back(inst, v):
    if v.type == "Integer":
        s, vals = inst.get_int([v.valueReference])
    else:
        s, vals = inst.get_real([v.valueReference])
    return s, vals[0]


def set_one(inst, v, value):
    if v.type == "Integer":
        return inst.set_int([v.valueReference], [value])
    return inst.set_real([v.valueReference], [value])


def bad_param_probe(where):
    def run(ctx):
        fmu = ctx.fmu
        for v in fmu.real_params:  # fixed and tunable: before the end of initialisation alike
            for value in (NAN, INF, -INF):
                inst = fmi.Instance(fmu)
                if where == "init":
                    inst.setup(0.0)
                    inst.enter()
                inst.clear_log()
                what = f"set {v.name} = {value} in {where}"
                s = inst.set_real([v.valueReference], [value])
                ctx.refused(inst, s, what)
                if where != "init":
                    inst.setup(0.0)
                    inst.enter()
                s2, back = read_back(inst, v)
                ctx.check(s2 == OK and back == fmu.start(v), f"{what}: refused value not kept out: read {sname(s2)} {back}")
                s3 = inst.exit()
                ctx.check(s3 == OK and inst.step(0.0, fmu.step) == OK, f"{what}: then exit/step failed [{inst.dump(2)}]")
                inst.free()
            for value in (1e308, -1e308):
                inst = fmi.Instance(fmu)
                if where == "init":
                    inst.setup(0.0)
                    inst.enter()
                what = f"set {v.name} = {value} in {where}"
                s = inst.set_real([v.valueReference], [value])
                ctx.status(inst, s, {OK, ERROR}, what)
                if where != "init":
                    inst.setup(0.0)
                    inst.enter()
                inst.clear_log()
                s3 = inst.exit()
                ctx.status(inst, s3, {OK, ERROR}, what + ": exit")
                if s3 == ERROR:
                    ctx.refused(inst, s3, what + ": exit")
                    # the instance stays in initialization mode: a valid value then exit works
                    if fmu.start(v) is not None:
                        s4 = inst.set_real([v.valueReference], [fmu.start(v)])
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
                        s6, vals = inst.get_real(fmu.real_outputs)
                        ctx.status(inst, s6, {OK, ERROR}, what + ": getReal outputs")
                        if s6 == OK:
                            ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN {vals}")
                inst.free()
        for v in fmu.int_params:
            for value in (2**31 - 1, -2**31, -1, 1000000):
                inst = fmi.Instance(fmu)
                what = f"set {v.name} = {value} in {where}"
                if where == "init":
                    inst.setup(0.0)
                    inst.enter()
                s = inst.set_int([v.valueReference], [value])
                ctx.status(inst, s, {OK, ERROR}, what)
                if where != "init":
                    inst.setup(0.0)
                    inst.enter()
                inst.clear_log()
                s3 = inst.exit()
                ctx.status(inst, s3, {OK, ERROR}, what + ": exit")
                if s3 == ERROR:
                    ctx.refused(inst, s3, what + ": exit")
                else:
                    s5 = inst.step(0.0, fmu.step)
                    ctx.status(inst, s5, {OK, WARNING, ERROR}, what + ": doStep")
                    s6, vals = inst.get_real(fmu.real_outputs)
                    if s6 == OK:
                        ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN {vals}")
                inst.free()
    return run


probe("bad_parameters_before_init", group="values")(bad_param_probe("instantiated"))
probe("bad_parameters_in_init", group="values")(bad_param_probe("init"))


@probe("nonfinite_inputs_every_state", group="values")
def nonfinite_inputs(ctx):
    fmu = ctx.fmu
    for state in ("Instantiated", "InitializationMode", "StepComplete"):
        for vr in fmu.real_inputs:
            v = fmu.by_vr[vr]
            for value in (NAN, INF, -INF):
                inst, problem = fmi.drive_to(fmu, state)
                t = state_time(state, fmu.step)
                inst.clear_log()
                what = f"set input {v.name} = {value} in {state}"
                ctx.refused(inst, inst.set_real([vr], [value]), what)
                if state != "Instantiated":
                    s, back = read_back(inst, v)
                    ctx.check(s == OK and back == fmu.start(v), f"{what}: value changed to {back}")
                usable(ctx, inst, state, t, what)
                s, vals = inst.get_real(fmu.real_outputs)
                ctx.check(s == OK and all(math.isfinite(x) for x in vals), f"{what}: outputs afterwards {sname(s)} {vals}")
                inst.free()


@probe("huge_inputs_after_init", group="values")
def huge_inputs(ctx):
    fmu = ctx.fmu
    for vr in fmu.real_inputs:
        v = fmu.by_vr[vr]
        for value in (1e308, -1e308, 1e300, 1e30, -1e30):
            inst, _ = fmi.drive_to(fmu, "StepComplete")
            what = f"input {v.name} = {value}"
            t = fmu.step
            ctx.status(inst, inst.set_real([vr], [value]), OK, what + ": set (finite)")
            for k in range(5):
                inst.clear_log()
                s = inst.step(t, fmu.step)
                if s == ERROR:
                    ctx.refused(inst, s, what + ": doStep")
                    # now in Error: reset recovers
                    ctx.check(inst.reset() == OK and inst.init() == [OK] * 3 and inst.step(0.0, fmu.step) == OK,
                              f"{what}: reset after failed step did not recover [{inst.dump(2)}]")
                    break
                ctx.status(inst, s, {OK, WARNING}, what + ": doStep")
                t += fmu.step
                s2, vals = inst.get_real(fmu.real_outputs)
                ctx.status(inst, s2, {OK, ERROR}, what + ": getReal")
                if s2 == OK:
                    ctx.check(not any(math.isnan(x) for x in vals), f"{what}: OK outputs with NaN {vals}")
                else:
                    ctx.refused(inst, s2, what + ": getReal")
            inst.free()


@probe("setup_experiment_bad_times", group="values")
def setup_bad(ctx):
    fmu = ctx.fmu
    cases = [(NAN, None), (INF, None), (-INF, None), (0.0, NAN), (0.0, INF), (1.0, 0.5), (0.0, -1.0), (1e308, None)]
    for start, stop in cases:
        inst = fmi.Instance(fmu)
        inst.clear_log()
        s = inst.setup(start, stop)
        what = f"fmi2SetupExperiment(start={start}, stop={stop})"
        if math.isfinite(start) and (stop is None or (math.isfinite(stop) and stop >= start)):
            ctx.status(inst, s, {OK, ERROR}, what)
        else:
            ctx.refused(inst, s, what)
        ctx.check(inst.setup(0.0) == OK and inst.enter() == OK and inst.exit() == OK and inst.step(0.0, fmu.step) == OK,
                  f"{what}: a valid setup afterwards did not work [{inst.dump(2)}]")
        inst.free()
    # tolerance NaN (tolDefined): the FMU may ignore the tolerance; it must not crash
    inst = fmi.Instance(fmu)
    s = inst.setup(0.0, None, tol=NAN)
    ctx.status(inst, s, {OK, WARNING, ERROR}, "tolerance NaN")
    inst.free()
    # non-zero start time: doStep must use it
    inst = fmi.Instance(fmu)
    ctx.check(inst.init(start=100.0) == [OK] * 3, "start 100")
    ctx.refused(inst, inst.step(0.0, fmu.step), "doStep at 0 after start 100")
    ctx.status(inst, inst.step(100.0, fmu.step), OK, "doStep at start time 100")
    s, t = track_time(inst)
    ctx.check(s == OK and t == 100.0 + fmu.step, f"lastSuccessfulTime {t}")
    inst.free()


# ------------------------------------------------------------------ doStep arguments
@probe("do_step_bad_arguments", group="steps")
def do_step_bad(ctx):
    fmu = ctx.fmu
    h = fmu.step
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    t = h
    cases = [("h<0", t, -h), ("h=0", t, 0.0), ("h=-0.0", t, -0.0), ("h=nan", t, NAN), ("h=inf", t, INF),
             ("h=-inf", t, -INF), ("t ahead", t + 1.0, h), ("t behind", t - h, h), ("t far behind", -1e9, h),
             ("t=nan", NAN, h), ("t=inf", INF, h), ("t=-inf", -INF, h), ("t ahead by 10h", t + 10 * h, h)]
    for label, tt, hh in cases:
        inst.clear_log()
        s = inst.step(tt, hh)
        ctx.refused(inst, s, f"doStep {label} (t={tt}, h={hh})")
        s2, lt = track_time(inst)
        ctx.check(s2 == OK and lt == t, f"doStep {label}: lastSuccessfulTime {sname(s2)} {lt}, expected {t}")
        ctx.check(inst.step(t, h) == OK, f"doStep {label}: the next legal doStep failed [{inst.dump(2)}]")
        t += h
    inst.free()


@probe("do_step_beyond_stop_time", group="steps")
def beyond_stop(ctx):
    fmu = ctx.fmu
    h = fmu.step
    inst = fmi.Instance(fmu)
    ctx.check(inst.init(0.0, stop=2 * h) == [OK] * 3, "init with stopTime")
    ctx.status(inst, inst.step(0.0, h), OK, "step 1")
    inst.clear_log()
    ctx.refused(inst, inst.step(h, 5 * h), "step past stopTime")
    ctx.status(inst, inst.step(h, h), OK, "step to stopTime")
    inst.free()


def plant_reference(fmu, u, n, h):
    inst = fmi.Instance(fmu)
    inst.init()
    inst.set_real([fmu.vars["u"].valueReference], [u])
    t = 0.0
    for k in range(n):
        assert inst.step(k * h, h) == OK, inst.dump()
    s, vals = inst.get_real(fmu.real_outputs)
    inst.free()
    return vals


@probe("five_second_step", group="steps")
def five_second_step(ctx):
    fmu = ctx.fmu
    if fmu.key == "plant":
        for u in (0.0, 0.5, -2.0):
            inst = fmi.Instance(fmu)
            inst.init()
            inst.set_real([fmu.vars["u"].valueReference], [u])
            inst.clear_log()
            s = inst.step(0.0, 5.0)
            if s == ERROR:
                ctx.refused(inst, s, f"plant 5 s step u={u}")
            elif ctx.status(inst, s, {OK, WARNING}, f"plant 5 s step u={u}"):
                _, big = inst.get_real(fmu.real_outputs)
                small = plant_reference(fmu, u, 1250, 0.004)
                names = [fmu.by_vr[v].name for v in fmu.real_outputs]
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
        inst, _ = fmi.drive_to(fmu, "StepComplete")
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
        s, vals = inst.get_real(fmu.real_outputs)
        ctx.check(s == OK and all(math.isfinite(x) for x in vals), f"controller outputs after 5 s steps {sname(s)} {vals}")
        s, lt = track_time(inst)
        ctx.check(lt == t, f"lastSuccessfulTime {lt} expected {t}")
        inst.free()


@probe("many_tiny_steps", group="steps")
def many_tiny_steps(ctx):
    fmu = ctx.fmu
    if fmu.key == "plant":
        n, h = 20000, 2e-6  # 0.04 s
        inst = fmi.Instance(fmu)
        inst.init()
        inst.set_real([fmu.vars["u"].valueReference], [0.5])
        statuses = set()
        for k in range(n):
            statuses.add(inst.step(k * h, h))
        ctx.check(statuses == {OK}, f"tiny steps statuses {statuses}")
        _, tiny = inst.get_real(fmu.real_outputs)
        ref = plant_reference(fmu, 0.5, 10, 0.004)
        names = [fmu.by_vr[v].name for v in fmu.real_outputs]
        for name, a, b in zip(names, tiny, ref):
            scale = 1e-3 if name == "z" else max(1.0, abs(b))
            ctx.check(abs(a - b) <= 1e-7 * scale, f"{n} steps of {h}: {name} = {a!r}, 10 x 4 ms gives {b!r}")
        # accumulated time (t += h), as a naive master does
        inst2 = fmi.Instance(fmu)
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
    inst = fmi.Instance(fmu)
    inst.init()
    vq, vqd = fmu.vars["q"].valueReference, fmu.vars["qdot"].valueReference
    inst.set_real([vq, vqd], list(inputs))
    k = 0
    statuses = set()
    t0 = 0.0
    for h, n in schedule:
        for j in range(n):
            statuses.add(inst.step(t0 + j * h, h))
        t0 += n * h
    s, vals = inst.get_real(fmu.real_outputs)
    inst.free()
    return vals, statuses


# ------------------------------------------------------------------ value references
@probe("value_references", group="vrs")
def value_references(ctx):
    fmu = ctx.fmu
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    n = fmu.n_vr
    out0, in0 = fmu.real_outputs[0], fmu.real_inputs[0]
    ip = fmu.int_params[0].valueReference
    for bad in (n, n + 1, 2**31 - 1, 2**31, 2**32 - 1):
        for fn in ("fmi2GetReal", "fmi2GetInteger", "fmi2SetReal", "fmi2SetInteger"):
            inst.clear_log()
            sentinel = -4242.5 if "Real" in fn else -4242
            vals = fmi.doubles([sentinel]) if "Real" in fn else fmi.ints([sentinel])
            s = inst.call(fn, fmi.uints([bad]), 1, vals)
            ctx.refused(inst, s, f"{fn} vr={bad}")
            if fn.startswith("fmi2Get"):
                ctx.check(vals[0] == sentinel, f"{fn} vr={bad}: refused but wrote {vals[0]} to the buffer")
        # mixed valid and invalid
        inst.clear_log()
        s = inst.call("fmi2GetReal", fmi.uints([out0, bad]), 2, fmi.doubles([0, 0]))
        ctx.refused(inst, s, f"fmi2GetReal [valid, {bad}]")
        inst.clear_log()
        s = inst.set_real([in0, bad], [0.25, 0.5])
        ctx.refused(inst, s, f"fmi2SetReal [valid, {bad}]")
    # duplicates
    s, vals = inst.get_real([out0, out0, out0])
    ctx.check(s == OK and vals[0] == vals[1] == vals[2], f"get duplicate vr: {sname(s)} {vals}")
    s, vals = inst.get_int([ip, ip])
    ctx.check(s == OK and vals[0] == vals[1], f"getInteger duplicate vr: {sname(s)} {vals}")
    s = inst.set_real([in0, in0], [1.0, 2.0])
    ctx.status(inst, s, OK, "set duplicate vr")
    s, vals = inst.get_real([in0])
    ctx.check(vals[0] == 2.0, f"set duplicate vr [1.0, 2.0]: reads {vals[0]}, expected the last (2.0)")
    ctx.check(inst.set_real([in0], [0.0]) == OK, "reset input")
    # nvr = 0 with NULL pointers: OK
    for fn in ("fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
               "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"):
        inst.clear_log()
        ctx.status(inst, inst.call(fn, None, 0, None), OK, f"{fn} nvr=0 NULL pointers")
    # NULL with nvr > 0: error (no crash)
    for fn in ("fmi2GetReal", "fmi2GetInteger", "fmi2SetReal", "fmi2SetInteger"):
        buf = fmi.doubles([0.0]) if "Real" in fn else fmi.ints([0])
        vr = out0 if fn == "fmi2GetReal" else (in0 if fn == "fmi2SetReal" else ip)
        inst.clear_log()
        ctx.refused(inst, inst.call(fn, None, 1, buf), f"{fn} vr=NULL nvr=1")
        inst.clear_log()
        ctx.refused(inst, inst.call(fn, fmi.uints([vr]), 1, None), f"{fn} value=NULL nvr=1")
        inst.clear_log()
        ctx.refused(inst, inst.call(fn, None, 1, None), f"{fn} both NULL nvr=1")
    # wrong type
    inst.clear_log()
    ctx.refused(inst, inst.get_int([out0])[0], "fmi2GetInteger on a Real output")
    inst.clear_log()
    ctx.refused(inst, inst.get_real([ip])[0], "fmi2GetReal on an Integer parameter")
    inst.clear_log()
    ctx.refused(inst, inst.set_int([in0], [1]), "fmi2SetInteger on a Real input")
    # Boolean/String: no such variables -> error with nvr > 0, for any vr, valid pointers
    for fn in ("fmi2GetBoolean", "fmi2SetBoolean"):
        for vr in (0, in0, 2**32 - 1):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, fmi.uints([vr]), 1, fmi.ints([1])), f"{fn} vr={vr}")
    for fn in ("fmi2GetString", "fmi2SetString"):
        arr = (c_char_p * 1)(b"abc")
        inst.clear_log()
        ctx.refused(inst, inst.call(fn, fmi.uints([0]), 1, arr), f"{fn} vr=0")
    ctx.check(inst.step(fmu.step, fmu.step) == OK, f"instance not usable after the vr probes [{inst.dump(2)}]")
    inst.free()


@probe("huge_nvr", isolated=True)
def huge_nvr(ctx):
    fmu = ctx.fmu
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    for fn in ("fmi2GetReal", "fmi2GetInteger", "fmi2SetReal", "fmi2SetInteger", "fmi2GetBoolean",
               "fmi2SetBoolean", "fmi2GetString", "fmi2SetString"):
        for nvr in (2**64 - 1, 2**63, 2**32):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, None, nvr, None), f"{fn} NULL pointers nvr={nvr}")
    ctx.check(inst.step(fmu.step, fmu.step) == OK, "usable afterwards")
    inst.free()


@probe("fixed_parameters_and_outputs", group="vrs")
def fixed_and_outputs(ctx):
    fmu = ctx.fmu
    for state in ("StepComplete", "Terminated", "Error"):
        inst, _ = fmi.drive_to(fmu, state)
        for v in fmu.params:
            if T.settable(v, state):  # tunable in StepComplete: see tunable_every_state
                continue
            start = fmu.start(v)
            other = (start + 1) if v.type == "Integer" else (fmu.tuned(v, 1.25) if v in fmu.tunable else start * 1.5 + 0.1)
            inst.clear_log()
            ctx.refused(inst, set_one(inst, v, other), f"set {v.variability} parameter {v.name} in {state}")
            s, back = read_back(inst, v)
            ctx.check(s == OK and back == start, f"{v.name} after refused set in {state}: {sname(s)} {back}")
        inst.free()
    for state in ("Instantiated", "InitializationMode", "StepComplete", "Terminated", "Error"):
        for vr in fmu.real_outputs:
            inst, _ = fmi.drive_to(fmu, state)
            inst.clear_log()
            ctx.refused(inst, inst.set_real([vr], [0.5]), f"set output {fmu.by_vr[vr].name} in {state}")
            if state in ("StepComplete",):
                s, vals = inst.get_real([vr])
                ctx.check(s == OK and vals[0] != 0.5, f"output {fmu.by_vr[vr].name} took the refused value")
            usable(ctx, inst, state if state != "Error" else T.ERROR, state_time(state, fmu.step),
                   f"set output in {state}")
            inst.free()


# ------------------------------------------------------------------ lifecycle
@probe("terminate_paths", group="life")
def terminate_paths(ctx):
    fmu = ctx.fmu
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    ctx.check(inst.bool_status(fmi.TERMINATED_KIND) == (OK, 0), f"fmi2Terminated before terminate: {inst.bool_status()}")
    ctx.status(inst, inst.terminate(), OK, "terminate")
    inst.clear_log()
    ctx.refused(inst, inst.step(fmu.step, fmu.step), "doStep after terminate")
    inst.clear_log()
    ctx.refused(inst, inst.terminate(), "terminate twice")
    ctx.check(inst.bool_status(fmi.TERMINATED_KIND) == (OK, 0), f"fmi2Terminated after terminate: {inst.bool_status()}")
    s, lt = track_time(inst)
    ctx.check(s == OK and lt == fmu.step, f"lastSuccessfulTime after terminate {sname(s)} {lt}")
    s, vals = inst.get_real(fmu.real_outputs)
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
        inst = fmi.Instance(fmu, name=name)
    st = inst.init(start)
    assert st == [OK] * 3, (st, inst.dump())
    rows = []
    h = fmu.step
    for k in range(n):
        inst.set_real(fmu.real_inputs, [x * (1 + 0.01 * k) for x in inputs])
        s = inst.step(start + k * h, h)
        assert s in (OK, WARNING), (s, inst.dump())
        s, vals = inst.get_real(fmu.real_outputs)
        rows.append(tuple(struct.pack("<d", v) for v in vals))
    if own:
        inst.free()
    return rows


def demo_inputs(fmu, scale=1.0):
    return [0.3 * scale * (i + 1) * (0.1 if fmu.key == "ctrl" else 1.0) for i in range(len(fmu.real_inputs))]


@probe("reset_reinitialise_bitwise", group="life")
def reset_bitwise(ctx):
    fmu = ctx.fmu
    ref = run_fresh(fmu, demo_inputs(fmu), 50)
    for state in fmi.STATES:
        inst, problem = fmi.drive_to(fmu, state)
        # change a parameter too, before the reset, where possible
        if state in ("Instantiated", "InitializationMode", "AfterReset"):
            p = fmu.fixed_real_params[0]
            inst.set_real([p.valueReference], [fmu.start(p) * 1.1])
        inst.set_real(fmu.real_inputs, [0.7] * len(fmu.real_inputs))
        ctx.status(inst, inst.reset(), OK, f"reset in {state}")
        # parameters back to their start values
        inst.setup(0.0)
        inst.enter()
        for p in fmu.params:
            s, back = read_back(inst, p)
            ctx.check(s == OK and back == fmu.start(p), f"after reset in {state}: {p.name} = {back}, start {fmu.start(p)}")
        for vr in fmu.real_inputs:
            s, back = inst.get_real([vr])
            ctx.check(s == OK and back[0] == fmu.start(fmu.by_vr[vr]), f"after reset in {state}: input {vr} = {back}")
        inst.reset()
        rows = run_fresh(fmu, demo_inputs(fmu), 50, inst=inst)
        ctx.check(rows == ref, f"reset in {state} then re-initialise: outputs differ from a fresh instance "
                               f"(first difference at step {next(i for i, (a, b) in enumerate(zip(rows, ref)) if a != b) if rows != ref else -1})")
        inst.free()
    # reset twice in a row, and with a non-zero start time afterwards
    inst = fmi.Instance(fmu)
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
    a = fmi.Instance(fmu, name=b"a")
    b = fmi.Instance(fmu, name=b"b")
    a.init()
    b.init()
    h = fmu.step
    rows_a, rows_b = [], []
    for k in range(n):
        a.set_real(fmu.real_inputs, [x * (1 + 0.01 * k) for x in ia])
        b.set_real(fmu.real_inputs, [x * (1 + 0.01 * k) for x in ib])
        sa = a.step(k * h, h)
        sb = b.step(k * h, h)
        ctx.check(sa in (OK, WARNING) and sb in (OK, WARNING), f"step {k}: {sa} {sb}")
        rows_b.append(tuple(struct.pack("<d", v) for v in b.get_real(fmu.real_outputs)[1]))
        rows_a.append(tuple(struct.pack("<d", v) for v in a.get_real(fmu.real_outputs)[1]))
    ctx.check(rows_a == ref_a, "interleaved instance a differs from its solo run")
    ctx.check(rows_b == ref_b, "interleaved instance b differs from its solo run")
    a.free()
    b.free()
    # a neighbour under attack (errors, NaN, bad steps, Error state, reset, free) does not disturb a
    a = fmi.Instance(fmu, name=b"a")
    a.init()
    rows_a = []
    b = fmi.Instance(fmu, name=b"victim")
    b.init()
    for k in range(n):
        a.set_real(fmu.real_inputs, [x * (1 + 0.01 * k) for x in ia])
        # hostile calls on b
        b.set_real(fmu.real_inputs, [NAN] * len(fmu.real_inputs))
        b.set_real([2**32 - 1], [1.0])
        b.step(-1.0, NAN)
        if k % 10 == 3:
            fmi.failing_step(b, track_time(b)[1], h)
        if k % 10 == 5:
            b.reset()
            b.init()
        if k % 25 == 7:
            b.free()
            b = fmi.Instance(fmu, name=b"victim")
            b.init()
        s = a.step(k * h, h)
        ctx.check(s in (OK, WARNING), f"a step {k} {s}")
        rows_a.append(tuple(struct.pack("<d", v) for v in a.get_real(fmu.real_outputs)[1]))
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
            inst = fmi.Instance(fmu, name=f"thread{i}".encode())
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
    fmu = ctx.fmu
    other = fmi.Fmu(ctx.root, "ctrl" if fmu.key == "plant" else "plant")
    cases = [
        ("wrong GUID", dict(guid=b"{00000000-0000-0000-0000-000000000000}"), True),
        ("other FMU's GUID", dict(guid=other.guid.encode()), True),
        ("GUID without braces", dict(guid=fmu.guid.strip("{}").encode()), True),
        ("GUID with trailing space", dict(guid=fmu.guid.encode() + b" "), True),
        ("empty GUID", dict(guid=b""), True),
        ("non-UTF-8 GUID", dict(guid=b"\xff\xfe\x80"), True),
        ("NULL GUID", dict(guid=None, _null_guid=True), True),
        ("NULL instance name", dict(name=None), True),
        # The plant provides Model Exchange too; the controller is Co-Simulation only.
        ("fmuType = ModelExchange (0)", dict(fmu_type=0), fmu.key != "plant"),
        ("fmuType = 2", dict(fmu_type=2), True),
        ("fmuType = -1", dict(fmu_type=-1), True),
    ]
    for label, kw, expect_null in cases:
        null_guid = kw.pop("_null_guid", False)
        if null_guid:
            inst = fmi.Instance.__new__(fmi.Instance)
            inst.fmu, inst.lib = fmu, fmu.lib
            inst.cb, inst.env, inst.records = fmi.make_callbacks()
            inst.c = fmu.lib.fmi2Instantiate(b"x", 1, None, None, byref(inst.cb), 0, 0)
            inst.freed = False
        else:
            inst = fmi.Instance(fmu, **kw)
        if not expect_null:
            ctx.check(bool(inst.c) and not inst.errors(), f"fmi2Instantiate with {label}: refused {inst.errors()}")
        else:
            ctx.check(not inst.c, f"fmi2Instantiate with {label} returned an instance")
            ctx.check(len(inst.errors()) >= 1, f"fmi2Instantiate with {label}: no error message logged")
        if inst.c:
            inst.free()
    # NULL callbacks struct: NULL, no crash
    c = fmu.lib.fmi2Instantiate(b"x", 1, fmu.guid.encode(), None, None, 0, 0)
    ctx.check(not c, "fmi2Instantiate with functions = NULL returned an instance")
    # NULL / odd resource location and visible / loggingOn values: accepted (unused)
    for res in (None, b"", b"not a uri"):
        inst = fmi.Instance(fmu, resource=res)
        ctx.check(bool(inst.c) or len(inst.errors()) >= 1, f"resource {res!r}: NULL without a message")
        if inst.c:
            ctx.check(inst.init() == [OK] * 3, f"resource {res!r}: init")
            inst.free()
    inst = fmi.Instance(fmu, logging_on=7)
    ctx.check(bool(inst.c), "loggingOn = 7 refused")
    inst.free()
    # a very long instance name
    inst = fmi.Instance(fmu, name=b"n" * 1_000_000)
    ctx.check(bool(inst.c), "a 1 MB instance name refused")
    if inst.c:
        inst.clear_log()
        inst.get_real([fmu.n_vr + 5])
        ctx.check(len(inst.records) == 1 and inst.records[0][0] == b"n" * 1_000_000, "long name not passed to the logger")
        inst.free()
    # the right instance still works after all the refusals
    inst = fmi.Instance(fmu)
    ctx.check(bool(inst.c) and inst.init() == [OK] * 3, "instantiate after refusals")
    inst.free()


@probe("null_component_everywhere", isolated=True)
def null_component(ctx):
    fmu = ctx.fmu
    lib = fmu.lib
    dbl = fmi.doubles([0.0])
    for fn in fmi.COMPONENT_FUNCTIONS:
        f = getattr(lib, fn)
        nargs = len(f.argtypes) - 1
        # plausible non-NULL arguments of the right kind
        args = []
        for t in f.argtypes[1:]:
            if t is c_void_p:
                args.append(fmi.doubles([0.0] * 8))
            elif t is c_double:
                args.append(0.0)
            else:
                args.append(1 if fn not in ("fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetBooleanStatus") else 2)
        if fn == "fmi2FreeInstance":
            lib.fmi2FreeInstance(None)
            continue
        s = f(None, *args)
        ctx.check(s == ERROR, f"{fn}(NULL component, ...) returned {sname(s)}, expected Error")
        # and all-NULL pointers
        args0 = [None if t is c_void_p else a for t, a in zip(f.argtypes[1:], args)]
        s = f(None, *args0)
        ctx.check(s == ERROR, f"{fn}(NULL component, NULL pointers) returned {sname(s)}, expected Error")
    inst = fmi.Instance(fmu)
    ctx.check(inst.init() == [OK] * 3, "a real instance after NULL-component calls")
    inst.free()


# ------------------------------------------------------------------ status functions
@probe("status_functions", group="status")
def status_functions(ctx):
    fmu = ctx.fmu
    h = fmu.step
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    t = h
    for k in range(5):
        inst.step(t, h)
        t += h
        s, lt = track_time(inst)
        ctx.check(s == OK and lt == t, f"lastSuccessfulTime after step {k}: {sname(s)} {lt}, expected {t}")
    inst.step(t, -1.0)
    s, lt = track_time(inst)
    ctx.check(lt == t, f"lastSuccessfulTime after a refused step: {lt}, expected {t}")
    ctx.check(inst.bool_status(fmi.TERMINATED_KIND) == (OK, 0), f"fmi2Terminated: {inst.bool_status()}")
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
    inst = fmi.Instance(fmu, name=name, logging_on=1)
    ctx.check(bool(inst.c), "instance named with % refused")
    inst.clear_log()
    inst.get_real([fmu.n_vr + 3])
    ctx.check(len(inst.records) >= 1 and inst.records[-1][0] == name, f"instance name not verbatim: {inst.records[-1:]}")
    cat = b"cat%s%n%x%%"
    arr = (c_char_p * 1)(cat)
    inst.clear_log()
    s = inst.call("fmi2SetDebugLogging", 1, 1, arr)
    ctx.refused(inst, s, "fmi2SetDebugLogging(unknown category with %)")
    ctx.check(any(cat.decode() in m for m in inst.messages()), f"category with % not verbatim in message: {inst.messages()}")
    # logging on: event messages flow, still verbatim names
    inst.clear_log()
    ctx.check(inst.init() == [OK] * 3, "init with % name")
    ctx.check(all(r[0] == name for r in inst.records), "event messages with a different instance name")
    inst.free()
    # valid category lists
    inst = fmi.Instance(fmu)
    cats = (c_char_p * 4)(b"logStatusError", b"logStatusWarning", b"logEvents", b"logAll")
    ctx.status(inst, inst.call("fmi2SetDebugLogging", 1, 4, cats), OK, "all categories")
    ctx.status(inst, inst.call("fmi2SetDebugLogging", 0, 0, None), OK, "off, no categories")
    # all categories off (errors included, as requested): refused calls stay silent but must not crash
    inst.clear_log()
    ctx.check(inst.get_real([fmu.n_vr])[0] == ERROR, "error with logging off")
    ctx.check(inst.call("fmi2SetDebugLogging", 1, 0, None) == OK, "logging back on")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi2SetDebugLogging", 1, 3, None), "categories NULL with n=3")
    arr = (c_char_p * 2)(b"logEvents", None)
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi2SetDebugLogging", 1, 2, arr), "a NULL category name")
    ctx.check(inst.init() == [OK] * 3, "usable after SetDebugLogging probes")
    inst.free()


@probe("null_logger", isolated=True)
def null_logger(ctx):
    fmu = ctx.fmu
    inst = fmi.Instance(fmu, logger="null", logging_on=1)
    ctx.check(bool(inst.c), "NULL logger refused")
    if not inst.c:
        return
    # provoke every kind of message: events, errors, warnings
    inst.call("fmi2SetDebugLogging", 1, 0, None)
    inst.get_real([fmu.n_vr])
    inst.step(0.0, 1.0)
    ctx.check(inst.init() == [OK] * 3, "init with NULL logger")
    inst.set_real(fmu.real_inputs, [NAN] * len(fmu.real_inputs))
    inst.step(5.0, fmu.step)
    s = inst.step(0.0, 5.0)  # controller: warning
    ctx.status(inst, s, {OK, WARNING, ERROR}, "5 s step")
    fmi.failing_step(inst, track_time(inst)[1], fmu.step)
    inst.terminate()
    inst.reset()
    ctx.check(inst.init() == [OK] * 3, "re-init with NULL logger")
    inst.free()
    # refused instantiation with a NULL logger
    bad = fmi.Instance(fmu, logger="null", guid=b"nope")
    ctx.check(not bad.c, "wrong GUID with NULL logger accepted")


# ------------------------------------------------------------------ FMU state
@probe("fmu_state", isolated=True)
def fmu_state(ctx):
    fmu = ctx.fmu
    ctx.info["canGetAndSetFMUstate"] = fmu.can_get_set_state
    ctx.info["canSerializeFMUstate"] = fmu.can_serialize
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    h = fmu.step
    if not fmu.can_get_set_state:
        holder = c_void_p()
        for fn, args in (("fmi2GetFMUstate", (byref(holder),)), ("fmi2SetFMUstate", (None,)),
                         ("fmi2SetFMUstate", (fmi.doubles([0.0] * 8),)),
                         ("fmi2FreeFMUstate", (byref(holder),)), ("fmi2FreeFMUstate", (None,))):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, *args), f"{fn} with canGetAndSetFMUstate = false")
        ctx.check(holder.value is None, "fmi2GetFMUstate refused but wrote a state")
    if not (fmu.can_get_set_state and fmu.can_serialize):
        size = c_size_t(12345)
        buf = (fmi.ctypes_char * 64)()
        for fn, args in (("fmi2SerializedFMUstateSize", (None, byref(size))),
                         ("fmi2SerializeFMUstate", (None, buf, 64)),
                         ("fmi2DeSerializeFMUstate", (buf, 64, byref(c_void_p()))),
                         ("fmi2DeSerializeFMUstate", (None, 0, None))):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, *args), f"{fn} with canSerializeFMUstate = false")
    if fmu.can_get_set_state:
        fmu_state_roundtrip(ctx, inst)
    ctx.check(inst.step(track_time(inst)[1], h) == OK, f"usable after FMU-state probes [{inst.dump(2)}]")
    inst.free()


def outputs_bits(inst):
    s, v = inst.get_real(inst.fmu.real_outputs)
    return s, tuple(struct.pack("<d", x) for x in v)


def fmu_state_roundtrip(ctx, inst):
    fmu, h = inst.fmu, inst.fmu.step
    t = track_time(inst)[1]
    inst.set_real(fmu.real_inputs, demo_inputs(fmu))
    s, st = inst.get_fmu_state()
    ctx.status(inst, s, OK, "fmi2GetFMUstate")
    ctx.check(bool(st.value), "fmi2GetFMUstate OK but the state is NULL")
    if s != OK or not st.value:
        return
    _, at_get = outputs_bits(inst)
    traj = []
    for k in range(5):
        inst.step(t + k * h, h)
        traj.append(outputs_bits(inst)[1])
    ctx.status(inst, inst.call("fmi2SetFMUstate", st), OK, "fmi2SetFMUstate")
    ctx.check(outputs_bits(inst)[1] == at_get, "outputs after fmi2SetFMUstate differ from those at fmi2GetFMUstate")
    ctx.check(track_time(inst)[1] == t, f"time after fmi2SetFMUstate {track_time(inst)[1]}, expected {t}")
    again = []
    for k in range(5):
        s = inst.step(t + k * h, h)
        ctx.check(s in (OK, WARNING), f"step after restore {k}: {sname(s)} [{inst.dump(1)}]")
        again.append(outputs_bits(inst)[1])
    ctx.check(again == traj, "trajectory after fmi2SetFMUstate differs from the original")
    # re-use the state holder (overwrite) in fmi2GetFMUstate
    s, st = inst.get_fmu_state(st)
    ctx.status(inst, s, OK, "fmi2GetFMUstate into an existing state")
    t2 = t + 5 * h
    if fmu.can_serialize:
        s, blob = inst.serialize(st)
        ctx.status(inst, s, OK, "serialize")
        if s == OK and blob:
            ds, st2 = inst.deserialize(blob)
            ctx.status(inst, ds, OK, "deserialize")
            if ds == OK:
                inst.step(t2, h)
                ctx.status(inst, inst.call("fmi2SetFMUstate", st2), OK, "set deserialized state")
                ctx.check(track_time(inst)[1] == t2, "time after deserialized set")
                inst.step(t2, h)
                b1 = outputs_bits(inst)[1]
                inst.call("fmi2SetFMUstate", st)
                inst.step(t2, h)
                ctx.check(outputs_bits(inst)[1] == b1, "deserialized state does not round-trip")
                inst.free_fmu_state(st2)
            # hostile blobs: truncated, corrupted, foreign, empty, garbage
            other = fmi.Fmu(ctx.root, "ctrl" if fmu.key == "plant" else "plant")
            foreign = None
            if other.can_get_set_state and other.can_serialize:
                oi, _ = fmi.drive_to(other, "StepComplete")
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
                ctx.refused(inst, ds, f"fmi2DeSerializeFMUstate {label} ({len(b)} of {len(blob)} bytes)")
                if ds == OK and stx.value:
                    inst.free_fmu_state(stx)
            # wrong sizes to Serialize
            size = c_size_t(0)
            inst.call("fmi2SerializedFMUstateSize", st, byref(size))
            small = (fmi.ctypes_char * max(size.value, 1))()
            inst.clear_log()
            ctx.refused(inst, inst.call("fmi2SerializeFMUstate", st, small, max(size.value - 1, 0)),
                        "fmi2SerializeFMUstate with size - 1")
            inst.clear_log()
            ctx.refused(inst, inst.call("fmi2SerializeFMUstate", st, None, size.value), "fmi2SerializeFMUstate NULL buffer")
            inst.clear_log()
            ctx.refused(inst, inst.call("fmi2SerializedFMUstateSize", st, None), "fmi2SerializedFMUstateSize NULL size")
            inst.clear_log()
            ctx.refused(inst, inst.call("fmi2DeSerializeFMUstate", None, 16, byref(c_void_p())), "deserialize NULL bytes")
    # SetFMUstate(NULL) -> error; FreeFMUstate of NULL holder -> OK or Error, no crash
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi2SetFMUstate", None), "fmi2SetFMUstate(NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi2GetFMUstate", None), "fmi2GetFMUstate(NULL pointer)")
    ctx.status(inst, inst.free_fmu_state(st), OK, "fmi2FreeFMUstate")
    ctx.check(st.value is None, "fmi2FreeFMUstate did not set the state to NULL")
    nul = c_void_p()
    ctx.status(inst, inst.free_fmu_state(nul), {OK, ERROR}, "fmi2FreeFMUstate of a NULL state")
    # a state taken in another FMI state restores into StepComplete only if valid; skip (unspecified)
    # states of several instances do not mix up
    a, _ = fmi.drive_to(fmu, "StepComplete")
    s, sa = a.get_fmu_state()
    a.step(h, h)
    b1 = outputs_bits(a)[1]
    a.call("fmi2SetFMUstate", sa)
    a.step(h, h)
    ctx.check(outputs_bits(a)[1] == b1, "second instance: restore and re-step differs")
    a.free_fmu_state(sa)
    a.free()


# ------------------------------------------------------------------ tiny positive parameters (risky: may hang)
def tiny_parameter(pname):
    def run(ctx):
        fmu = ctx.fmu
        v = fmu.vars[pname]
        for value in (5e-324, 1e-300, 1e-12):
            inst = fmi.Instance(fmu)
            what = f"{pname} = {value}"
            ctx.status(inst, inst.set_real([v.valueReference], [value]), {OK, ERROR}, what + ": set")
            inst.setup(0.0)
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
                    s2, vals = inst.get_real(fmu.real_outputs)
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
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    h = fmu.step
    s, st = inst.get_fmu_state()
    s, blob = inst.serialize(st)
    ints_ = [v.valueReference for v in fmu.int_params]
    cases = crafted_blobs(blob, fmu.n_vr, ints_, fmu.real_inputs[0])
    ctx.check(len(cases) >= 7, f"could not parse the serialized layout ({len(cases)} crafted cases)")
    ctx.info["crafted"] = len(cases)
    _, ref = outputs_bits(inst)
    for label, b in cases:
        inst.clear_log()
        ds, stx = inst.deserialize(b)
        ctx.status(inst, ds, {OK, ERROR}, f"deserialize crafted '{label}'")
        if ds == OK:
            inst.clear_log()
            ss = inst.call("fmi2SetFMUstate", stx)
            ctx.refused(inst, ss, f"fmi2SetFMUstate of crafted '{label}' (checksum valid, content invalid)")
            inst.free_fmu_state(stx)
        else:
            ctx.refused(inst, ds, f"deserialize crafted '{label}'")
        ctx.check(outputs_bits(inst)[1] == ref and track_time(inst)[1] == h,
                  f"crafted '{label}': the instance changed")
    ctx.check(inst.step(h, h) == OK, f"usable after crafted blobs [{inst.dump(2)}]")
    inst.free_fmu_state(st)
    inst.free()


@probe("fmu_state_across_fmi_states", isolated=True)
def fmu_state_across(ctx):
    fmu = ctx.fmu
    if not fmu.can_get_set_state:
        ctx.skipped = "canGetAndSetFMUstate = false"
        return
    h = fmu.step
    # recover from the Error state by restoring a snapshot taken before the failing step
    for target in ("Error", "Terminated", "StepComplete"):
        inst, _ = fmi.drive_to(fmu, "StepComplete")
        inst.set_real(fmu.real_inputs, demo_inputs(fmu))
        s, st = inst.get_fmu_state()
        inst.step(h, h)
        _, expect = outputs_bits(inst)
        if target == "Error":
            ctx.check(fmi.failing_step(inst, 2 * h, h) == ERROR, "failing step")
        elif target == "Terminated":
            inst.terminate()
        inst.clear_log()
        ctx.status(inst, inst.call("fmi2SetFMUstate", st), OK, f"fmi2SetFMUstate (StepComplete snapshot) in {target}")
        ctx.check(track_time(inst) == (OK, h), f"restored in {target}: lastSuccessfulTime {track_time(inst)}")
        ctx.status(inst, inst.step(h, h), OK, f"doStep after restoring in {target}")
        ctx.check(outputs_bits(inst)[1] == expect, f"restored in {target}: the re-run step differs")
        inst.free_fmu_state(st)
        inst.free()
    # snapshots of every state restored into a StepComplete instance: valid statuses, no crash
    for source in ("Instantiated", "InitializationMode", "Terminated", "Error", "AfterReset"):
        src, _ = fmi.drive_to(fmu, source)
        s, st = src.get_fmu_state()
        ctx.status(src, s, OK, f"fmi2GetFMUstate in {source}")
        dst, _ = fmi.drive_to(fmu, "StepComplete")
        # a state of one instance applied to another instance of the same FMU
        r = dst.call("fmi2SetFMUstate", st)
        ctx.status(dst, r, {OK, ERROR}, f"{source} snapshot into another instance")
        for fn in ("fmi2DoStep", "fmi2Terminate", "fmi2ExitInitializationMode", "fmi2GetReal"):
            stt, _ = call_valid(dst, fn, track_time(dst)[1] if track_time(dst)[0] == OK else 0.0)
            ctx.check(stt in fmi.VALID_STATUSES, f"{fn} after restoring a {source} snapshot: {stt}")
        src.free_fmu_state(st)
        src.free()
        dst.free()
    # another FMU's state pointer (same process) is refused
    other = fmi.Fmu(ctx.root, "ctrl" if fmu.key == "plant" else "plant")
    if other.can_get_set_state:
        oi, _ = fmi.drive_to(other, "StepComplete")
        _, ost = oi.get_fmu_state()
        inst, _ = fmi.drive_to(fmu, "StepComplete")
        for fn, args in (("fmi2SetFMUstate", (ost,)), ("fmi2SerializedFMUstateSize", (ost, byref(c_size_t()))),
                         ("fmi2FreeFMUstate", (byref(ost),))):
            inst.clear_log()
            ctx.refused(inst, inst.call(fn, *args), f"{fn} with another FMU's state")
        ctx.check(bool(ost.value), "another FMU's state was cleared")
        holder = c_void_p(ost.value)
        inst.clear_log()
        ctx.refused(inst, inst.call("fmi2GetFMUstate", byref(holder)), "fmi2GetFMUstate into another FMU's state")
        ctx.check(inst.step(h, h) == OK, "usable after foreign states")
        oi.free_fmu_state(ost)
        oi.free()
        inst.free()


@probe("fmu_state_extreme_integers", isolated=True)
def fmu_state_extreme_integers(ctx):
    """A state holding an Integer value that fmi2SetInteger accepted must be restorable."""
    fmu = ctx.fmu
    if not fmu.can_get_set_state:
        ctx.skipped = "canGetAndSetFMUstate = false"
        return
    for p in fmu.int_params:
        for value in (-2**31, 2**31 - 1):
            inst = fmi.Instance(fmu)
            s = inst.set_int([p.valueReference], [value])
            if s != OK:
                inst.free()
                continue
            s, st = inst.get_fmu_state()
            ctx.status(inst, s, OK, f"fmi2GetFMUstate with {p.name} = {value}")
            inst.clear_log()
            r = inst.call("fmi2SetFMUstate", st)
            ctx.status(inst, r, OK, f"Instantiated; fmi2SetInteger({p.name} = {value}) -> OK; fmi2GetFMUstate -> OK; "
                                    f"fmi2SetFMUstate(that state)")
            if fmu.can_serialize:
                s, blob = inst.serialize(st)
                ds, st2 = inst.deserialize(blob or b"")
                ctx.status(inst, ds, OK, f"serialize/deserialize with {p.name} = {value}")
                if ds == OK:
                    ctx.status(inst, inst.call("fmi2SetFMUstate", st2), OK, f"set deserialized state with {p.name} = {value}")
                    inst.free_fmu_state(st2)
            inst.free_fmu_state(st)
            inst.free()


def huge_step(h):
    def run(ctx):
        """One doStep of h seconds from t = 0: it must return (OK/Warning, or Error with a message);
        the test's timeout turns a hang into a failure."""
        fmu = ctx.fmu
        inst = fmi.Instance(fmu)
        inst.init()
        inst.set_real(fmu.real_inputs, demo_inputs(fmu))
        inst.clear_log()
        s = inst.step(0.0, h)
        if s == ERROR:
            ctx.refused(inst, s, f"doStep(0, {h})")
        else:
            ctx.status(inst, s, {OK, WARNING}, f"doStep(0, {h})")
            s2, vals = inst.get_real(fmu.real_outputs)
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
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    rows = steps_from(inst, fmu.step, n)
    inst.free()
    return rows


def steps_from(inst, t, n):
    fmu, h = inst.fmu, inst.fmu.step
    inst.set_real(fmu.real_inputs, demo_inputs(fmu))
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
    if not fmu.tunable_real_params:
        ctx.skipped = "no tunable parameters"
        return
    untouched = twin_rows(fmu)
    for state in fmi.STATES:
        st = T.fmi_state(state)
        readable = T.legal("fmi2GetReal", state)
        for v in fmu.tunable_real_params:
            vr, start = v.valueReference, fmu.start(v)
            # a valid value
            inst, problem = fmi.drive_to(fmu, state)
            if problem:
                ctx.check(False, f"cannot reach {state}: {problem}")
                inst.free()
                return
            t = state_time(st, fmu.step)
            value = fmu.tuned(v, 1.25)
            what = f"set tunable {v.name} = {value} in {state}"
            inst.clear_log()
            s = inst.set_real([vr], [value])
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
            if st == T.COMPLETE:
                ctx.check(read_back(inst, v) == (OK, value), f"{what}: after a step reads {read_back(inst, v)}")
            inst.free()
            # non-finite: refused in every state, nothing changes
            for x in (NAN, INF, -INF):
                inst, _ = fmi.drive_to(fmu, state)
                what = f"set tunable {v.name} = {x} in {state}"
                inst.clear_log()
                ctx.refused(inst, inst.set_real([vr], [x]), what)
                if readable:
                    ctx.check(read_back(inst, v) == (OK, start), f"{what}: reads {read_back(inst, v)}")
                if st == T.COMPLETE:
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
                s = inst.set_real([vr], [x])
                if st == T.COMPLETE:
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
                        inst.setup(0.0)
                        inst.enter()
                    inst.clear_log()
                    e = inst.exit()
                    if s == OK:
                        ctx.refused(inst, e, what + ": fmi2ExitInitializationMode")
                        ctx.check(any(v.name in m for m in inst.errors()), f"{what}: exit message does not name {v.name}: {inst.dump(1)}")
                        ctx.check(inst.set_real([vr], [start]) == OK and inst.exit() == OK,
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
    if not fmu.tunable_real_params:
        ctx.skipped = "no tunable parameters"
        return
    h = fmu.step
    params = fmu.tunable_real_params
    vrs = [v.valueReference for v in params]
    starts = [fmu.start(v) for v in params]
    for factor in (0.5, 0.9, 1.1, 2.0):
        inst, _ = fmi.drive_to(fmu, "StepComplete")
        values = [fmu.tuned(v, factor) for v in params]
        inst.clear_log()
        ctx.status(inst, inst.set_real(vrs, values), OK, f"all tunables x {factor}")
        ctx.check(inst.get_real(vrs) == (OK, values), f"all tunables x {factor}: read back {inst.get_real(vrs)}")
        rows = steps_from(inst, h, 20)
        ctx.check(all(s in (OK, WARNING) for s, _ in rows), f"steps after tuning x {factor}: {[sname(s) for s, _ in rows]}")
        s, out = inst.get_real(fmu.real_outputs)
        ctx.check(s == OK and all(math.isfinite(x) for x in out), f"outputs after tuning x {factor}: {sname(s)} {out}")
        # a valid and an invalid value in one call: both refused
        inst.clear_log()
        mixed = [fmu.tuned(params[0], 1.2), -1.0] if len(params) > 1 else [-1.0]
        ctx.refused(inst, inst.set_real(vrs[:len(mixed)], mixed), "valid and invalid tunables in one call")
        ctx.check(inst.get_real(vrs) == (OK, values), f"after the refused mixed call: {inst.get_real(vrs)}")
        inst.free()
    if not fmu.can_get_set_state:
        return
    # FMU state: a snapshot before tuning restores the start values, one after tuning the tuned ones
    inst, _ = fmi.drive_to(fmu, "StepComplete")
    inst.set_real(fmu.real_inputs, demo_inputs(fmu))
    s, before = inst.get_fmu_state()
    values = [fmu.tuned(v, 1.5) for v in params]
    ctx.status(inst, inst.set_real(vrs, values), OK, "tune for the FMU-state checks")
    s, after = inst.get_fmu_state()
    ref = steps_from(inst, h, 5)
    ctx.status(inst, inst.call("fmi2SetFMUstate", before), OK, "restore the untuned snapshot")
    ctx.check(inst.get_real(vrs) == (OK, starts), f"untuned snapshot restored: {inst.get_real(vrs)}")
    ctx.status(inst, inst.call("fmi2SetFMUstate", after), OK, "restore the tuned snapshot")
    ctx.check(inst.get_real(vrs) == (OK, values), f"tuned snapshot restored: {inst.get_real(vrs)}")
    ctx.check(steps_from(inst, h, 5) == ref, "tuned snapshot: the trajectory differs")
    if fmu.can_serialize:
        s, blob = inst.serialize(after)
        ctx.status(inst, s, OK, "serialize the tuned snapshot")
        fresh = fmi.Instance(fmu)  # Instantiated, default values
        ds, st2 = fresh.deserialize(blob or b"")
        ctx.status(fresh, ds, OK, "deserialize into a fresh instance")
        if ds == OK:
            ctx.status(fresh, fresh.call("fmi2SetFMUstate", st2), OK, "set the tuned state in a fresh instance")
            ctx.check(fresh.get_real(vrs) == (OK, values), f"fresh instance: {fresh.get_real(vrs)}")
            ctx.check(steps_from(fresh, h, 5) == ref, "fresh instance from the tuned blob: the trajectory differs")
            fresh.free_fmu_state(st2)
        fresh.free()
    inst.free_fmu_state(before)
    inst.free_fmu_state(after)
    # reset: back to the start values
    ctx.status(inst, inst.reset(), OK, "reset after tuning")
    inst.setup(0.0)
    inst.enter()
    ctx.check(inst.get_real(vrs) == (OK, starts), f"after reset: {inst.get_real(vrs)}")
    inst.free()


# ------------------------------------------------------------------ computation_delay and call order (controller)
@probe("computation_delay_at_init", models=("ctrl",), group="tunable")
def computation_delay_at_init(ctx):
    fmu = ctx.fmu
    v = fmu.vars["computation_delay"]
    vr, h = v.valueReference, fmu.step
    for where in ("Instantiated", "InitializationMode"):
        for value in (0, 1, 2, -1, 2**31 - 1, -2**31):
            inst = fmi.Instance(fmu)
            what = f"computation_delay = {value} set in {where}"
            if where == "InitializationMode":
                inst.setup(0.0)
                inst.enter()
            ctx.status(inst, inst.set_int([vr], [value]), OK, what + ": set (checked at exit)")
            if where == "Instantiated":
                inst.setup(0.0)
                inst.enter()
            ctx.check(inst.get_int([vr]) == (OK, [value]), f"{what}: reads {inst.get_int([vr])}")
            inst.clear_log()
            e = inst.exit()
            if value in (0, 1):
                ctx.status(inst, e, OK, what + ": exit")
                inst.set_real(fmu.real_inputs, demo_inputs(fmu))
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
    inst = fmi.Instance(fmu)
    inst.set_int([fmu.vars["computation_delay"].valueReference], [delay])
    assert inst.init() == [OK] * 3, inst.dump()
    h = fmu.step
    vin = fmu.real_inputs
    vu = [fmu.vars["u"].valueReference]
    beta = fmu.vars["beta"].valueReference
    statuses = []
    for k in range(n):
        x = demo_inputs(fmu, 1.0 + 0.05 * k)
        if order == "jacobi":
            inst.get_real(vu)
            inst.set_real(vin, x)
        elif order == "gauss-seidel":
            inst.set_real(vin, x)
            inst.get_real(vu)
        elif order == "jacobi, hostile in between":
            inst.get_real(vu)
            inst.set_real(vin, [NAN] * len(vin))  # refused: the inputs stay those read with
            inst.set_real([fmu.n_vr], [1.0])      # refused
            inst.set_real([beta], [-1.0])         # refused
            inst.set_real([beta], [fmu.tuned(fmu.vars["beta"], 1.0 + 0.01 * k)])
            inst.set_real(vin, x)
        elif order == "read, tune, step":  # inputs set before the read: no Jacobi pattern
            inst.set_real(vin, x)
            inst.get_real(vu)
            inst.set_real([beta], [fmu.tuned(fmu.vars["beta"], 1.0 + 0.01 * k)])
        elif order == "read, same inputs again":
            inst.set_real(vin, x)
            inst.get_real(vu)
            inst.set_real(vin, list(x))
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
    inst = fmi.Instance(fmu)
    inst.init()
    h = fmu.step
    vu = [fmu.vars["u"].valueReference]
    t = 0.0
    statuses = []
    for k in range(4):
        inst.get_real(vu)
        inst.set_real(fmu.real_inputs, demo_inputs(fmu, 1.0 + 0.1 * k))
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
    inst.get_real(vu)
    inst.set_real(fmu.real_inputs, demo_inputs(fmu, 2.0))
    ctx.status(inst, inst.step(0.0, h), WARNING, "Jacobi pattern after reset")
    ctx.check(sum("Jacobi" in m for m in inst.messages(WARNING)) == 1, f"after reset: {inst.dump(2)}")
    inst.free()


# ------------------------------------------------------------------ extreme initial states (plant)
@probe("extreme_initial_state", models=("plant",), group="values")
def extreme_initial_state(ctx):
    """Finite but extreme initial states: fmi2ExitInitializationMode either refuses them (fmi2Error
    with a message) or the instance behaves: outputs read with fmi2OK are not NaN, and the FMU
    restores its own snapshot (fmi2GetFMUstate then fmi2SetFMUstate)."""
    fmu = ctx.fmu
    for name in ("q0", "qdot0", "z0"):
        for x in (1e308, -1e308, 1e300):
            inst = fmi.Instance(fmu)
            what = f"{name} = {x}"
            ctx.status(inst, inst.set_real([fmu.vars[name].valueReference], [x]), {OK, ERROR}, what + ": set")
            inst.setup(0.0)
            inst.enter()
            inst.clear_log()
            e = inst.exit()
            if e == ERROR:
                ctx.refused(inst, e, what + ": exit")
                inst.free()
                continue
            ctx.status(inst, e, OK, what + ": exit")
            s, out = inst.get_real(fmu.real_outputs)
            names = [fmu.by_vr[v].name for v in fmu.real_outputs]
            if s == OK:
                ctx.check(not any(math.isnan(v) for v in out),
                          f"enter; set {what}; exit -> OK; fmi2GetReal(outputs) -> OK with NaN: {dict(zip(names, out))}")
            else:
                ctx.refused(inst, s, what + ": fmi2GetReal(outputs)")
            if fmu.can_get_set_state:
                gs, snap = inst.get_fmu_state()
                ctx.status(inst, gs, OK, what + ": fmi2GetFMUstate")
                inst.clear_log()
                ctx.status(inst, inst.call("fmi2SetFMUstate", snap), OK,
                           f"set {what}; init; fmi2GetReal(outputs); fmi2GetFMUstate -> OK; fmi2SetFMUstate(that state)")
                inst.free_fmu_state(snap)
            inst.clear_log()
            st = inst.step(0.0, fmu.step)
            if st == ERROR:
                ctx.refused(inst, st, what + ": doStep")
            else:
                ctx.status(inst, st, {OK, WARNING}, what + ": doStep")
            inst.free()


# The FMI 3.0 probes (model keys plant3, ctrl3) register themselves in PROBES.
from . import probes3  # noqa: E402,F401
