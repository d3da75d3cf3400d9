"""Randomised FMI call-sequence fuzzer. `python fuzz.py ROOT MODEL SEED N_SEQUENCES` runs N random
sequences (3..30 calls each, drawn from all FMI 2.0 functions with plausible and implausible
arguments) against one FMU and prints a JSON summary. The alphabet includes sets of tunable
parameters (valid, refused by the model, non-finite; in every state), computation_delay among the
Integer parameters, and "fmi2JacobiStep": a Jacobi master's communication point (read every
output, then set new inputs, then doStep), mixed freely with ordinary Gauss-Seidel-like calls.

A model of the state machine (table.py) predicts each call:
- illegal in the current state                      -> must be fmi2Error;
- legal, but a capability is false                  -> must be fmi2Error;
- legal, invalid arguments                          -> must be fmi2Error (fmi2Discard allowed for status queries);
  a parameter not settable in the state (a fixed one after initialisation) or a tunable value the
  model refuses after initialisation (every tunable parameter is > 0 or >= 0) counts as invalid;
- legal, valid arguments                            -> must not be fmi2Error, except where the model is
  "tainted" by absurd but finite values (1e308 inputs, parameters far from their start), where the
  FMU may fail cleanly (fmi2Error; a failed doStep moves to the Error state).
Always: the status is one of OK/Warning/Discard/Error, and fmi2GetReal of an output never returns NaN
with fmi2OK. A violation stops its sequence (the model can no longer predict) and is reported with
the seed, the sequence number and the calls that led to it.
"""
import json
import math
import pathlib
import random
import sys
import time
from ctypes import byref, c_char_p, c_double, c_int, c_void_p

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from hostile import fmi, table as T  # noqa: E402
from hostile.fmi import OK, WARNING, DISCARD, ERROR, sname  # noqa: E402
from hostile.probes import capability_refusal  # noqa: E402
from hostile.fuzz_state import FmuStateMoves, Violation  # noqa: E402

NAN, INF = float("nan"), float("inf")

PLAUSIBLE_INT = {"encoder_counts": [0, 1000, 4096], "mode": [0, 1, 2], "reference": [0, 1],
                 "rfnn_seed": [0, 1, 7, 12345], "rfnn_learning_signal": [0, 1], "computation_delay": [0, 1]}
IMPLAUSIBLE_INT = [-1, 2, 3, 2**31 - 1, -2**31]  # refused at fmi2ExitInitializationMode by some parameters
PLAUSIBLE_INPUT = {"plant": 3.0, "ctrl": 0.5}


class Model:
    def __init__(self):
        self.state = T.INST
        self.time = 0.0
        self.start = 0.0
        self.stop = None
        self.taint_params = False  # parameters far from plausible: exitInitializationMode may fail
        self.taint_inputs = False  # absurd finite inputs: doStep / getReal may fail
        # the controller's computation_delay is 1 (start 0): then absurd inputs set before the end of
        # initialisation may make the first command non-finite, refused by exitInitializationMode
        self.delay1 = False

    def snapshot(self):
        return dict(vars(self))

    def restore(self, snap):
        self.__dict__.update(snap)

    @property
    def tainted(self):
        return self.taint_params or self.taint_inputs


def computation_delay_1(fmu, vrs, vals, before):
    """Whether computation_delay is 1 after a successful set of the Integer/Int32 `vrs` to `vals`."""
    var = fmu.vars.get("computation_delay")
    for vr, x in zip(vrs, vals):
        if var is not None and vr == var.valueReference:
            before = x == 1
    return before


def first_command_refused(inst, m, fn):
    """A refused exitInitializationMode of a model whose only taint is absurd inputs with
    computation_delay = 1 must be that refusal (a non-finite first command), saying so."""
    if m.taint_params or getattr(inst, "logger", "proxy") != "proxy":
        return
    if not any("with computation_delay = 1 the first command" in e for e in inst.errors()[-1:]):
        raise Violation(f"{fn} refused (computation_delay = 1, absurd inputs) without naming the first command: "
                        f"{inst.errors()[-1:]}")


