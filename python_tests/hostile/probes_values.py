"""Probes of values: non-finite, huge and tiny parameters and inputs, start and stop times, value
references (unknown, of another type, NULL, nValues), outputs and fixed parameters where not
settable, extreme initial states."""
import math
from ctypes import c_bool, c_char_p, c_size_t, c_void_p

from . import fmi
from .fmi import OK, WARNING, ERROR, sname
from .probes import NAN, INF, probe, usable, state_time, stepping_instance, read_back, set_one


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
