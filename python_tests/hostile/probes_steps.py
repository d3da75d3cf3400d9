"""Probes of doStep: bad communication points and step sizes, the stop time, 5 s, tiny and huge
steps against a reference run."""
import math

from . import fmi
from .fmi import OK, WARNING, ERROR, sname
from .probes import NAN, INF, probe, stepping_instance, demo_inputs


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
                small = plant_reference(fmu, u, 1250, 5.0 / 1250)  # the same 5 s in 1250 steps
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
        ref = plant_reference(fmu, 0.5, 10, n * h / 10)  # the same 0.04 s in 10 steps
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
