"""Randomised FMI 3.0 call-sequence fuzzer, the FMI 3.0 twin of fuzz.py.
`python fuzz3.py ROOT MODEL SEED N_SEQUENCES` (MODEL plant3 or ctrl3; ROOT '-' extracts dist/)
runs N random sequences (3..30 calls each, eventModeUsed drawn per instance) drawn from the fmi3
functions with plausible and implausible arguments, and prints a JSON summary.

A model of the state machine (table3.py) predicts each call:
- illegal in the current state, or a function the FMU does not provide -> must be fmi3Error;
- legal, invalid arguments (wrong nValues, unknown or wrong-type value references, NULL
  pointers, non-finite values, a variable not settable in the state, a tunable value the model
  refuses after initialisation, a wrong communication point, ...)        -> must be fmi3Error;
- legal, valid arguments -> fmi3OK (fmi3Warning allowed for fmi3DoStep), except where the model
  is "tainted" by absurd but finite values, where the FMU may fail cleanly (fmi3Error; a failed
  fmi3DoStep moves to the Error state, which allows what Terminated allows).
Always: the status is one of OK/Warning/Discard/Error (never fmi3Fatal), fmi3GetFloat64 of an
output never returns NaN with fmi3OK, fmi3DoStep's out-arguments are false and lastSuccessfulTime
the time reached. A violation stops its sequence and is reported with the seed, the sequence
number and the calls that led to it.
"""
import json
import math
import pathlib
import random
import sys
import time
from ctypes import byref, c_bool, c_char_p, c_double, c_size_t, c_uint8, c_void_p

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from hostile import fmi, fmi3, table3 as T  # noqa: E402
from hostile.fmi import OK, WARNING, ERROR, sname  # noqa: E402
from hostile.fuzz import computation_delay_1, first_command_refused  # noqa: E402
from hostile.fuzz_state import FmuStateMoves, Violation  # noqa: E402

NAN, INF = float("nan"), float("inf")
PLAUSIBLE_INT = {"encoder_counts": [0, 1000, 4096], "mode": [0, 1, 2, 3, 4, 5], "reference": [0, 1],
                 "rfnn_seed": [0, 1, 7], "rfnn_learning_signal": [0, 1], "computation_delay": [0, 1]}
IMPLAUSIBLE_INT = [-1, 6, 2**31 - 1, -2**31]
PLAUSIBLE_INPUT = {"plant3": 3.0, "ctrl3": 0.5}
CALCULATED = ("output", "local")


class Model:
    def __init__(self, event_mode_used):
        self.event_mode_used = event_mode_used
        self.state = T.INST
        self.time = 0.0
        self.start = 0.0
        self.stop = None
        self.taint_params = False
        self.taint_inputs = False
        self.delay1 = False  # the controller's computation_delay is 1 (start 0; see fuzz.Model)

    def snapshot(self):
        return dict(vars(self))

    def restore(self, snap):
        self.__dict__.update(snap)

    @property
    def tainted(self):
        return self.taint_params or self.taint_inputs


def tuned(fmu, v, factor):
    """A valid value of tunable `v` (as fmi.Fmu.tuned: T_c only down, T_s only up)."""
    start = fmu.start(v)
    if start == 0.0:
        return 0.1 * factor
    if v.name == "T_c":
        factor = min(factor, 1.0 / factor)
    elif v.name == "T_s":
        factor = max(factor, 1.0 / factor)
    return start * factor