class Fuzzer(FmuStateMoves):
    STATE_FUNCTIONS = {"get": "fmi2GetFMUstate", "set": "fmi2SetFMUstate", "free": "fmi2FreeFMUstate",
                       "size": "fmi2SerializedFMUstateSize", "serialize": "fmi2SerializeFMUstate",
                       "deserialize": "fmi2DeSerializeFMUstate"}
    STATE_BYTE = fmi.ctypes_char
    PROBES_SIZE_OF_NULL = True

    def __init__(self, fmu, seed):
        self.fmu = fmu
        self.seed = seed
        self.sequences = 0
        self.calls = 0
        self.statuses = {}
        self.by_function = {}
        self.violations = []
        self.refused_instantiations = 0

    # -------------------------------------------------------------- one sequence
    def sequence(self, index):
        rng = random.Random(self.seed * 1_000_003 + index)
        fmu = self.fmu
        log = []
        self.sequences += 1
        kind = rng.random()
        name = rng.choice([b"fuzz", b"x%s%n%d", b"", "\u00e9t\u00e9".encode()])
        if kind < 0.04:
            # fmuType 2 is no interface type (0, Model Exchange, is valid for the plant).
            bad = rng.choice([dict(guid=b"{bad}"), dict(fmu_type=2), dict(name=None), dict(guid=b"")])
            inst = fmi.Instance(fmu, **bad)
            log.append(f"fmi2Instantiate({bad}) -> {'NULL' if not inst.c else 'instance'}")
            self.calls += 1
            if inst.c:
                self.violation(index, log, "fmi2Instantiate with invalid arguments returned an instance")
                inst.free()
            self.refused_instantiations += 1
            return
        inst = fmi.Instance(fmu, name=name, logging_on=rng.choice([0, 1]),
                            logger="null" if rng.random() < 0.1 else "proxy")
        self.calls += 1
        log.append(f"fmi2Instantiate(name={name!r})")
        if not inst.c:
            self.violation(index, log, "fmi2Instantiate with valid arguments returned NULL")
            return
        m = Model()
        handles = []  # [c_void_p, snapshot]
        n = rng.randint(3, 30)
        try:
            for _ in range(n):
                if not self.one_call(rng, inst, m, handles, log):
                    return  # instance freed
        except Violation as v:
            self.violation(index, log, str(v))
        finally:
            for h, _ in handles:
                if h.value:
                    inst.free_fmu_state(h)
            inst.free()

    def violation(self, index, log, message):
        if len(self.violations) < 40:
            self.violations.append({"seed": self.seed, "sequence": index, "message": message, "calls": log[-40:]})
        else:
            self.violations.append({"message": message})

    def record(self, fn, status, log, text):
        self.calls += 1
        self.statuses[sname(status)] = self.statuses.get(sname(status), 0) + 1
        self.by_function[fn] = self.by_function.get(fn, 0) + 1
        log.append(f"{text} -> {sname(status)}")
        if status not in fmi.VALID_STATUSES:
            raise Violation(f"{text}: status {status} is not OK/Warning/Discard/Error")

    def expect(self, fn, m, status, valid, uncertain=False, discard_ok=False, warning_ok=False):
        """Checks `status` against the prediction; returns True if the call counts as successful."""
        legal = m.state in T.LEGAL[fn]
        if not legal:
            if status != ERROR:
                raise Violation(f"{fn} in state {m.state} (illegal) returned {sname(status)}, expected Error")
            return False
        if capability_refusal(self.fmu, fn):
            if status != ERROR:
                raise Violation(f"{fn}: capability false, returned {sname(status)}, expected Error")
            return False
        if not valid:
            if status == ERROR or (discard_ok and status == DISCARD):
                return False
            raise Violation(f"{fn} in {m.state} with invalid arguments returned {sname(status)}, expected Error")
        allowed = {OK} | ({WARNING} if warning_ok else set()) | ({DISCARD} if discard_ok else set())
        if uncertain:
            allowed |= {ERROR}
        if status not in allowed:
            raise Violation(f"{fn} in {m.state} (legal, valid arguments{', tainted' if uncertain else ''}) "
                            f"returned {sname(status)}, expected {'/'.join(sname(s) for s in sorted(allowed))}")
        return status in (OK, WARNING)

    # -------------------------------------------------------------- one call
    def one_call(self, rng, inst, m, handles, log):
        fmu = self.fmu
        if rng.random() < 0.45:
            fn = rng.choice(NATURAL[m.state])  # keep sequences moving through the states
        else:
            fn = rng.choices(FUNCTIONS, WEIGHTS)[0]
        if fn == "null_component":
            target = rng.choice([f for f in fmi.COMPONENT_FUNCTIONS if f != "fmi2FreeInstance"])
            f = getattr(fmu.lib, target)
            args = [0.0 if t is c_double else (None if t is c_void_p else 0) for t in f.argtypes[1:]]
            s = f(None, *args)
            self.record(target, s, log, f"{target}(NULL component)")
            if s != ERROR:
                raise Violation(f"{target}(NULL component) returned {sname(s)}, expected Error")
            return True
        if fn == "fmi2FreeInstance":
            log.append("fmi2FreeInstance")
            self.calls += 1
            for h, _ in handles:
                if h.value:
                    inst.free_fmu_state(h)
            handles.clear()
            inst.free()
            return False
        getattr(self, "do_" + fn[4:])(rng, inst, m, handles, log)
        return True

    def do_SetDebugLogging(self, rng, inst, m, handles, log):
        r = rng.random()
        if r < 0.5:
            on, n, arr, valid = rng.choice([0, 1]), 0, None, True
        elif r < 0.8:
            names = rng.sample([b"logStatusError", b"logStatusWarning", b"logEvents", b"logAll"], rng.randint(1, 4))
            on, n, arr, valid = 1, len(names), (c_char_p * len(names))(*names), True
        elif r < 0.9:
            on, n, arr, valid = 1, 1, (c_char_p * 1)(b"%s%nbogus"), False
        else:
            on, n, arr, valid = 1, 2, None, False
        s = inst.call("fmi2SetDebugLogging", on, n, arr)
        self.record("fmi2SetDebugLogging", s, log, f"fmi2SetDebugLogging(on={on}, n={n}, valid={valid})")
        self.expect("fmi2SetDebugLogging", m, s, valid)

    def do_SetupExperiment(self, rng, inst, m, handles, log):
        start = rng.choice([0.0, 0.0, 0.5, -1.0, 1e6, NAN, INF])
        stop = rng.choice([None, None, start + 1.0, start + 100.0, start - 1.0, NAN])
        valid = math.isfinite(start) and (stop is None or (math.isfinite(stop) and stop >= start))
        s = inst.setup(start, stop)
        self.record("fmi2SetupExperiment", s, log, f"fmi2SetupExperiment(start={start}, stop={stop})")
        if self.expect("fmi2SetupExperiment", m, s, valid):
            m.start, m.time, m.stop = start, start, stop

    def do_EnterInitializationMode(self, rng, inst, m, handles, log):
        s = inst.enter()
        self.record("fmi2EnterInitializationMode", s, log, "fmi2EnterInitializationMode")
        if self.expect("fmi2EnterInitializationMode", m, s, True):
            m.state = T.INIT

    def do_ExitInitializationMode(self, rng, inst, m, handles, log):
        s = inst.exit()
        self.record("fmi2ExitInitializationMode", s, log, "fmi2ExitInitializationMode")
        first_command = m.delay1 and m.taint_inputs
        if self.expect("fmi2ExitInitializationMode", m, s, True, uncertain=m.taint_params or first_command):
            m.state = T.COMPLETE
            m.time = m.start
        elif s == ERROR and T.legal("fmi2ExitInitializationMode", m.state):
            first_command_refused(inst, m, "fmi2ExitInitializationMode")

    def do_Terminate(self, rng, inst, m, handles, log):
        s = inst.terminate()
        self.record("fmi2Terminate", s, log, "fmi2Terminate")
        if self.expect("fmi2Terminate", m, s, True):
            m.state = T.TERMINATED

    def do_Reset(self, rng, inst, m, handles, log):
        s = inst.reset()
        self.record("fmi2Reset", s, log, "fmi2Reset")
        if self.expect("fmi2Reset", m, s, True):
            m.__init__()

    def _vrs(self, rng, pool):
        n = rng.choice([0, 1, 1, 2, 3])
        return [rng.choice(pool) for _ in range(n)] if pool else []

    def do_GetReal(self, rng, inst, m, handles, log):
        fmu = self.fmu
        reals = [v.valueReference for v in fmu.md.modelVariables if v.type == "Real"]
        vrs = self._vrs(rng, reals)
        valid = True
        r = rng.random()
        if r < 0.08:
            vrs.append(rng.choice([fmu.n_vr, 2**32 - 1, 2**31]))
            valid = False
        elif r < 0.14 and fmu.int_params:
            vrs.append(fmu.int_params[0].valueReference)
            valid = False
        if r > 0.95:
            s = inst.call("fmi2GetReal", None, max(len(vrs), 1), fmi.doubles([0.0]))
            self.record("fmi2GetReal", s, log, f"fmi2GetReal(vr=NULL, nvr={max(len(vrs), 1)})")
            self.expect("fmi2GetReal", m, s, False)
            return
        s, vals = inst.get_real(vrs)
        self.record("fmi2GetReal", s, log, f"fmi2GetReal({vrs})")
        # Outputs and calculated locals (the state derivatives) need a model the parameters allow.
        outputs = any(fmu.by_vr.get(v) is not None and fmu.by_vr[v].causality in ("output", "local") for v in vrs)
        uncertain = outputs and (m.tainted or m.state == T.ERROR)
        if self.expect("fmi2GetReal", m, s, valid, uncertain=uncertain or m.state == T.ERROR):
            for v, x in zip(vrs, vals):
                if fmu.by_vr[v].causality in ("output", "local") and math.isnan(x):
                    raise Violation(f"fmi2GetReal({vrs}) returned OK with NaN for {fmu.by_vr[v].causality} "
                                    f"{fmu.by_vr[v].name}")

    def do_GetInteger(self, rng, inst, m, handles, log):
        fmu = self.fmu
        vrs = self._vrs(rng, [v.valueReference for v in fmu.int_params])
        valid = True
        if rng.random() < 0.15:
            vrs.append(rng.choice([fmu.real_outputs[0], fmu.n_vr, 2**32 - 1]))
            valid = False
        s, _ = inst.get_int(vrs)
        self.record("fmi2GetInteger", s, log, f"fmi2GetInteger({vrs})")
        self.expect("fmi2GetInteger", m, s, valid)

    def _no_vars(self, fn, rng, inst, m, log):
        if rng.random() < 0.6:
            s = inst.call(fn, None, 0, None)
            self.record(fn, s, log, f"{fn}(nvr=0, NULL)")
            self.expect(fn, m, s, True)
        else:
            arr = (c_char_p * 2)(b"a", b"b") if "String" in fn else fmi.ints([1, 0])
            s = inst.call(fn, fmi.uints([0, 1]), rng.choice([1, 2]), arr)
            self.record(fn, s, log, f"{fn}(nvr>0)")
            self.expect(fn, m, s, False)

    def do_GetBoolean(self, rng, inst, m, handles, log):
        self._no_vars("fmi2GetBoolean", rng, inst, m, log)

    def do_GetString(self, rng, inst, m, handles, log):
        self._no_vars("fmi2GetString", rng, inst, m, log)

    def do_SetBoolean(self, rng, inst, m, handles, log):
        self._no_vars("fmi2SetBoolean", rng, inst, m, log)

    def do_SetString(self, rng, inst, m, handles, log):
        self._no_vars("fmi2SetString", rng, inst, m, log)

    def do_SetReal(self, rng, inst, m, handles, log):
        fmu = self.fmu
        initialized = m.state == T.COMPLETE
        vrs, vals = [], []
        valid = True
        taint_p = taint_i = False
        uncertain = False
        refused_tuning = {}  # vr -> the model refuses its (last) value: duplicates apply in order
        for _ in range(rng.choice([0, 1, 1, 2, 3])):
            r = rng.random()
            if fmu.tunable_real_params and r < 0.2:
                # a tunable parameter: settable in Instantiated, InitializationMode and StepComplete
                p = rng.choice(fmu.tunable_real_params)
                vr = p.valueReference
                x = fmu.tuned(p, rng.uniform(0.5, 2.0))
                refused_tuning[vr] = False
                rr = rng.random()
                if rr < 0.07:
                    x = rng.choice([NAN, INF, -INF])
                    valid = False
                elif rr < 0.17:
                    # every tunable parameter is > 0 or >= 0: refused at once after initialisation,
                    # by fmi2ExitInitializationMode before it
                    x = rng.choice([-1.0, -1e-3, -1e308])
                    if initialized:
                        refused_tuning[vr] = True
                    else:
                        taint_p = True
                elif rr < 0.22 and p.name != "T_c":
                    x = fmu.start(p) * 1e6 + 1.0  # absurd but accepted (T_c <= T_s kept): the steps may fail
                    taint_p = True
                if initialized and m.taint_params:
                    uncertain = True  # other parameters already far from plausible
            elif r < 0.55:
                vr = rng.choice(fmu.real_inputs)
                x = rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.key]
                rr = rng.random()
                if rr < 0.08:
                    x = rng.choice([NAN, INF, -INF])
                    valid = False
                elif rr < 0.16:
                    x = rng.choice([1e308, -1e308, 1e200, 1e12])
                    taint_i = True
            elif r < 0.85:
                p = rng.choice(fmu.fixed_real_params)
                vr = p.valueReference
                start = fmu.start(p)
                x = start * rng.uniform(0.9, 1.1)
                rr = rng.random()
                if rr < 0.07:
                    x = rng.choice([NAN, INF])
                    valid = False
                elif rr < 0.2:
                    x = rng.choice([0.0, -1.0, 1e308, 1e-3, 1e3])
                    taint_p = True
                elif p.name in ("integrator_tolerance",):
                    x = start
                elif start == 0.0:  # q0, qdot0, z0 of the plant; k1 (>= 0) of the controller
                    x = rng.uniform(-0.01, 0.01) if fmu.key == "plant" else rng.uniform(0.0, 0.1)
                if initialized:
                    valid = False
            elif r < 0.93:
                vr = rng.choice(fmu.real_outputs)
                x = 0.5
                valid = False
            else:
                vr = rng.choice([fmu.n_vr, 2**32 - 1, fmu.int_params[0].valueReference])
                x = 1.0
                valid = False
            vrs.append(vr)
            vals.append(x)
        if any(refused_tuning.values()):
            valid = False
        if vrs and rng.random() < 0.03:
            s = inst.call("fmi2SetReal", fmi.uints(vrs), len(vrs), None)
            self.record("fmi2SetReal", s, log, f"fmi2SetReal({vrs}, value=NULL)")
            self.expect("fmi2SetReal", m, s, False)
            return
        s = inst.set_real(vrs, vals)
        self.record("fmi2SetReal", s, log, f"fmi2SetReal({vrs}, {vals})")
        if self.expect("fmi2SetReal", m, s, valid, uncertain=uncertain):
            m.taint_params |= taint_p
            m.taint_inputs |= taint_i

    def do_SetInteger(self, rng, inst, m, handles, log):
        fmu = self.fmu
        vrs, vals = [], []
        valid = True
        taint = False
        for _ in range(rng.choice([0, 1, 1, 2])):
            if rng.random() < 0.85:
                p = rng.choice(fmu.int_params)
                vrs.append(p.valueReference)
                if rng.random() < 0.8:
                    vals.append(rng.choice(PLAUSIBLE_INT.get(p.name, [fmu.start(p)])))
                else:
                    vals.append(rng.choice(IMPLAUSIBLE_INT))
                    taint = True
                if m.state == T.COMPLETE:
                    valid = False
            else:
                vrs.append(rng.choice([fmu.real_inputs[0], fmu.n_vr, 2**32 - 1]))
                vals.append(1)
                valid = False
        s = inst.set_int(vrs, vals)
        self.record("fmi2SetInteger", s, log, f"fmi2SetInteger({vrs}, {vals})")
        if self.expect("fmi2SetInteger", m, s, valid):
            m.taint_params |= taint
            m.delay1 = computation_delay_1(fmu, vrs, vals, m.delay1)

    def do_DoStep(self, rng, inst, m, handles, log):
        fmu = self.fmu
        hs_valid = [0.004, 0.004, 0.004, 0.001, 0.002, 0.0001, 0.01, 0.1]
        t, h, valid = m.time, rng.choice(hs_valid), True
        if rng.random() < 0.02:
            h = rng.choice([1.0, 5.0])
        r = rng.random()
        if r < 0.08:
            h, valid = rng.choice([0.0, -0.004, NAN, INF, -0.0]), False
        elif r < 0.16:
            t, valid = rng.choice([m.time + 1.0, m.time - 0.004, NAN, m.time + 0.5]), False
        if valid and m.stop is not None and t + h > m.stop + 1e-9 * max(abs(m.stop), 1.0):
            valid = False
        s = inst.step(t, h)
        self.record("fmi2DoStep", s, log, f"fmi2DoStep(t={t!r}, h={h!r}) [model t={m.time!r}]")
        ok = self.expect("fmi2DoStep", m, s, valid, uncertain=m.tainted, warning_ok=True)
        if ok:
            m.time = t + h
        elif s == ERROR and valid and m.state == T.COMPLETE:
            m.state = T.ERROR  # a step that failed (tainted model): the Error state

    def do_JacobiStep(self, rng, inst, m, handles, log):
        """A Jacobi master's communication point: read every output, then set new plausible inputs,
        then doStep(t, h). Statuses as for fmi2DoStep (the controller with computation_delay = 0
        returns fmi2Warning and logs the call-order diagnostic once)."""
        fmu = self.fmu
        s, out = inst.get_real(fmu.real_outputs)
        self.record("fmi2GetReal", s, log, "fmi2GetReal(all outputs) [Jacobi]")
        if self.expect("fmi2GetReal", m, s, True, uncertain=m.tainted or m.state == T.ERROR):
            if any(math.isnan(x) for x in out):
                raise Violation(f"fmi2GetReal(all outputs) returned OK with NaN: {out}")
        vals = [rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.key] for _ in fmu.real_inputs]
        s = inst.set_real(fmu.real_inputs, vals)
        self.record("fmi2SetReal", s, log, f"fmi2SetReal(inputs, {vals}) [Jacobi]")
        self.expect("fmi2SetReal", m, s, True)
        h = rng.choice([0.004, 0.004, 0.001])
        if m.stop is not None and m.time + h > m.stop + 1e-9 * max(abs(m.stop), 1.0):
            return
        s = inst.step(m.time, h)
        self.record("fmi2DoStep", s, log, f"fmi2DoStep(t={m.time!r}, h={h!r}) [Jacobi]")
        if self.expect("fmi2DoStep", m, s, True, uncertain=m.tainted, warning_ok=True):
            m.time = m.time + h
        elif s == ERROR and m.state == T.COMPLETE:
            m.state = T.ERROR

    def do_CancelStep(self, rng, inst, m, handles, log):
        s = inst.call("fmi2CancelStep")
        self.record("fmi2CancelStep", s, log, "fmi2CancelStep")
        self.expect("fmi2CancelStep", m, s, True)

    def do_GetDirectionalDerivative(self, rng, inst, m, handles, log):
        fmu = self.fmu
        res = fmi.doubles([0.0])
        s = inst.call("fmi2GetDirectionalDerivative", fmi.uints([fmu.real_outputs[0]]), 1,
                      fmi.uints([fmu.real_inputs[0]]), 1, fmi.doubles([1.0]), res)
        self.record("fmi2GetDirectionalDerivative", s, log, "fmi2GetDirectionalDerivative")
        self.expect("fmi2GetDirectionalDerivative", m, s, True)

    def do_SetRealInputDerivatives(self, rng, inst, m, handles, log):
        s = inst.call("fmi2SetRealInputDerivatives", fmi.uints([self.fmu.real_inputs[0]]), 1, fmi.ints([1]),
                      fmi.doubles([0.0]))
        self.record("fmi2SetRealInputDerivatives", s, log, "fmi2SetRealInputDerivatives")
        self.expect("fmi2SetRealInputDerivatives", m, s, True)

    def do_GetRealOutputDerivatives(self, rng, inst, m, handles, log):
        s = inst.call("fmi2GetRealOutputDerivatives", fmi.uints([self.fmu.real_outputs[0]]), 1, fmi.ints([1]),
                      fmi.doubles([0.0]))
        self.record("fmi2GetRealOutputDerivatives", s, log, "fmi2GetRealOutputDerivatives")
        self.expect("fmi2GetRealOutputDerivatives", m, s, True)

    def do_GetStatus(self, rng, inst, m, handles, log):
        fn = rng.choice(["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
                         "fmi2GetStringStatus"])
        holder = {"fmi2GetRealStatus": c_double(-1.0), "fmi2GetStringStatus": c_char_p()}.get(fn, c_int(-7))
        natural = {"fmi2GetStatus": 0, "fmi2GetRealStatus": 2, "fmi2GetIntegerStatus": 0,
                   "fmi2GetBooleanStatus": 3, "fmi2GetStringStatus": 1}[fn]
        kind = natural if rng.random() < 0.7 else rng.choice([0, 1, 2, 3, -1, 4, 99, 2**31 - 1])
        null = rng.random() < 0.05
        s = inst.call(fn, kind, None if null else byref(holder))
        self.record(fn, s, log, f"{fn}(kind={kind}{', NULL' if null else ''})")
        answerable = (fn, kind) in (("fmi2GetRealStatus", 2), ("fmi2GetBooleanStatus", 3))
        if 0 <= kind <= 3 and not answerable:
            # a defined kind this function cannot answer (no asynchronous step): Discard or Error
            self.expect(fn, m, s, False, discard_ok=True)
            return
        if not (0 <= kind <= 3):
            self.expect(fn, m, s, False)  # undefined kind: Error
            return
        if self.expect(fn, m, s, not null, discard_ok=null):
            if fn == "fmi2GetRealStatus" and holder.value != m.time:
                raise Violation(f"fmi2GetRealStatus(fmi2LastSuccessfulTime) = {holder.value!r}, expected {m.time!r}")
            if fn == "fmi2GetBooleanStatus" and holder.value != 0:
                raise Violation(f"fmi2GetBooleanStatus(fmi2Terminated) = {holder.value}, expected false")

    # FMU state
    # The FMU-state moves (hostile/fuzz_state.py), under the names of the FMI 2.0 functions.
    do_GetFMUstate = FmuStateMoves.state_get
    do_SetFMUstate = FmuStateMoves.state_set
    do_FreeFMUstate = FmuStateMoves.state_free
    do_SerializeFMUstate = FmuStateMoves.state_serialize

    def free_of_null_must_succeed_or_fail(self, m):
        return m.state in T.LEGAL["fmi2FreeFMUstate"] and not capability_refusal(self.fmu, "fmi2FreeFMUstate")

