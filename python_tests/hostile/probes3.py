"""Hostile-caller probes of the FMI 3.0 binaries (dist/fmi3/*.fmu), registered in probes.PROBES
under the model keys "plant3" and "ctrl3". Expectations come from table3.py (the FMI 3.0 CS
state machine written down independently of src/fmi3/state.rs): a legal call with valid
arguments returns fmi3OK; a call illegal in the state, with an invalid argument, or of a function
the FMU does not provide returns fmi3Error with a logged message and changes nothing (the
instance stays usable in its state); nothing ever returns fmi3Fatal, crashes or hangs.
"""
import math
from ctypes import byref, c_bool, c_char_p, c_double, c_int32, c_size_t, c_uint8, c_uint32, c_uint64, c_void_p

from . import fmi, fmi3, table3 as T
from .fmi import OK, ERROR, sname
from .probes import probe

MODELS = ("plant3", "ctrl3")
NAN, INF = float("nan"), float("inf")


def usable(ctx, inst, state, t, what):
    """The legal next call(s) of `state` (a table3 state) succeed: the instance was left usable."""
    h = inst.fmu.step
    if state == T.INST:
        st = inst.init() + [inst.st(0.0, h)]
    elif state == T.INIT:
        st = [inst.exit()]
        if inst.event_mode_used:
            st.append(inst.call("fmi3EnterStepMode"))
        st.append(inst.st(0.0, h))
    elif state == T.EVENT:
        st = [inst.update_discrete_states()[0], inst.call("fmi3EnterStepMode"), inst.st(t, h)]
    elif state == T.STEP:
        st = [inst.st(t, h)]
    elif state == T.TERMINATED:
        st = [inst.get_float64(inst.fmu.float_outputs)[0], inst.reset()] + inst.init() + [inst.st(0.0, h)]
    elif state == T.ERROR:
        st = [inst.reset()] + inst.init() + [inst.st(0.0, h)]
    else:
        raise ValueError(state)
    return ctx.check(all(s == OK for s in st), f"{what}: instance not usable afterwards in state {state}: "
                                               f"legal next calls gave {[sname(s) for s in st]} [log: {inst.dump(3)}]")


def state_time(state, h):
    return h if state in (T.STEP, T.TERMINATED, T.ERROR) else 0.0


