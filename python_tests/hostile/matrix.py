"""The state matrix: every function taking an instance, called with valid arguments in every state
the FMU can reach, FMI 2.0 and FMI 3.0 alike. The table of the version (fmu.table) says whether
the call is legal; the binding (fmi2.py / fmi3.py) says why a legal call is refused anyway
(`refusal`: a capability flag false, a function not provided, nothing to report) and how to call
the functions that have no neutral name (`call_other`)."""
import math
from ctypes import byref, c_size_t, c_void_p

from . import fmi
from .fmi import OK, ERROR


def call_valid(inst, fn, t, state):
    """Call `fn` with valid arguments (for the unsupported ones: well-formed ones). Returns
    (status, extra): extra["value"] a value read, extra["expect"] (label, got, wanted) triples."""
    fmu, h = inst.fmu, inst.fmu.step
    out0, in0 = fmu.float_outputs[0], fmu.float_inputs[0]
    op = {fmu.fn(n): n for n in ("debug_logging", "enter", "exit", "terminate", "reset", "step", "get_float",
                                   "set_float", "get_int", "set_int", "get_state", "set_state", "free_state",
                                   "state_size", "serialize", "deserialize")}.get(fn)
    extra = {}
    if op == "debug_logging":
        return inst.call(fn, True, 0, None), extra
    if op == "enter":
        return inst.enter_mode(), extra
    if op in ("exit", "terminate", "reset"):
        return inst.call(fn), extra
    if op == "step":
        s = inst.step(t, h)
        if inst.step_out is not None:
            extra["expect"] = [("out-arguments", inst.step_out, (False, False, False, t + h))]
        return s, extra
    if op == "get_float":
        s, v = inst.get_float([out0])
        extra["value"] = v[0]
        return s, extra
    if op == "set_float":
        return inst.set_float([in0], [0.1]), extra
    if op == "get_int":
        s, v = inst.get_int([fmu.int_params[0].valueReference])
        return s, extra
    if op == "set_int":
        # every Integer parameter is fixed: one value before the end of initialisation, none after
        p = fmu.int_params[0]
        if fmu.table.settable(p, state):
            return inst.set_int([p.valueReference], [fmu.start(p)]), extra
        return inst.array_call("set_int", None, 0, None, 0), extra
    if op in ("get_state", "set_state", "free_state", "state_size", "serialize", "deserialize"):
        return call_state_function(inst, op), extra
    return inst.call_other(fn, t, state, extra), extra


def call_state_function(inst, op):
    """The FMU-state function `op` with valid arguments where the FMU can get, set or serialize
    states; with well-formed ones (a NULL state, a zero blob) where it cannot."""
    fmu = inst.fmu
    can_get, can_serialize = fmu.can_get_set_state, fmu.can_get_set_state and fmu.can_serialize
    if op == "get_state":
        s, holder = inst.get_fmu_state()
        if s == OK and holder.value:
            inst.free_fmu_state(holder)
        return s
    holder = c_void_p()
    if can_get:
        inst.get_fmu_state(holder)
    try:
        if op == "set_state":
            return inst.set_fmu_state(holder)
        if op == "free_state":
            return inst.free_fmu_state(holder)
        if op in ("state_size", "serialize"):
            size = c_size_t(0)
            s = inst.op("state_size", holder, byref(size))
            if op == "serialize":
                buf = (fmi.BYTE * max(size.value, 16))()
                s = inst.op("serialize", holder, buf, size.value if s == OK else 16)
            return s
        blob = (inst.serialize(holder)[1] if can_serialize else None) or b"\0" * 16
        s, h2 = inst.deserialize(blob)
        if s == OK and h2.value:
            inst.free_fmu_state(h2)
        return s
    finally:
        if holder.value:
            inst.free_fmu_state(holder)


def matrix_functions(fmu):
    return [f for f in fmu.instance_functions if f != fmu.fn("free")]


def state_matrix(state):
    from .probes import reach, usable, state_time

    def run(ctx):
        fmu = ctx.fmu
        T = fmu.table
        st = T.fmi_state(state)
        n_legal = n_illegal = 0
        for fn in matrix_functions(fmu):
            inst = reach(ctx, fmu, state)
            if inst is None:
                return
            t = state_time(fmu, st)
            inst.clear_log()
            what = f"{fn} in state {state}"
            status, extra = call_valid(inst, fn, t, st)
            legal = T.legal(fn, state, inst.event_mode_used)
            refusal = inst.refusal(fn, st, legal)
            if not legal:
                n_illegal += 1
            else:
                n_legal += 1
            if refusal is not None:
                why, allow_discard, message, always_usable = refusal
                if ctx.refused(inst, status, f"{what} ({why})", allow_discard=allow_discard) or always_usable:
                    if message is not None:
                        ctx.check(any(message(m) for m in inst.errors()),
                                  f"{what}: the message does not say {message.__doc__}: {inst.dump(1)}")
                    usable(ctx, inst, st, t, what)
            elif fn == fmu.fn("get_float") and st == T.ERROR:
                # after a failed step values are for debugging only (FMI 2.0 footnote 7): an output
                # the model cannot compute (NaN) may be refused
                ctx.status(inst, status, {OK, ERROR}, what)
                if status == OK:
                    ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                elif ctx.refused(inst, status, what):
                    usable(ctx, inst, st, t, what)
            elif ctx.status(inst, status, OK, what + " (legal)"):
                for label, got, wanted in extra.get("expect", []):
                    ctx.check(got == wanted, f"{what}: {label} = {got}, expected {wanted}")
                if "value" in extra:
                    ctx.check(not math.isnan(extra["value"]), f"{what}: OK with NaN")
                new = T.next_state(fn, st, inst.event_mode_used)
                if fn == fmu.fn("step"):
                    t += fmu.step
                if fn == fmu.fn("reset"):
                    t = 0.0
                usable(ctx, inst, new, t, what + " then")
            inst.free()
        ctx.info["legal"] = n_legal
        ctx.info["illegal"] = n_illegal
    return run
