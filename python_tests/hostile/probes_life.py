"""Probes of an instance's life: terminate, reset, neighbours and threads, instantiation refusals,
NULL instances and NULL pointers, the status functions, the logger, Event Mode."""
import math
import struct
import threading
from ctypes import byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_void_p

from . import fmi
from .fmi import OK, WARNING, ERROR, sname
from .probes import NAN, probe, usable, stepping_instance, read_back, other_fmu, run_fresh, demo_inputs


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
        ctx.check(fmu.lib.fmi3DoStep(c, 0.0, fmu.step, True, None, None, None, None) == ERROR,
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
            ctx.check(fmu.lib.fmi3DoStep(c, 0.0, fmu.step, True, byref(b), byref(b), byref(b), byref(last)) == ERROR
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