def call_valid(inst, fn, t, state):
    """Call `fn` with valid arguments (for the unsupported ones: well-formed ones). (status, extra)."""
    fmu, h = inst.fmu, inst.fmu.step
    out0, in0 = fmu.float_outputs[0], fmu.float_inputs[0]
    extra = {}
    if fn == "fmi3SetDebugLogging":
        return inst.call(fn, True, 0, None), extra
    if fn == "fmi3EnterInitializationMode":
        return inst.enter(), extra
    if fn == "fmi3DoStep":
        s, ev, term, early, last = inst.step(t, h)
        extra.update(flags=(ev, term, early), last=last)
        return s, extra
    if fn == "fmi3UpdateDiscreteStates":
        r = inst.update_discrete_states()
        extra["flags"] = r[1:6]
        return r[0], extra
    if fn == "fmi3GetFloat64":
        s, v = inst.get_float64([out0])
        extra["value"] = v[0]
        return s, extra
    if fn == "fmi3SetFloat64":
        return inst.set_float64([in0], [0.1]), extra
    if fn == "fmi3GetInt32":
        s, v = inst.get_int32([fmu.int_params[0].valueReference])
        return s, extra
    if fn == "fmi3SetInt32":
        # every Int32 parameter is fixed: one value before the end of initialisation, none after
        p = fmu.int_params[0]
        if T.settable(p, state):
            return inst.set_int32([p.valueReference], [fmu.start(p)]), extra
        return inst.call(fn, None, 0, None, 0), extra
    if fn.startswith(("fmi3Get", "fmi3Set")) and fn[7:] in fmi3.VALUE_TYPES + ["Binary"]:
        # a type the model has no variables of: an empty call is valid
        if fn.endswith("Binary"):
            return inst.call(fn, None, 0, None, None, 0), extra
        return inst.call(fn, None, 0, None, 0), extra
    if fn == "fmi3GetNumberOfVariableDependencies":
        n = c_size_t(99)
        s = inst.call(fn, out0, byref(n))
        extra["n"] = n.value
        return s, extra
    if fn == "fmi3GetVariableDependencies":
        n = c_size_t(0)
        inst.call("fmi3GetNumberOfVariableDependencies", out0, byref(n))
        k = max(n.value, 1)
        arrays = [(c_size_t * k)(), (c_uint32 * k)(), (c_size_t * k)(), (c_int32 * k)()]
        return inst.call(fn, out0, *arrays, n.value), extra
    if fn == "fmi3GetFMUState":
        s, holder = inst.get_fmu_state()
        if s == OK and holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi3SetFMUState":
        s0, holder = inst.get_fmu_state()
        s = inst.set_fmu_state(holder)
        if holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi3FreeFMUState":
        holder = c_void_p()
        inst.get_fmu_state(holder)
        return inst.call(fn, byref(holder)), extra
    if fn in ("fmi3SerializedFMUStateSize", "fmi3SerializeFMUState"):
        holder = c_void_p()
        inst.get_fmu_state(holder)
        size = c_size_t(0)
        s = inst.call("fmi3SerializedFMUStateSize", holder, byref(size))
        if fn == "fmi3SerializeFMUState":
            buf = (c_uint8 * max(size.value, 16))()
            s = inst.call(fn, holder, buf, size.value)
        if holder.value:
            inst.free_fmu_state(holder)
        return s, extra
    if fn == "fmi3DeserializeFMUState":
        s0, holder = inst.get_fmu_state()
        s1, blob = inst.serialize(holder)
        inst.free_fmu_state(holder)
        s, h2 = inst.deserialize(blob or b"\0" * 16)
        if s == OK and h2.value:
            inst.free_fmu_state(h2)
        return s, extra
    # -------- functions neither FMU provides: well-formed arguments
    one_u, one_d, one_b = fmi3.uints([out0]), fmi3.doubles([0.0]), (c_bool * 1)()
    u64 = (c_uint64 * 1)()
    if fn in ("fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative"):
        return inst.call(fn, one_u, 1, fmi3.uints([in0]), 1, fmi3.doubles([1.0]), 1, one_d, 1), extra
    if fn == "fmi3GetOutputDerivatives":
        return inst.call(fn, one_u, 1, fmi3.int32s([1]), one_d, 1), extra
    if fn in ("fmi3GetClock", "fmi3SetClock"):
        return inst.call(fn, one_u, 1, one_b), extra
    if fn in ("fmi3GetIntervalDecimal",):
        return inst.call(fn, one_u, 1, one_d, fmi3.int32s([0])), extra
    if fn in ("fmi3GetIntervalFraction",):
        return inst.call(fn, one_u, 1, u64, (c_uint64 * 1)(), fmi3.int32s([0])), extra
    if fn in ("fmi3GetShiftDecimal", "fmi3SetIntervalDecimal", "fmi3SetShiftDecimal"):
        return inst.call(fn, one_u, 1, one_d), extra
    if fn in ("fmi3GetShiftFraction", "fmi3SetIntervalFraction", "fmi3SetShiftFraction"):
        return inst.call(fn, one_u, 1, u64, (c_uint64 * 1)(1)), extra
    if fn == "fmi3CompletedIntegratorStep":
        return inst.call(fn, True, byref(c_bool()), byref(c_bool())), extra
    if fn == "fmi3SetTime":
        return inst.call(fn, 0.0), extra
    if fn in ("fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators",
              "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates"):
        return inst.call(fn, one_d, 1), extra
    if fn in ("fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates"):
        return inst.call(fn, byref(c_size_t())), extra
    if fn == "fmi3ActivateModelPartition":
        return inst.call(fn, 0, 0.0), extra
    # no arguments besides the instance
    return inst.call(fn), extra


MATRIX_FUNCTIONS = [f for f in fmi3.INSTANCE_FUNCTIONS if f != "fmi3FreeInstance"]