class Fuzzer(FmuStateMoves):
    STATE_FUNCTIONS = {"get": "fmi3GetFMUState", "set": "fmi3SetFMUState", "free": "fmi3FreeFMUState",
                       "size": "fmi3SerializedFMUStateSize", "serialize": "fmi3SerializeFMUState",
                       "deserialize": "fmi3DeserializeFMUState"}
    STATE_BYTE = c_uint8

    def __init__(self, fmu, seed):
        self.fmu = fmu
        self.seed = seed
        self.sequences = self.calls = 0
        self.statuses, self.by_function = {}, {}
        self.violations = []

    def sequence(self, index):
        rng = random.Random(self.seed * 1_000_003 + index)
        fmu = self.fmu
        log = []
        self.sequences += 1
        if rng.random() < 0.04:
            bad = rng.choice([dict(token=b"{bad}"), dict(token=b""), dict(name=None),
                              dict(required=[fmu.float_inputs[0]])])
            inst = fmi3.Instance3(fmu, **bad)
            self.calls += 1
            log.append(f"fmi3InstantiateCoSimulation({bad}) -> {'NULL' if not inst.c else 'instance'}")
            if inst.c:
                self.violation(index, log, "fmi3InstantiateCoSimulation with invalid arguments returned an instance")
                inst.free()
            return
        emu = rng.random() < 0.4
        name = rng.choice([b"fuzz3", b"x%s%n%d", "\u00e9t\u00e9".encode()])
        inst = fmi3.Instance3(fmu, name=name, logging_on=rng.random() < 0.5, event_mode_used=emu,
                              early_return_allowed=rng.random() < 0.3, logger="null" if rng.random() < 0.1 else "proxy")
        self.calls += 1
        log.append(f"fmi3InstantiateCoSimulation(name={name!r}, eventModeUsed={emu})")
        if not inst.c:
            self.violation(index, log, "fmi3InstantiateCoSimulation with valid arguments returned NULL")
            return
        m = Model(emu)
        handles = []
        try:
            for _ in range(rng.randint(3, 30)):
                if not self.one_call(rng, inst, m, handles, log):
                    return
        except Violation as v:
            self.violation(index, log, str(v))
        finally:
            for h, _ in handles:
                if h.value:
                    inst.free_fmu_state(h)
            inst.free()

    def violation(self, index, log, message):
        entry = {"seed": self.seed, "sequence": index, "message": message, "calls": log[-40:]}
        self.violations.append(entry if len(self.violations) < 40 else {"message": message})

    def record(self, fn, status, log, text):
        self.calls += 1
        self.statuses[sname(status)] = self.statuses.get(sname(status), 0) + 1
        self.by_function[fn] = self.by_function.get(fn, 0) + 1
        log.append(f"{text} -> {sname(status)}")
        if status not in fmi.VALID_STATUSES:
            raise Violation(f"{text}: status {status} is not OK/Warning/Discard/Error")

    def expect(self, fn, m, status, valid, uncertain=False, warning_ok=False):
        """Checks `status` against the prediction; True if the call counts as successful."""
        if not T.legal(fn, m.state, m.event_mode_used):
            if status != ERROR:
                raise Violation(f"{fn} in state {m.state} (illegal or not provided, eventModeUsed={m.event_mode_used}) "
                                f"returned {sname(status)}, expected Error")
            return False
        if not valid:
            if status != ERROR:
                raise Violation(f"{fn} in {m.state} with invalid arguments returned {sname(status)}, expected Error")
            return False
        allowed = {OK} | ({WARNING} if warning_ok else set()) | ({ERROR} if uncertain else set())
        if status not in allowed:
            raise Violation(f"{fn} in {m.state} (legal, valid arguments{', tainted' if uncertain else ''}) returned "
                            f"{sname(status)}, expected {'/'.join(sname(s) for s in sorted(allowed))}")
        return status in (OK, WARNING)

    # -------------------------------------------------------------- the calls
    def one_call(self, rng, inst, m, handles, log):
        fn = rng.choice(NATURAL[m.state]) if rng.random() < 0.45 else rng.choices(ACTIONS, WEIGHTS)[0]
        if fn == "free":
            self.calls += 1
            log.append("fmi3FreeInstance")
            for h, _ in handles:
                if h.value:
                    inst.free_fmu_state(h)
            handles.clear()
            inst.free()
            return False
        getattr(self, "do_" + fn)(rng, inst, m, handles, log)
        return True

    def do_null_instance(self, rng, inst, m, handles, log):
        target = rng.choice([f for f in fmi3.INSTANCE_FUNCTIONS if f != "fmi3FreeInstance"])
        f = getattr(self.fmu.lib, target)
        args = [0.0 if t is c_double else (None if t is c_void_p else (False if t is c_bool else 0))
                for t in f.argtypes[1:]]
        s = f(None, *args)
        self.record(target, s, log, f"{target}(NULL instance)")
        if s != ERROR:
            raise Violation(f"{target}(NULL instance) returned {sname(s)}, expected Error")

    def do_unsupported(self, rng, inst, m, handles, log):
        fn = rng.choice(sorted(T.UNSUPPORTED))
        f = getattr(self.fmu.lib, fn)
        # well-formed buffers for every pointer argument
        bufs = []
        for t in f.argtypes[1:]:
            if t is c_void_p:
                bufs.append((c_double * 4)())
            elif t is c_double:
                bufs.append(0.0)
            elif t is c_bool:
                bufs.append(True)
            else:
                bufs.append(1)
        s = f(inst.c, *bufs)
        self.record(fn, s, log, f"{fn}(...)")
        self.expect(fn, m, s, True)

    def do_debug_logging(self, rng, inst, m, handles, log):
        r = rng.random()
        if r < 0.5:
            on, n, arr, valid = rng.random() < 0.5, 0, None, True
        elif r < 0.8:
            names = rng.sample([b"logStatusError", b"logStatusWarning", b"logEvents", b"logAll"], rng.randint(1, 4))
            on, n, arr, valid = True, len(names), (c_char_p * len(names))(*names), True
        elif r < 0.9:
            on, n, arr, valid = True, 1, (c_char_p * 1)(b"%s%nbogus"), False
        else:
            on, n, arr, valid = True, 2, None, False
        s = inst.call("fmi3SetDebugLogging", on, n, arr)
        self.record("fmi3SetDebugLogging", s, log, f"fmi3SetDebugLogging(on={on}, n={n}, valid={valid})")
        self.expect("fmi3SetDebugLogging", m, s, valid)

    def do_enter_init(self, rng, inst, m, handles, log):
        start = rng.choice([0.0, 0.0, 0.5, -1.0, 1e6, NAN, INF])
        stop = rng.choice([None, None, start + 1.0, start + 100.0, start - 1.0, NAN])
        valid = math.isfinite(start) and (stop is None or (math.isfinite(stop) and stop >= start))
        s = inst.enter(start, stop)
        self.record("fmi3EnterInitializationMode", s, log, f"fmi3EnterInitializationMode(start={start}, stop={stop})")
        if self.expect("fmi3EnterInitializationMode", m, s, valid):
            m.state, m.start, m.time, m.stop = T.INIT, start, start, stop

    def _simple(self, fn, rng, inst, m, log, uncertain=False):
        s = inst.call(fn)
        self.record(fn, s, log, fn)
        return self.expect(fn, m, s, True, uncertain=uncertain)

    def do_exit_init(self, rng, inst, m, handles, log):
        fn = "fmi3ExitInitializationMode"
        s = inst.call(fn)
        self.record(fn, s, log, fn)
        # Refused also with computation_delay = 1 and absurd inputs: a non-finite first command.
        if self.expect(fn, m, s, True, uncertain=m.taint_params or (m.delay1 and m.taint_inputs)):
            m.state, m.time = T.after_exit(m.event_mode_used), m.start
        elif s == ERROR and T.legal(fn, m.state, m.event_mode_used):
            first_command_refused(inst, m, fn)

    def do_enter_event(self, rng, inst, m, handles, log):
        if self._simple("fmi3EnterEventMode", rng, inst, m, log):
            m.state = T.EVENT

    def do_enter_step(self, rng, inst, m, handles, log):
        if self._simple("fmi3EnterStepMode", rng, inst, m, log):
            m.state = T.STEP

    def do_terminate(self, rng, inst, m, handles, log):
        if self._simple("fmi3Terminate", rng, inst, m, log):
            m.state = T.TERMINATED

    def do_reset(self, rng, inst, m, handles, log):
        if self._simple("fmi3Reset", rng, inst, m, log):
            m.__init__(m.event_mode_used)

    def do_update_discrete(self, rng, inst, m, handles, log):
        null = rng.random() < 0.1
        args = [byref(c_bool(True)) for _ in range(5)] + [byref(c_double(-1.0))]
        if null:
            args[rng.randrange(6)] = None
        s = inst.call("fmi3UpdateDiscreteStates", *args)
        self.record("fmi3UpdateDiscreteStates", s, log, f"fmi3UpdateDiscreteStates({'a NULL' if null else 'valid'})")
        self.expect("fmi3UpdateDiscreteStates", m, s, not null)

    def _after_step(self, s, ok, valid, m, t, h, out):
        if ok:
            if out[:3] != [False, False, False] or out[3] != t + h:
                raise Violation(f"fmi3DoStep OK with out-arguments {out}, expected false x 3 and {t + h!r}")
            m.time = t + h
        elif s == ERROR and valid and m.state == T.STEP:
            m.state = T.ERROR  # a step that failed (tainted model)

    def do_step(self, rng, inst, m, handles, log):
        t, h, valid = m.time, rng.choice([0.004, 0.004, 0.004, 0.001, 0.002, 0.0001, 0.01, 0.1]), True
        r = rng.random()
        if r < 0.08:
            h, valid = rng.choice([0.0, -0.004, NAN, INF, -0.0]), False
        elif r < 0.16:
            t, valid = rng.choice([m.time + 1.0, m.time - 0.004, NAN, m.time + 0.5]), False
        if valid and m.stop is not None and t + h > m.stop + 1e-9 * max(abs(m.stop), 1.0):
            valid = False
        flags = [c_bool(True), c_bool(True), c_bool(True)]
        last = c_double(-12345.0)
        ptrs = [byref(f) for f in flags] + [byref(last)]
        if rng.random() < 0.04:
            ptrs[rng.randrange(4)] = None
            valid = False
        s = inst.call("fmi3DoStep", t, h, rng.random() < 0.5, *ptrs)
        self.record("fmi3DoStep", s, log, f"fmi3DoStep(t={t!r}, h={h!r}) [model t={m.time!r}]")
        ok = self.expect("fmi3DoStep", m, s, valid, uncertain=m.tainted, warning_ok=True)
        self._after_step(s, ok, valid, m, t, h, [f.value for f in flags] + [last.value])

    def do_jacobi_step(self, rng, inst, m, handles, log):
        fmu = self.fmu
        s, out = inst.get_float64(fmu.float_outputs)
        self.record("fmi3GetFloat64", s, log, "fmi3GetFloat64(all outputs) [Jacobi]")
        if self.expect("fmi3GetFloat64", m, s, True, uncertain=m.tainted or m.state == T.ERROR):
            if any(math.isnan(x) for x in out):
                raise Violation(f"fmi3GetFloat64(all outputs) returned OK with NaN: {out}")
        vals = [rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.key] for _ in fmu.float_inputs]
        s = inst.set_float64(fmu.float_inputs, vals)
        self.record("fmi3SetFloat64", s, log, f"fmi3SetFloat64(inputs, {vals}) [Jacobi]")
        self.expect("fmi3SetFloat64", m, s, True)
        h = rng.choice([0.004, 0.004, 0.001])
        if m.stop is not None and m.time + h > m.stop + 1e-9 * max(abs(m.stop), 1.0):
            return
        t = m.time
        s, ev, term, early, last = inst.step(t, h)
        self.record("fmi3DoStep", s, log, f"fmi3DoStep(t={t!r}, h={h!r}) [Jacobi]")
        ok = self.expect("fmi3DoStep", m, s, True, uncertain=m.tainted, warning_ok=True)
        self._after_step(s, ok, True, m, t, h, [ev, term, early, last])

    def _n_values(self, rng, n):
        """(nValues, valid): usually n, sometimes another count."""
        if rng.random() < 0.08:
            return rng.choice([x for x in (0, n - 1, n + 1, 2 * n + 1) if x >= 0 and x != n] or [n + 1]), False
        return n, True

    def do_get_float64(self, rng, inst, m, handles, log):
        fmu = self.fmu
        vrs = [rng.choice(fmu.floats) for _ in range(rng.choice([0, 1, 1, 2, 3]))]
        valid = True
        r = rng.random()
        if r < 0.08:
            vrs.append(rng.choice([fmu.max_vr + 1, 2**32 - 1, 2**31]))
            valid = False
        elif r < 0.14:
            vrs.append(fmu.int_params[0].valueReference)
            valid = False
        nv, ok_n = self._n_values(rng, len(vrs))
        if r > 0.96 and vrs:
            s = inst.call("fmi3GetFloat64", None, len(vrs), fmi3.doubles([0.0] * len(vrs)), len(vrs))
            self.record("fmi3GetFloat64", s, log, f"fmi3GetFloat64(vr=NULL, n={len(vrs)})")
            self.expect("fmi3GetFloat64", m, s, False)
            return
        out = fmi3.doubles([0.0] * max(len(vrs), nv))
        s = inst.call("fmi3GetFloat64", fmi3.uints(vrs), len(vrs), out, nv)
        self.record("fmi3GetFloat64", s, log, f"fmi3GetFloat64({vrs}, nValues={nv})")
        # Outputs and calculated locals (the plant's state derivatives) need a model the
        # parameters and inputs allow; neither may be NaN with fmi3OK.
        outputs = any(v in fmu.by_vr and fmu.by_vr[v].causality in CALCULATED for v in vrs)
        uncertain = outputs and (m.tainted or m.state == T.ERROR)
        if self.expect("fmi3GetFloat64", m, s, valid and ok_n, uncertain=uncertain):
            for v, x in zip(vrs, list(out)):
                if fmu.by_vr[v].causality in CALCULATED and math.isnan(x):
                    raise Violation(f"fmi3GetFloat64({vrs}) returned OK with NaN for {fmu.by_vr[v].causality} "
                                    f"{fmu.by_vr[v].name}")

    def do_set_float64(self, rng, inst, m, handles, log):
        fmu = self.fmu
        after_init = m.state in (T.EVENT, T.STEP)
        vrs, vals = [], []
        valid, taint_p, taint_i = True, False, False
        refused_tuning = {}
        for _ in range(rng.choice([0, 1, 1, 2, 3])):
            r = rng.random()
            if fmu.tunable_float_params and r < 0.25:
                p = rng.choice(fmu.tunable_float_params)
                x = tuned(fmu, p, rng.uniform(0.5, 2.0))
                refused_tuning[p.valueReference] = False
                rr = rng.random()
                if rr < 0.07:
                    x, valid = rng.choice([NAN, INF, -INF]), False
                elif rr < 0.17:
                    x = rng.choice([-1.0, -1e-3, -1e308])  # every tunable is > 0 or >= 0
                    if after_init:
                        refused_tuning[p.valueReference] = True
                    else:
                        taint_p = True
                vrs.append(p.valueReference)
                vals.append(x)
            elif r < 0.6:
                vr = rng.choice(fmu.float_inputs)
                rr = rng.random()
                if rr < 0.05:
                    x, valid = rng.choice([NAN, INF, -INF]), False
                elif rr < 0.1:
                    x, taint_i = rng.choice([1e308, -1e308, 1e200]), True
                else:
                    x = rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.key]
                vrs.append(vr)
                vals.append(x)
            elif r < 0.75 and fmu.fixed_float_params:
                p = rng.choice(fmu.fixed_float_params)
                vrs.append(p.valueReference)
                vals.append(fmu.start(p))
                if after_init:
                    valid = False
            elif r < 0.85:
                vrs.append(rng.choice(fmu.float_outputs + [v.valueReference for v in fmu.independent]))
                vals.append(0.5)
                valid = False
            else:
                vrs.append(rng.choice([fmu.max_vr + 1, 2**32 - 1, fmu.int_params[0].valueReference]))
                vals.append(1.0)
                valid = False
        if any(refused_tuning.values()):
            valid = False
        nv, ok_n = self._n_values(rng, len(vrs))
        buf = fmi3.doubles(vals + [0.0] * max(0, nv - len(vals)))
        s = inst.call("fmi3SetFloat64", fmi3.uints(vrs), len(vrs), buf, nv)
        self.record("fmi3SetFloat64", s, log, f"fmi3SetFloat64({vrs}, {vals}, nValues={nv})")
        if self.expect("fmi3SetFloat64", m, s, valid and ok_n):
            m.taint_params |= taint_p
            m.taint_inputs |= taint_i

    def do_int32(self, rng, inst, m, handles, log):
        fmu = self.fmu
        if rng.random() < 0.4:
            vrs = [rng.choice(fmu.int_params).valueReference for _ in range(rng.choice([0, 1, 2]))]
            valid = True
            if rng.random() < 0.15:
                vrs.append(rng.choice([fmu.float_outputs[0], fmu.max_vr + 1, 2**32 - 1]))
                valid = False
            nv, ok_n = self._n_values(rng, len(vrs))
            out = fmi3.int32s([0] * max(len(vrs), nv))
            s = inst.call("fmi3GetInt32", fmi3.uints(vrs), len(vrs), out, nv)
            self.record("fmi3GetInt32", s, log, f"fmi3GetInt32({vrs}, nValues={nv})")
            self.expect("fmi3GetInt32", m, s, valid and ok_n)
            return
        vrs, vals, valid, taint = [], [], True, False
        for _ in range(rng.choice([0, 1, 1, 2])):
            if rng.random() < 0.85:
                p = rng.choice(fmu.int_params)
                vrs.append(p.valueReference)
                if rng.random() < 0.8:
                    vals.append(rng.choice(PLAUSIBLE_INT.get(p.name, [fmu.start(p)])))
                else:
                    vals.append(rng.choice(IMPLAUSIBLE_INT))
                    taint = True
                if m.state in (T.EVENT, T.STEP):
                    valid = False  # every Int32 parameter is fixed
            else:
                vrs.append(rng.choice([fmu.float_inputs[0], fmu.max_vr + 1, 2**32 - 1]))
                vals.append(1)
                valid = False
        nv, ok_n = self._n_values(rng, len(vrs))
        s = inst.call("fmi3SetInt32", fmi3.uints(vrs), len(vrs), fmi3.int32s(vals + [0] * max(0, nv - len(vals))), nv)
        self.record("fmi3SetInt32", s, log, f"fmi3SetInt32({vrs}, {vals}, nValues={nv})")
        if self.expect("fmi3SetInt32", m, s, valid and ok_n):
            m.taint_params |= taint
            m.delay1 = computation_delay_1(fmu, vrs, vals, m.delay1)

    def do_other_types(self, rng, inst, m, handles, log):
        t = rng.choice([x for x in fmi3.VALUE_TYPES + ["Binary"] if x not in ("Float64", "Int32")])
        fn = rng.choice(["fmi3Get", "fmi3Set"]) + t
        n = 0 if rng.random() < 0.6 else rng.choice([1, 2])
        if t == "Binary":
            s = inst.call(fn, fmi3.uints([0, 1]) if n else None, n, (c_size_t * 2)() if n else None,
                          (c_void_p * 2)() if n else None, n)
        else:
            s = inst.call(fn, fmi3.uints([0, 1]) if n else None, n, (c_double * 2)() if n else None, n)
        self.record(fn, s, log, f"{fn}(nvr={n})")
        self.expect(fn, m, s, n == 0)

    def do_dependencies(self, rng, inst, m, handles, log):
        fmu = self.fmu
        vr = rng.choice(fmu.float_outputs + [fmu.max_vr + 1])
        n = c_size_t(99)
        s = inst.call("fmi3GetNumberOfVariableDependencies", vr, byref(n))
        self.record("fmi3GetNumberOfVariableDependencies", s, log, f"fmi3GetNumberOfVariableDependencies({vr})")
        self.expect("fmi3GetNumberOfVariableDependencies", m, s, vr in fmu.float_outputs)

    # FMU state
    # The FMU-state moves (hostile/fuzz_state.py).
    do_get_state = FmuStateMoves.state_get
    do_set_state = FmuStateMoves.state_set
    do_free_state = FmuStateMoves.state_free
    do_serialize = FmuStateMoves.state_serialize