NATURAL = {
    T.INST: ["fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2SetReal", "fmi2SetInteger"],
    T.INIT: ["fmi2ExitInitializationMode", "fmi2SetReal", "fmi2GetReal", "fmi2SetInteger"],
    T.COMPLETE: ["fmi2DoStep", "fmi2DoStep", "fmi2JacobiStep", "fmi2SetReal", "fmi2SetReal", "fmi2GetReal",
                 "fmi2GetStatus", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2Terminate"],
    T.TERMINATED: ["fmi2Reset", "fmi2GetReal", "fmi2SetFMUstate", "fmi2GetStatus"],
    T.ERROR: ["fmi2Reset", "fmi2GetReal", "fmi2SetFMUstate", "fmi2GetFMUstate"],
}




FUNCTIONS, WEIGHTS = zip(*[
    ("fmi2SetDebugLogging", 2), ("fmi2SetupExperiment", 6), ("fmi2EnterInitializationMode", 8),
    ("fmi2ExitInitializationMode", 8), ("fmi2Terminate", 3), ("fmi2Reset", 2), ("fmi2GetReal", 8),
    ("fmi2GetInteger", 3), ("fmi2GetBoolean", 1), ("fmi2GetString", 1), ("fmi2SetReal", 9), ("fmi2SetInteger", 3),
    ("fmi2SetBoolean", 1), ("fmi2SetString", 1), ("fmi2DoStep", 16), ("fmi2JacobiStep", 4), ("fmi2CancelStep", 1),
    ("fmi2GetDirectionalDerivative", 1), ("fmi2SetRealInputDerivatives", 1), ("fmi2GetRealOutputDerivatives", 1),
    ("fmi2GetStatus", 4), ("fmi2GetFMUstate", 3), ("fmi2SetFMUstate", 3), ("fmi2FreeFMUstate", 2),
    ("fmi2SerializeFMUstate", 2), ("fmi2FreeInstance", 1), ("null_component", 1),
])


def main(argv):
    root, model, seed, n = argv[1], argv[2], int(argv[3]), int(argv[4])
    if root == "-":
        root = fmi.extract_all()
    fmu = fmi.Fmu(root, model)
    fz = Fuzzer(fmu, seed)
    t0 = time.perf_counter()
    for i in range(n):
        sys.stderr.write(f"SEQ {i}\n") if i % 100 == 0 else None
        fz.sequence(i)
    print(json.dumps({"model": model, "seed": seed, "sequences": fz.sequences, "calls": fz.calls,
                      "statuses": fz.statuses, "by_function": fz.by_function,
                      "refused_instantiations": fz.refused_instantiations,
                      "n_violations": len(fz.violations), "violations": fz.violations[:40],
                      "can_get_set_state": fmu.can_get_set_state,
                      "seconds": round(time.perf_counter() - t0, 2)}, default=repr))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