def state_matrix(state):
    def run(ctx):
        fmu = ctx.fmu
        st = T.fmi_state(state)
        n_legal = n_illegal = 0
        for fn in MATRIX_FUNCTIONS:
            inst, problem = fmi3.drive_to(fmu, state)
            if problem:
                ctx.check(False, f"cannot reach {state}: {problem}")
                inst.free()
                return
            t = state_time(st, fmu.step)
            inst.clear_log()
            what = f"{fn} in state {state}"
            status, extra = call_valid(inst, fn, t, st)
            if not T.legal(fn, state, inst.event_mode_used):
                n_illegal += 1
                me_only = T.model_exchange_only(fmu.key, fn)
                why = ("Model Exchange only" if me_only else
                       "not provided" if fn in T.UNSUPPORTED else "illegal in this state")
                if ctx.refused(inst, status, f"{what} ({why})"):
                    if me_only and st in T.ME_PHASES[fn]:
                        ctx.check(any(fn in m and "a Model Exchange function, but the instance was instantiated "
                                      "for Co-Simulation" in m for m in inst.errors()),
                                  f"{what}: the message does not say it is a Model Exchange function on a "
                                  f"Co-Simulation instance: {inst.dump(1)}")
                    elif me_only:
                        ctx.check(any(fn in m and f"illegal call sequence: not allowed in state {st}" in m
                                      for m in inst.errors()),
                                  f"{what}: the message does not say 'illegal call sequence' in {st}: {inst.dump(1)}")
                    elif fn in T.UNSUPPORTED:
                        ctx.check(any("not supported" in m and fn in m for m in inst.errors()),
                                  f"{what}: the message does not say '{fn}: not supported': {inst.dump(1)}")
                    elif fn in T.EVENT_MODE_ONLY and st in T.LEGAL[fn]:
                        ctx.check(any("eventModeUsed" in m for m in inst.errors()),
                                  f"{what}: the message does not name eventModeUsed: {inst.dump(1)}")
                    else:
                        ctx.check(any("illegal call sequence" in m for m in inst.errors()),
                                  f"{what}: the message does not say 'illegal call sequence': {inst.dump(1)}")
                    usable(ctx, inst, st, t, what)
            elif fn == "fmi3GetFloat64" and st == T.ERROR:
                # after a failed step, values are for debugging only: an output the model cannot
                # compute (NaN) may be refused
                n_legal += 1
                ctx.status(inst, status, {OK, ERROR}, what)
                if status == OK:
                    ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                elif ctx.refused(inst, status, what):
                    usable(ctx, inst, st, t, what)
            else:
                n_legal += 1
                if ctx.status(inst, status, OK, what + " (legal)"):
                    if fn == "fmi3DoStep":
                        ctx.check(extra["flags"] == (False, False, False) and extra["last"] == t + fmu.step,
                                  f"{what}: out-arguments {extra}")
                    if fn == "fmi3UpdateDiscreteStates":
                        ctx.check(extra["flags"] == (False,) * 5, f"{what}: flags {extra['flags']}")
                    if fn == "fmi3GetFloat64":
                        ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                    new = T.TRANSITION.get(fn) or st
                    if fn == "fmi3ExitInitializationMode":
                        new = T.after_exit(inst.event_mode_used)
                    if fn == "fmi3DoStep":
                        t += fmu.step
                    if fn == "fmi3Reset":
                        t = 0.0
                    usable(ctx, inst, new, t, what + " then")
            inst.free()
        ctx.info["legal"] = n_legal
        ctx.info["illegal"] = n_illegal
    return run


for _s in fmi3.STATES3:
    probe(f"fmi3.state_matrix.{_s}", models=MODELS, group="fmi3.matrix")(state_matrix(_s))


@probe("fmi3.version_and_instantiation", models=MODELS, group="fmi3.main")
def version_and_instantiation(ctx):
    fmu = ctx.fmu
    ctx.check(fmu.lib.fmi3GetVersion() == b"3.0", f"fmi3GetVersion = {fmu.lib.fmi3GetVersion()!r}")
    for kw, what in ((dict(token=b"{bad}"), "a foreign instantiationToken"), (dict(token=None), None),
                     (dict(token=b""), "an empty token"), (dict(name=None), "instanceName NULL"),
                     (dict(required=[fmu.float_inputs[0]]), "a required intermediate variable")):
        if what is None:
            continue
        inst = fmi3.Instance3(fmu, **kw)
        ctx.check(not inst.c, f"fmi3InstantiateCoSimulation with {what} returned an instance")
        ctx.check(inst.errors(), f"fmi3InstantiateCoSimulation with {what}: NULL without a message")
        inst.free()
    # NULL token: the ctypes c_char_p None is a NULL pointer
    env, records = fmi3.new_environment(b"x")
    c = fmu.lib.fmi3InstantiateCoSimulation(b"x", None, None, False, False, False, False, None, 0, env,
                                            fmi3._LOGGER, None)
    ctx.check(not c and records, "fmi3InstantiateCoSimulation with a NULL token: instance or no message")
    # a NULL logger and NULL resource path are fine
    c = fmu.lib.fmi3InstantiateCoSimulation(b"x", fmu.token.encode(), None, False, True, False, False, None, 0,
                                            None, None, None)
    ctx.check(bool(c), "fmi3InstantiateCoSimulation with NULL logger and resource path returned NULL")
    if c:
        ctx.check(fmu.lib.fmi3DoStep(c, 0.0, 0.004, True, None, None, None, None) == ERROR,
                  "fmi3DoStep with NULL out-pointers in Instantiated, NULL logger")
        fmu.lib.fmi3FreeInstance(c)
    # Model Exchange: the plant provides it (an instance, no error), the controller does not (NULL
    # with a message); the modelDescription says the same.
    me = fmu.key in T.MODEL_EXCHANGE_MODELS
    ctx.check((fmu.md.modelExchange is not None) == me,
              f"modelDescription declares ModelExchange = {fmu.md.modelExchange is not None}, expected {me}")
    records.clear()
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
    # Scheduled Execution: provided by neither, NULL with a message
    records.clear()
    c = fmu.lib.fmi3InstantiateScheduledExecution(b"x", fmu.token.encode(), None, False, False, env, fmi3._LOGGER,
                                                  None, None, None)
    ctx.check(not c, "fmi3InstantiateScheduledExecution returned an instance")
    ctx.check(any("Co-Simulation" in m.decode() for _, _, _, m in records),
              f"fmi3InstantiateScheduledExecution: no message: {records}")
    fmu.lib.fmi3FreeInstance(None)  # ignored
    ctx.check(True, "fmi3FreeInstance(NULL) survived")