NATURAL = {
    T.INST: ["enter_init", "enter_init", "set_float64", "int32"],
    T.INIT: ["exit_init", "exit_init", "set_float64", "get_float64", "int32"],
    T.EVENT: ["update_discrete", "enter_step", "enter_step", "set_float64", "get_float64", "get_state"],
    T.STEP: ["step", "step", "step", "jacobi_step", "set_float64", "set_float64", "get_float64", "enter_event",
             "get_state", "set_state", "terminate"],
    T.TERMINATED: ["reset", "get_float64", "set_state"],
    T.ERROR: ["reset", "get_float64", "set_state", "get_state"],
}

ACTIONS, WEIGHTS = zip(*[
    ("debug_logging", 2), ("enter_init", 6), ("exit_init", 6), ("enter_event", 3), ("enter_step", 3),
    ("update_discrete", 3), ("terminate", 3), ("reset", 2), ("step", 14), ("jacobi_step", 4), ("get_float64", 8),
    ("set_float64", 9), ("int32", 4), ("other_types", 2), ("dependencies", 1), ("unsupported", 3),
    ("get_state", 3), ("set_state", 3), ("free_state", 2), ("serialize", 3), ("free", 1), ("null_instance", 1),
])


def main(argv):
    root, model, seed, n = argv[1], argv[2], int(argv[3]), int(argv[4])
    if root == "-":
        root = fmi.extract_all()
    fmu = fmi3.Fmu3(root, model)
    fz = Fuzzer(fmu, seed)
    t0 = time.perf_counter()
    for i in range(n):
        if i % 100 == 0:
            sys.stderr.write(f"SEQ {i}\n")
        fz.sequence(i)
    print(json.dumps({"model": model, "seed": seed, "sequences": fz.sequences, "calls": fz.calls,
                      "statuses": fz.statuses, "by_function": fz.by_function,
                      "n_violations": len(fz.violations), "violations": fz.violations[:40],
                      "seconds": round(time.perf_counter() - t0, 2)}, default=repr))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
