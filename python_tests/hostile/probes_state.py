"""Probes of FMU states: get/set/serialize round trips, hostile and crafted blobs, another model's
and the other FMI version's states, states across the FMI states, a state the FMU saved is one
it restores."""
import struct
from ctypes import byref, c_size_t, c_void_p

from . import fmi, matrix
from .fmi import OK, WARNING, ERROR, sname
from .probes import probe, stepping_instance, cannot_get_set_state, other_fmu, demo_inputs, outputs_bits, step_bits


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