@probe("fmi3.null_instance", models=MODELS, group="fmi3.null", isolated=True)
def null_instance(ctx):
    """Every function taking an instance, with instance = NULL: fmi3Error, no crash."""
    lib = ctx.fmu.lib
    for fn in MATRIX_FUNCTIONS:
        f = getattr(lib, fn)
        args = [0.0 if t is c_double else (None if t is c_void_p else (False if t is c_bool else 0))
                for t in f.argtypes[1:]]
        ctx.status(None, f(None, *args), ERROR, f"{fn}(NULL instance)")


@probe("fmi3.null_pointers", models=MODELS, group="fmi3.null", isolated=True)
def null_pointers(ctx):
    """NULL for each pointer argument of the provided functions: fmi3Error with a message, nothing
    changed (a step after the refusal gives the same outputs as without it)."""
    fmu = ctx.fmu
    h = fmu.step
    out = fmu.float_outputs

    def fresh():
        inst, problem = fmi3.drive_to(fmu, "StepMode")
        ctx.check(problem is None, problem)
        inst.clear_log()
        return inst

    ref = fresh()
    ref.st(h, h)
    expected = ref.get_float64(out)
    ref.free()
    b, d = byref(c_bool()), byref(c_double())
    cases = [
        ("fmi3DoStep(eventHandlingNeeded NULL)", lambda i: i.call("fmi3DoStep", h, h, True, None, b, b, d)),
        ("fmi3DoStep(terminateSimulation NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, None, b, d)),
        ("fmi3DoStep(earlyReturn NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, b, None, d)),
        ("fmi3DoStep(lastSuccessfulTime NULL)", lambda i: i.call("fmi3DoStep", h, h, True, b, b, b, None)),
        ("fmi3GetFloat64(vr NULL)", lambda i: i.call("fmi3GetFloat64", None, 1, fmi3.doubles([0.0]), 1)),
        ("fmi3GetFloat64(values NULL)", lambda i: i.call("fmi3GetFloat64", fmi3.uints(out[:1]), 1, None, 1)),
        ("fmi3SetFloat64(vr NULL)", lambda i: i.call("fmi3SetFloat64", None, 1, fmi3.doubles([0.5]), 1)),
        ("fmi3SetFloat64(values NULL)", lambda i: i.call("fmi3SetFloat64", fmi3.uints(fmu.float_inputs[:1]), 1, None, 1)),
        ("fmi3GetInt32(values NULL)", lambda i: i.call("fmi3GetInt32", fmi3.uints([fmu.int_params[0].valueReference]), 1, None, 1)),
        ("fmi3SetInt32(vr NULL)", lambda i: i.call("fmi3SetInt32", None, 1, fmi3.int32s([0]), 1)),
        ("fmi3SetDebugLogging(categories NULL, n = 2)", lambda i: i.call("fmi3SetDebugLogging", True, 2, None)),
        ("fmi3SetDebugLogging(a category NULL)", lambda i: i.call("fmi3SetDebugLogging", True, 1, (c_char_p * 1)(None))),
        ("fmi3SetDebugLogging(unknown category)", lambda i: i.call("fmi3SetDebugLogging", True, 1, (c_char_p * 1)(b"%s%n"))),
        ("fmi3GetFMUState(NULL)", lambda i: i.call("fmi3GetFMUState", None)),
        ("fmi3SetFMUState(NULL)", lambda i: i.call("fmi3SetFMUState", None)),
        ("fmi3SerializedFMUStateSize(state NULL)", lambda i: i.call("fmi3SerializedFMUStateSize", None, byref(c_size_t()))),
        ("fmi3SerializeFMUState(state NULL)", lambda i: i.call("fmi3SerializeFMUState", None, (c_uint8 * 16)(), 16)),
        ("fmi3DeserializeFMUState(bytes NULL)", lambda i: i.call("fmi3DeserializeFMUState", None, 16, byref(c_void_p()))),
        ("fmi3DeserializeFMUState(state NULL)", lambda i: i.call("fmi3DeserializeFMUState", (c_uint8 * 16)(), 16, None)),
        ("fmi3GetNumberOfVariableDependencies(NULL)", lambda i: i.call("fmi3GetNumberOfVariableDependencies", out[0], None)),
        ("fmi3GetVariableDependencies(arrays NULL)", lambda i: i.call("fmi3GetVariableDependencies", out[0], None, None, None, None, 2)),
    ]
    for what, fn in cases:
        inst = fresh()
        ctx.refused(inst, fn(inst), what)
        ctx.check(inst.st(h, h) == OK and inst.get_float64(out) == expected,
                  f"{what}: the refused call changed the trajectory [{inst.dump(2)}]")
        inst.free()
    # with holders: size NULL, bytes NULL, FreeFMUState(&NULL) is a no-op
    inst = fresh()
    s, holder = inst.get_fmu_state()
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi3SerializedFMUStateSize", holder, None), "fmi3SerializedFMUStateSize(size NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi3SerializeFMUState", holder, None, 16), "fmi3SerializeFMUState(bytes NULL)")
    ctx.status(inst, inst.call("fmi3FreeFMUState", byref(c_void_p())), {OK, ERROR}, "fmi3FreeFMUState(&NULL)")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi3FreeFMUState", None), "fmi3FreeFMUState(NULL)")
    ctx.status(inst, inst.free_fmu_state(holder), OK, "free the state")
    ctx.check(holder.value is None, "fmi3FreeFMUState did not set the state to NULL")
    # UpdateDiscreteStates with NULL out-pointers, in Event Mode
    for k in range(6):
        inst2, _ = fmi3.drive_to(fmu, "EventMode")
        inst2.clear_log()
        args = [byref(c_bool()) for _ in range(5)] + [byref(c_double())]
        args[k] = None
        ctx.refused(inst2, inst2.call("fmi3UpdateDiscreteStates", *args), f"fmi3UpdateDiscreteStates(argument {k} NULL)")
        usable(ctx, inst2, T.EVENT, 0.0, f"fmi3UpdateDiscreteStates(argument {k} NULL)")
        inst2.free()
    inst.free()


@probe("fmi3.values_arguments", models=MODELS, group="fmi3.main")
def values_arguments(ctx):
    """Wrong nValues, value references out of range or of another type, the independent variable,
    outputs and fixed parameters where not settable, non-finite values: fmi3Error with a message,
    nothing set (the values read back are those before the call)."""
    fmu = ctx.fmu
    ins, outs = fmu.float_inputs, fmu.float_outputs
    ip = fmu.int_params[0]
    bad_vrs = [fmu.max_vr + 1, 2**31, 2**32 - 1]
    for state in ("Instantiated", "InitializationMode", "EventMode", "StepMode"):
        inst, problem = fmi3.drive_to(fmu, state)
        ctx.check(problem is None, problem)
        before = inst.get_float64(ins)
        before_i = inst.get_int32([ip.valueReference])
        cases = []
        n = len(ins)
        for nv in (0, n - 1, n + 1, 2 * n, 2**40):
            cases.append((f"fmi3SetFloat64(inputs, nValues = {nv} != {n})", lambda nv=nv: inst.set_float64(ins, [0.3] * n, nv)))
            cases.append((f"fmi3GetFloat64(inputs, nValues = {nv} != {n})", lambda nv=nv: inst.get_float64(ins, nv)[0]))
        cases.append(("fmi3SetInt32(nValues = 2 != 1)", lambda: inst.set_int32([ip.valueReference], [fmu.start(ip)], 2)))
        cases.append(("fmi3GetInt32(nValues = 0 != 1)", lambda: inst.get_int32([ip.valueReference], 0)[0]))
        cases.append(("fmi3GetFloat64(nValueReferences = 2**40)",
                      lambda: inst.call("fmi3GetFloat64", fmi3.uints([0]), 2**40, fmi3.doubles([0.0]), 2**40)))
        for vr in bad_vrs:
            cases.append((f"fmi3SetFloat64([{ins[0]}, {vr}])", lambda vr=vr: inst.set_float64([ins[0], vr], [0.3, 1.0])))
            cases.append((f"fmi3GetFloat64([{vr}])", lambda vr=vr: inst.get_float64([vr])[0]))
            cases.append((f"fmi3SetInt32([{vr}])", lambda vr=vr: inst.set_int32([vr], [1])))
            cases.append((f"fmi3GetInt32([{vr}])", lambda vr=vr: inst.get_int32([vr])[0]))
        cases.append(("fmi3GetFloat64(an Int32 variable)", lambda: inst.get_float64([ip.valueReference])[0]))
        cases.append(("fmi3SetInt32(a Float64 input)", lambda: inst.set_int32([ins[0]], [1])))
        cases.append(("fmi3SetFloat64(an Int32 variable)", lambda: inst.set_float64([ip.valueReference], [1.0])))
        cases.append(("fmi3GetBoolean(vr 0)", lambda: inst.call("fmi3GetBoolean", fmi3.uints([0]), 1, (c_bool * 1)(), 1)))
        cases.append(("fmi3SetString(vr 0)", lambda: inst.call("fmi3SetString", fmi3.uints([0]), 1, (c_char_p * 1)(b"a"), 1)))
        cases.append(("fmi3GetBinary(vr 0)", lambda: inst.call("fmi3GetBinary", fmi3.uints([0]), 1, (c_size_t * 1)(), (c_void_p * 1)(), 1)))
        for v in fmu.independent:
            cases.append((f"fmi3SetFloat64(independent {v.name})", lambda v=v: inst.set_float64([ins[0], v.valueReference], [0.3, 1.0])))
        cases.append(("fmi3SetFloat64(an output)", lambda: inst.set_float64([ins[0], outs[0]], [0.3, 1.0])))
        for x in (NAN, INF, -INF):
            cases.append((f"fmi3SetFloat64(inputs, {x})", lambda x=x: inst.set_float64(ins, [0.3] * (n - 1) + [x])))
        if T.fmi_state(state) in (T.EVENT, T.STEP) and fmu.fixed_float_params:
            p = fmu.fixed_float_params[0]
            cases.append((f"fmi3SetFloat64(fixed {p.name}) after initialisation",
                          lambda p=p: inst.set_float64([ins[0], p.valueReference], [0.3, fmu.start(p)])))
            cases.append((f"fmi3SetInt32(fixed {ip.name}) after initialisation",
                          lambda: inst.set_int32([ip.valueReference], [fmu.start(ip)])))
        for what, call in cases:
            inst.clear_log()
            ctx.refused(inst, call(), f"{what} in {state}")
            ctx.check(inst.get_float64(ins) == before and inst.get_int32([ip.valueReference]) == before_i,
                      f"{what} in {state}: a refused call changed values")
        # the independent variable can be read: the current time
        for v in fmu.independent:
            s, tv = inst.get_float64([v.valueReference])
            ctx.check(s == OK and tv == [state_time(T.fmi_state(state), fmu.step)],
                      f"fmi3GetFloat64({v.name}) in {state}: {sname(s)} {tv}")
        usable(ctx, inst, T.fmi_state(state), state_time(T.fmi_state(state), fmu.step), f"values probes in {state}")
        inst.free()


@probe("fmi3.fmu_state_blobs", models=MODELS, group="fmi3.blobs", isolated=True)
def fmu_state_blobs(ctx):
    """Serialized FMU states: intact ones restore the trajectory bit for bit in another instance;
    truncated, bit-flipped, extended ones, another model's, and the FMI 2.0 binary's blob of the
    same model are refused with fmi3Error, a message and no state; and an FMI 3.0 blob is refused
    by the FMI 2.0 binary."""
    fmu = ctx.fmu
    h = fmu.step
    outs = fmu.float_outputs
    inst, problem = fmi3.drive_to(fmu, "StepMode")
    ctx.check(problem is None, problem)
    inst.set_float64(fmu.float_inputs, [0.01 * (k + 1) for k in range(len(fmu.float_inputs))])
    for k in range(1, 6):
        inst.st(k * h, h)
    s, holder = inst.get_fmu_state()
    s, blob = inst.serialize(holder)
    ctx.status(inst, s, OK, "serialize")
    ref = [(inst.st((6 + k) * h, h), inst.get_float64(outs)) for k in range(5)]
    # intact, into a fresh instance
    fresh = fmi3.Instance3(fmu)
    ds, st2 = fresh.deserialize(blob)
    ctx.status(fresh, ds, OK, "deserialize intact")
    ctx.status(fresh, fresh.set_fmu_state(st2), OK, "set the deserialized state in an Instantiated instance")
    got = [(fresh.st((6 + k) * h, h), fresh.get_float64(outs)) for k in range(5)]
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
    # another model's FMI 3.0 blob
    other_key = "ctrl3" if fmu.key == "plant3" else "plant3"
    other = fmi3.Fmu3(ctx.root, other_key)
    o, _ = fmi3.drive_to(other, "StepMode")
    s, oh = o.get_fmu_state()
    s, oblob = o.serialize(oh)
    o.free_fmu_state(oh)
    refused_blob(inst, oblob, f"deserialize a {other.ident} (FMI 3.0) blob")
    # the FMI 2.0 binary's blob of the same model, and ours given to it
    f2 = fmi.Fmu(ctx.root, fmi3.FMI2_KEY[fmu.key])
    i2, problem = fmi.drive_to(f2, "StepComplete")
    ctx.check(problem is None, problem)
    s, h2 = i2.get_fmu_state()
    s, blob2 = i2.serialize(h2)
    ctx.status(i2, s, OK, "serialize with the FMI 2.0 binary")
    refused_blob(inst, blob2, "deserialize an FMI 2.0 blob of the same model with fmi3DeserializeFMUState")
    i2.clear_log()
    ds, st3 = i2.deserialize(blob)
    ctx.refused(i2, ds, "deserialize an FMI 3.0 blob with fmi2DeSerializeFMUstate")
    # a state pointer from another instance of the other model, and one already freed
    inst.clear_log()
    s, oh2 = o.get_fmu_state()
    ctx.refused(inst, inst.set_fmu_state(oh2), f"fmi3SetFMUState with a state of {other.ident}")
    o.free_fmu_state(oh2)
    # still usable: the kept state restores the reference
    ctx.status(inst, inst.set_fmu_state(holder), OK, "set the kept state after the refusals")
    got = [(inst.st((6 + k) * h, h), inst.get_float64(outs)) for k in range(5)]
    ctx.check(got == ref, "after the refused blobs, the kept state does not reproduce the trajectory")
    inst.free_fmu_state(holder)
    i2.free_fmu_state(h2)
    for x in (inst, o, i2):
        x.free()
    ctx.info["blob_bytes"] = n


@probe("fmi3.event_mode", models=MODELS, group="fmi3.main")
def event_mode(ctx):
    """eventModeUsed = true: Event Mode after initialisation; event instants between steps do not
    change the trajectory (no events in these models); eventModeUsed = false: fmi3EnterEventMode
    refused with a message naming eventModeUsed."""
    fmu = ctx.fmu
    h = fmu.step
    outs = fmu.float_outputs

    def run(emu, events):
        inst = fmi3.Instance3(fmu, event_mode_used=emu)
        st = inst.init()
        rows = []
        for k in range(10):
            inst.set_float64(fmu.float_inputs, [0.02 * (k + 1)] * len(fmu.float_inputs))
            if events and k % 3 == 1:
                st += [inst.call("fmi3EnterEventMode"), inst.update_discrete_states()[0],
                       inst.update_discrete_states()[0], inst.call("fmi3EnterStepMode")]
            rows.append((inst.st(k * h, h), inst.get_float64(outs)))
        inst.free()
        return st, rows

    st0, ref = run(False, False)
    st1, rows = run(True, True)
    ctx.check(all(s == OK for s in st0 + st1), f"statuses {st0} {st1}")
    ctx.check(rows == ref, "event instants between steps changed the trajectory")
    inst, _ = fmi3.drive_to(fmu, "StepMode")
    inst.clear_log()
    ctx.refused(inst, inst.call("fmi3EnterEventMode"), "fmi3EnterEventMode with eventModeUsed = false")
    ctx.check(any("eventModeUsed" in m for m in inst.errors()), f"message {inst.dump(1)}")
    usable(ctx, inst, T.STEP, h, "fmi3EnterEventMode refused")
    inst.free()


@probe("fmi3.do_step_arguments", models=MODELS, group="fmi3.main")
def do_step_arguments(ctx):
    """fmi3DoStep with a wrong communication point, a non-positive or non-finite step, or past the
    stop time: fmi3Error, lastSuccessfulTime = the time reached before (unchanged)."""
    fmu = ctx.fmu
    h = fmu.step
    for t, hh in ((h + 1.0, h), (0.0, h), (NAN, h), (h, 0.0), (h, -h), (h, NAN), (h, INF), (h, -0.0)):
        inst, _ = fmi3.drive_to(fmu, "StepMode")
        inst.clear_log()
        s, ev, term, early, last = inst.step(t, hh)
        what = f"fmi3DoStep(t = {t}, h = {hh}) at time {h}"
        ctx.refused(inst, s, what)
        usable(ctx, inst, T.STEP, h, what)
        inst.free()
    inst = fmi3.Instance3(fmu)
    inst.enter(0.0, stop=2 * h)
    inst.exit()
    ctx.status(inst, inst.st(0.0, h), OK, "step within the stop time")
    inst.clear_log()
    ctx.refused(inst, inst.st(h, 2 * h), "fmi3DoStep past stopTime")
    ctx.status(inst, inst.st(h, h), OK, "step up to the stop time after the refusal")
    inst.free()
    inst = fmi3.Instance3(fmu)
    for start, stop in ((NAN, None), (INF, None), (0.0, -1.0), (0.0, NAN)):
        inst.clear_log()
        ctx.refused(inst, inst.enter(start, stop), f"fmi3EnterInitializationMode(start {start}, stop {stop})")
    ctx.check(inst.init() == [OK, OK] and inst.st(0.0, h) == OK, "usable after refused enterInitializationMode")
    inst.free()


@probe("fmi3.own_state_restorable", models=("ctrl3",), group="fmi3.main")
def own_state_restorable(ctx):
    """A state the FMU saved with fmiGetFMUState returning OK is one it restores: after absurd but
    finite inputs set before initialisation (accepted) and an initialisation that succeeds,
    fmiGetFMUState then fmiSetFMUState of that very state returns OK -- FMI 3.0 and, for the same
    core, FMI 2.0 (found by fuzz3.py: with computation_delay = 1 and qdot = -1e308,
    fmiSetFMUState returned Error "saved predictor state is not finite"). Since then the FMU refuses
    such an initialisation instead: fmiExitInitializationMode returns Error naming the non-finite
    first command and the instance stays in Initialization Mode (a valid input, then exit, succeeds);
    that refusal, and only that one, is accepted here."""
    fmu = ctx.fmu
    f2 = fmi.Fmu(ctx.root, fmi3.FMI2_KEY[fmu.key])
    vr3 = {n: v.valueReference for n, v in fmu.vars.items()}
    for delay in (0, 1):
        for name, x in (("qdot", -1e308), ("qdot", 1e308), ("q", 1e308), ("qdot", 1e200)):
            what = f"computation_delay = {delay}, {name} = {x} before initialisation"
            inst = fmi3.Instance3(fmu)
            st = [inst.set_int32([vr3["computation_delay"]], [delay]), inst.set_float64([vr3[name]], [x])] + inst.init()
            if st[:-1] == [OK] * (len(st) - 1) and st[-1] == ERROR:
                st[-1] = first_command_refused(ctx, inst, delay, f"FMI 3.0, {what}", "fmi3ExitInitializationMode",
                                               lambda: inst.set_float64([vr3[name]], [0.0]), inst.exit)
            if all(s == OK for s in st):
                s, holder = inst.get_fmu_state()
                if s == OK:
                    inst.clear_log()
                    ctx.status(inst, inst.set_fmu_state(holder), OK,
                               f"FMI 3.0, {what}: init OK, fmi3GetFMUState OK, fmi3SetFMUState(that state)")
                    inst.free_fmu_state(holder)
            inst.free()
            i2 = fmi.Instance(f2)
            st = [i2.set_int([f2.vars["computation_delay"].valueReference], [delay]),
                  i2.set_real([f2.vars[name].valueReference], [x])] + i2.init()
            if st[:-1] == [OK] * (len(st) - 1) and st[-1] == ERROR:
                st[-1] = first_command_refused(ctx, i2, delay, f"FMI 2.0, {what}", "fmi2ExitInitializationMode",
                                               lambda: i2.set_real([f2.vars[name].valueReference], [0.0]), i2.exit)
            if all(s == OK for s in st):
                s, holder = i2.get_fmu_state()
                if s == OK:
                    i2.clear_log()
                    ctx.status(i2, i2.call("fmi2SetFMUstate", holder), OK,
                               f"FMI 2.0, {what}: init OK, fmi2GetFMUstate OK, fmi2SetFMUstate(that state)")
                    i2.free_fmu_state(holder)
            i2.free()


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
