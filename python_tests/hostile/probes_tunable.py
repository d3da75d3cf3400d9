"""Probes of tunable parameters in every state and between steps, computation_delay and the call
order (Jacobi pattern) of the controller."""
import math

from . import fmi
from .fmi import OK, WARNING, ERROR, sname
from .probes import (NAN, INF, probe, usable, state_time, stepping_instance, reach, read_back, demo_inputs,
                     outputs_bits)


# ------------------------------------------------------------------ tunable parameters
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
    refused), tuned values through get/setFMUState and serialization, and reset."""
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
