"""Randomised FMI call-sequence fuzzer, FMI 2.0 and FMI 3.0 alike. `python fuzz.py ROOT MODEL SEED
N_SEQUENCES` (MODEL a model key: plant, ctrl for FMI 2.0, plant3, ctrl3 for FMI 3.0; ROOT '-'
extracts dist/) runs N random sequences (3..30 calls each) drawn from the version's functions with
plausible and implausible arguments against one FMU and prints a JSON summary. The alphabet
(ACTIONS) includes sets of tunable parameters (valid, refused by the model, non-finite; in every
state), computation_delay among the integer parameters, and a Jacobi master's communication point
(read every output, then set new inputs, then doStep), mixed freely with ordinary
Gauss-Seidel-like calls; FMI 3.0 instances draw eventModeUsed.

A model of the state machine (the version's table, fmu.table) predicts each call:
- illegal in the current state, or a function the FMU does not provide  -> must be Error;
- legal, but a capability is false                                       -> must be Error;
- legal, invalid arguments (wrong nValues, unknown or wrong-type value references, NULL
  pointers, non-finite values, a variable not settable in the state, a tunable value the model
  refuses after initialisation, a wrong communication point, ...)       -> must be Error (FMI 2.0:
  Discard allowed for status queries);
- legal, valid arguments -> OK (Warning allowed for doStep), except where the model is "tainted"
  by absurd but finite values (1e308 inputs, parameters far from their start), where the FMU may
  fail cleanly (Error; a failed doStep moves to the Error state).
Always: the status is one of OK/Warning/Discard/Error (never Fatal), a get of an output never
returns NaN with OK, and (FMI 3.0) fmi3DoStep's out-arguments are false and lastSuccessfulTime the
time reached. A violation stops its sequence (the model can no longer predict) and is reported
with the seed, the sequence number and the calls that led to it.
"""
import json
import math
import pathlib
import random
import sys
import time
from ctypes import byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_void_p

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from hostile import fmi, versions  # noqa: E402
from hostile.fmi import OK, WARNING, DISCARD, ERROR, sname  # noqa: E402
from hostile.fuzz_state import FmuStateMoves, Violation  # noqa: E402

NAN, INF = float("nan"), float("inf")

PLAUSIBLE_INT = {"encoder_counts": [0, 1000, 4096], "mode": [0, 1, 2, 3, 4, 5], "reference": [0, 1],
                 "rfnn_seed": [0, 1, 7, 12345], "rfnn_learning_signal": [0, 1], "computation_delay": [0, 1]}
IMPLAUSIBLE_INT = [-1, 6, 2**31 - 1, -2**31]  # refused at exitInitializationMode by some parameters
PLAUSIBLE_INPUT = {"plant": 3.0, "ctrl": 0.5}
CALCULATED = ("output", "local")

# The alphabet: (action, weight, the FMI versions that have it).
BOTH = (2, 3)
ACTIONS = [
    ("debug_logging", 2, BOTH), ("setup_experiment", 6, (2,)), ("enter_init", 7, BOTH), ("exit_init", 7, BOTH),
    ("enter_event", 3, (3,)), ("enter_step", 3, (3,)), ("update_discrete", 3, (3,)), ("terminate", 3, BOTH),
    ("reset", 2, BOTH), ("step", 15, BOTH), ("step_null_out", 1, (3,)), ("jacobi_step", 4, BOTH),
    ("get_float", 8, BOTH), ("set_float", 9, BOTH), ("int", 5, BOTH), ("other_types", 2, BOTH),
    ("dependencies", 1, (3,)), ("always_refused", 3, BOTH), ("status", 4, (2,)), ("get_state", 3, BOTH),
    ("set_state", 3, BOTH), ("free_state", 2, BOTH), ("serialize", 3, BOTH), ("free", 1, BOTH),
    ("null_instance", 1, BOTH),
]
# The calls that keep a sequence moving through the states, by state (those of the version's
# alphabet are drawn).
NATURAL = {
    "Instantiated": ["setup_experiment", "enter_init", "enter_init", "set_float", "int"],
    "InitializationMode": ["exit_init", "exit_init", "set_float", "get_float", "int"],
    "EventMode": ["update_discrete", "enter_step", "enter_step", "set_float", "get_float", "get_state"],
    "stepping": ["step", "step", "step", "jacobi_step", "set_float", "set_float", "get_float", "status",
                 "enter_event", "get_state", "set_state", "terminate"],
    "Terminated": ["reset", "get_float", "set_state", "status"],
    "Error": ["reset", "get_float", "set_state", "get_state"],
}


class Model:
    def __init__(self, table, event_mode_used=False):
        self.event_mode_used = event_mode_used
        self.state = table.INST
        self.time = 0.0
        self.start = 0.0
        self.stop = None
        self.taint_params = False  # parameters far from plausible: exitInitializationMode may fail
        self.taint_inputs = False  # absurd finite inputs: doStep / get may fail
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
    """Whether computation_delay is 1 after a successful set of the integer `vrs` to `vals`."""
    var = fmu.vars.get("computation_delay")
    for vr, x in zip(vrs, vals):
        if var is not None and vr == var.valueReference:
            before = x == 1
    return before


def first_command_refused(inst, m, fn):
    """A refused exitInitializationMode of a model whose only taint is absurd inputs with
    computation_delay = 1 must be that refusal (a non-finite first command), saying so."""
    if m.taint_params or inst.logger != "proxy" or not getattr(inst, "errors_logged", True):
        return
    if not any("with computation_delay = 1 the first command" in e for e in inst.errors()[-1:]):
        raise Violation(f"{fn} refused (computation_delay = 1, absurd inputs) without naming the first command: "
                        f"{inst.errors()[-1:]}")


class Fuzzer(FmuStateMoves):
    def __init__(self, fmu, seed):
        self.fmu = fmu
        self.T = fmu.table
        self.seed = seed
        self.sequences = self.calls = 0
        self.statuses, self.by_function = {}, {}
        self.violations = []
        self.refused_instantiations = 0
        mine = [(a, w) for a, w, vs in ACTIONS if fmu.version in vs]
        self.actions, self.weights = zip(*mine)
        names = {a for a, _ in mine}
        self.natural = {(self.T.STEPPING if s == "stepping" else s): [a for a in acts if a in names]
                        for s, acts in NATURAL.items()}
        self.capability_refused = fmu.capability_refused

    def fact(self, name):
        return versions.fact(self.fmu.version, name)

    # -------------------------------------------------------------- one sequence
    def sequence(self, index):
        rng = random.Random(self.seed * 1_000_003 + index)
        fmu = self.fmu
        log = []
        self.sequences += 1
        instantiate = fmu.fn("instantiate")
        if rng.random() < 0.04:
            extra = [kw(fmu) for _, kw, refused in fmu.INSTANCE.REFUSED_INSTANTIATIONS if refused(fmu) is True]
            bad = rng.choice([dict(token=b"{bad}"), dict(token=b""), dict(name=None)] + extra)
            inst = fmi.new(fmu, **bad)
            self.calls += 1
            log.append(f"{instantiate}({bad}) -> {'NULL' if not inst.c else 'instance'}")
            if inst.c:
                self.violation(index, log, f"{instantiate} with invalid arguments returned an instance")
                inst.free()
            self.refused_instantiations += 1
            return
        emu = self.fact("event_mode") and rng.random() < 0.4
        name = rng.choice([b"fuzz", b"x%s%n%d", b"", "\u00e9t\u00e9".encode()])
        inst = fmi.new(fmu, name=name, logging_on=rng.random() < 0.5, event_mode_used=emu,
                       logger="null" if rng.random() < 0.1 else "proxy", **fmu.fuzz_instantiation(rng))
        self.calls += 1
        log.append(f"{instantiate}(name={name!r}, eventModeUsed={emu})")
        if not inst.c:
            self.violation(index, log, f"{instantiate} with valid arguments returned NULL")
            return
        m = Model(self.T, emu)
        handles = []  # [c_void_p, snapshot]
        try:
            for _ in range(rng.randint(3, 30)):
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
        entry = {"seed": self.seed, "sequence": index, "message": message, "calls": log[-40:]}
        self.violations.append(entry if len(self.violations) < 40 else {"message": message})

    def record(self, fn, status, log, text):
        self.calls += 1
        self.statuses[sname(status)] = self.statuses.get(sname(status), 0) + 1
        self.by_function[fn] = self.by_function.get(fn, 0) + 1
        log.append(f"{text} -> {sname(status)}")
        if status not in fmi.VALID_STATUSES:
            raise Violation(f"{text}: status {status} is not OK/Warning/Discard/Error")

    def expect(self, fn, m, status, valid, uncertain=False, discard_ok=False, warning_ok=False):
        """Checks `status` against the prediction; returns True if the call counts as successful."""
        if not self.T.legal(fn, m.state, m.event_mode_used):
            if status != ERROR:
                raise Violation(f"{fn} in state {m.state} (illegal or not provided, eventModeUsed="
                                f"{m.event_mode_used}) returned {sname(status)}, expected Error")
            return False
        if self.capability_refused(fn):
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
        natural = self.natural.get(m.state)
        action = rng.choice(natural) if natural and rng.random() < 0.45 else rng.choices(self.actions, self.weights)[0]
        if action == "free":
            self.calls += 1
            log.append(self.fmu.fn("free"))
            for h, _ in handles:
                if h.value:
                    inst.free_fmu_state(h)
            handles.clear()
            inst.free()
            return False
        getattr(self, "do_" + action)(rng, inst, m, handles, log)
        return True

    def do_null_instance(self, rng, inst, m, handles, log):
        fmu = self.fmu
        target = rng.choice([f for f in fmu.instance_functions if f != fmu.fn("free")])
        f = getattr(fmu.lib, target)
        args = [0.0 if t is c_double else (None if t is c_void_p else (False if t is c_bool else 0))
                for t in f.argtypes[1:]]
        s = f(None, *args)
        self.record(target, s, log, f"{target}(NULL instance)")
        if s != ERROR:
            raise Violation(f"{target}(NULL instance) returned {sname(s)}, expected Error")

    def do_always_refused(self, rng, inst, m, handles, log):
        """A function the FMU does not provide, or one behind a capability flag that is false."""
        refused = self.fmu.always_refused()
        if not refused:
            return
        fn = rng.choice(refused)
        s = inst.call_other(fn, m.time, m.state, {})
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
        fn = self.fmu.fn("debug_logging")
        s = inst.call(fn, on, n, arr)
        self.record(fn, s, log, f"{fn}(on={on}, n={n}, valid={valid})")
        if self.expect(fn, m, s, valid):
            # switched off with no categories, errors are not logged either (until switched on)
            if n == 0:
                inst.errors_logged = on
            elif on and b"logStatusError" in list(arr):
                inst.errors_logged = True

    def _experiment(self, rng):
        start = rng.choice([0.0, 0.0, 0.5, -1.0, 1e6, NAN, INF])
        stop = rng.choice([None, None, start + 1.0, start + 100.0, start - 1.0, NAN])
        valid = math.isfinite(start) and (stop is None or (math.isfinite(stop) and stop >= start))
        return start, stop, valid

    def do_setup_experiment(self, rng, inst, m, handles, log):
        start, stop, valid = self._experiment(rng)
        s = inst.setup(start, stop)
        self.record("fmi2SetupExperiment", s, log, f"fmi2SetupExperiment(start={start}, stop={stop})")
        if self.expect("fmi2SetupExperiment", m, s, valid):
            m.start, m.time, m.stop = start, start, stop

    def do_enter_init(self, rng, inst, m, handles, log):
        fn = self.fmu.fn("enter")
        if self.fact("experiment_at_enter"):
            start, stop, valid = self._experiment(rng)
            s = inst.enter(start, stop)
            self.record(fn, s, log, f"{fn}(start={start}, stop={stop})")
            if self.expect(fn, m, s, valid):
                m.state, m.start, m.time, m.stop = self.T.INIT, start, start, stop
            return
        s = inst.enter_mode()
        self.record(fn, s, log, fn)
        if self.expect(fn, m, s, True):
            m.state = self.T.INIT

    def _simple(self, name, rng, inst, m, log, uncertain=False):
        fn = self.fmu.fn(name) if name in versions.CALLS else name
        s = inst.call(fn)
        self.record(fn, s, log, fn)
        return fn, s, self.expect(fn, m, s, True, uncertain=uncertain)

    def do_exit_init(self, rng, inst, m, handles, log):
        # Refused also with computation_delay = 1 and absurd inputs: a non-finite first command.
        fn, s, ok = self._simple("exit", rng, inst, m, log, uncertain=m.taint_params or (m.delay1 and m.taint_inputs))
        if ok:
            m.state, m.time = self.T.next_state(fn, m.state, m.event_mode_used), m.start
        elif s == ERROR and self.T.legal(fn, m.state, m.event_mode_used):
            first_command_refused(inst, m, fn)

    def do_enter_event(self, rng, inst, m, handles, log):
        if self._simple("fmi3EnterEventMode", rng, inst, m, log)[2]:
            m.state = self.T.EVENT

    def do_enter_step(self, rng, inst, m, handles, log):
        if self._simple("fmi3EnterStepMode", rng, inst, m, log)[2]:
            m.state = self.T.STEP

    def do_terminate(self, rng, inst, m, handles, log):
        if self._simple("terminate", rng, inst, m, log)[2]:
            m.state = self.T.TERMINATED

    def do_reset(self, rng, inst, m, handles, log):
        if self._simple("reset", rng, inst, m, log)[2]:
            m.__init__(self.T, m.event_mode_used)

    def do_update_discrete(self, rng, inst, m, handles, log):
        null = rng.random() < 0.1
        args = [byref(c_bool(True)) for _ in range(5)] + [byref(c_double(-1.0))]
        if null:
            args[rng.randrange(6)] = None
        s = inst.call("fmi3UpdateDiscreteStates", *args)
        self.record("fmi3UpdateDiscreteStates", s, log, f"fmi3UpdateDiscreteStates({'a NULL' if null else 'valid'})")
        self.expect("fmi3UpdateDiscreteStates", m, s, not null)

    def _after_step(self, s, ok, valid, m, t, h, inst):
        if ok:
            if inst.step_out is not None and inst.step_out != (False, False, False, t + h):
                raise Violation(f"{inst.fmu.fn('step')} OK with out-arguments {inst.step_out}, expected false x 3 "
                                f"and {t + h!r}")
            m.time = t + h
        elif s == ERROR and valid and m.state == self.T.STEPPING:
            m.state = self.T.ERROR  # a step that failed (tainted model): the Error state

    def _within_stop(self, m, t, h):
        return m.stop is None or t + h <= m.stop + 1e-9 * max(abs(m.stop), 1.0)

    def do_step(self, rng, inst, m, handles, log):
        fn = self.fmu.fn("step")
        step = self.fmu.step  # the declared communication step, most often
        t, h, valid = m.time, rng.choice([step, step, step, 0.001, 0.002, 0.0001, 0.01, 0.1]), True
        if rng.random() < 0.02:
            h = rng.choice([1.0, 5.0])
        r = rng.random()
        if r < 0.08:
            h, valid = rng.choice([0.0, -step, NAN, INF, -0.0]), False
        elif r < 0.16:
            t, valid = rng.choice([m.time + 1.0, m.time - step, NAN, m.time + 0.5]), False
        valid = valid and self._within_stop(m, t, h)
        s = inst.step(t, h, rng.random() < 0.5)
        self.record(fn, s, log, f"{fn}(t={t!r}, h={h!r}) [model t={m.time!r}]")
        ok = self.expect(fn, m, s, valid, uncertain=m.tainted, warning_ok=True)
        self._after_step(s, ok, valid, m, t, h, inst)

    def do_step_null_out(self, rng, inst, m, handles, log):
        """fmi3DoStep with one of its four out-pointers NULL: refused."""
        flags, last = [c_bool(True), c_bool(True), c_bool(True)], c_double(-12345.0)
        ptrs = [byref(f) for f in flags] + [byref(last)]
        k = rng.randrange(4)
        ptrs[k] = None
        s = inst.call("fmi3DoStep", m.time, self.fmu.step, True, *ptrs)
        self.record("fmi3DoStep", s, log, f"fmi3DoStep(t={m.time!r}, out-pointer {k} NULL)")
        self.expect("fmi3DoStep", m, s, False)

    def do_jacobi_step(self, rng, inst, m, handles, log):
        """A Jacobi master's communication point: read every output, then set new plausible inputs,
        then doStep(t, h). Statuses as for doStep (the controller with computation_delay = 0
        returns Warning and logs the call-order diagnostic once)."""
        fmu = self.fmu
        get, set_, step = fmu.fn("get_float"), fmu.fn("set_float"), fmu.fn("step")
        s, out = inst.get_float(fmu.float_outputs)
        self.record(get, s, log, f"{get}(all outputs) [Jacobi]")
        if self.expect(get, m, s, True, uncertain=m.tainted or m.state == self.T.ERROR):
            if any(math.isnan(x) for x in out):
                raise Violation(f"{get}(all outputs) returned OK with NaN: {out}")
        vals = [rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.model] for _ in fmu.float_inputs]
        s = inst.set_float(fmu.float_inputs, vals)
        self.record(set_, s, log, f"{set_}(inputs, {vals}) [Jacobi]")
        self.expect(set_, m, s, True)
        h = rng.choice([fmu.step, fmu.step, 0.001])
        if not self._within_stop(m, m.time, h):
            return
        t = m.time
        s = inst.step(t, h)
        self.record(step, s, log, f"{step}(t={t!r}, h={h!r}) [Jacobi]")
        ok = self.expect(step, m, s, True, uncertain=m.tainted, warning_ok=True)
        self._after_step(s, ok, True, m, t, h, inst)

    def _n_values(self, rng, n):
        """(nValues, valid): usually n, with FMI 3.0 sometimes another count."""
        if self.fact("n_values") and rng.random() < 0.08:
            return rng.choice([x for x in (0, n - 1, n + 1, 2 * n + 1) if x >= 0 and x != n] or [n + 1]), False
        return n, True

    def do_get_float(self, rng, inst, m, handles, log):
        fmu = self.fmu
        fn = fmu.fn("get_float")
        vrs = [rng.choice(fmu.floats) for _ in range(rng.choice([0, 1, 1, 2, 3]))]
        valid = True
        r = rng.random()
        if r < 0.08:
            vrs.append(rng.choice([fmu.first_unknown_vr, 2**32 - 1, 2**31]))
            valid = False
        elif r < 0.14:
            vrs.append(fmu.int_params[0].valueReference)
            valid = False
        nv, ok_n = self._n_values(rng, len(vrs))
        if r > 0.95:
            n = max(len(vrs), 1)
            s = inst.array_call("get_float", None, n, fmi.doubles([0.0] * n), n)
            self.record(fn, s, log, f"{fn}(vr=NULL, n={n})")
            self.expect(fn, m, s, False)
            return
        out = fmi.doubles([0.0] * max(len(vrs), nv))
        s = inst.array_call("get_float", fmi.uints(vrs), len(vrs), out, nv)
        self.record(fn, s, log, f"{fn}({vrs}, nValues={nv})")
        # Outputs and calculated locals (the plant's state derivatives) need a model the
        # parameters and inputs allow; neither may be NaN with OK.
        outputs = any(v in fmu.by_vr and fmu.by_vr[v].causality in CALCULATED for v in vrs)
        uncertain = outputs and (m.tainted or m.state == self.T.ERROR)
        if self.expect(fn, m, s, valid and ok_n, uncertain=uncertain):
            for v, x in zip(vrs, list(out)):
                if fmu.by_vr[v].causality in CALCULATED and math.isnan(x):
                    raise Violation(f"{fn}({vrs}) returned OK with NaN for {fmu.by_vr[v].causality} "
                                    f"{fmu.by_vr[v].name}")

    def _tunable_value(self, rng, m, initialized, refused_tuning):
        """A value of a random tunable parameter: (vr, value, valid, taints the parameters, uncertain)."""
        fmu = self.fmu
        p = rng.choice(fmu.tunable_float_params)
        x = fmu.tuned(p, rng.uniform(0.5, 2.0))
        refused_tuning[p.valueReference] = False
        valid, taint = True, False
        rr = rng.random()
        if rr < 0.07:
            x, valid = rng.choice([NAN, INF, -INF]), False
        elif rr < 0.17:
            # every tunable parameter is > 0 or >= 0: refused at once after initialisation,
            # by exitInitializationMode before it
            x = rng.choice([-1.0, -1e-3, -1e308])
            if initialized:
                refused_tuning[p.valueReference] = True
            else:
                taint = True
        elif rr < 0.22 and p.name != "T_c":
            x = fmu.start(p) * 1e6 + 1.0  # absurd but accepted (T_c <= T_s kept): the steps may fail
            taint = True
        # other parameters already far from plausible: the set may fail after initialisation
        return p.valueReference, x, valid, taint, initialized and m.taint_params

    def _fixed_value(self, rng, initialized):
        """A value of a random fixed parameter: (vr, value, valid, taints the parameters)."""
        fmu = self.fmu
        p = rng.choice(fmu.fixed_float_params)
        start = fmu.start(p)
        x, valid, taint = start * rng.uniform(0.9, 1.1), not initialized, False
        rr = rng.random()
        if rr < 0.07:
            x, valid = rng.choice([NAN, INF]), False
        elif rr < 0.2:
            x, taint = rng.choice([0.0, -1.0, 1e308, 1e-3, 1e3]), True
        elif p.name in ("integrator_tolerance",):
            x = start
        elif start == 0.0:  # q0, qdot0, z0 of the plant; k1 (>= 0) of the controller
            x = rng.uniform(-0.01, 0.01) if fmu.model == "plant" else rng.uniform(0.0, 0.1)
        return p.valueReference, x, valid, taint

    def do_set_float(self, rng, inst, m, handles, log):
        fmu = self.fmu
        fn = fmu.fn("set_float")
        initialized = m.state in self.T.AFTER_INIT
        vrs, vals = [], []
        valid, taint_p, taint_i, uncertain = True, False, False, False
        refused_tuning = {}  # vr -> the model refuses its (last) value: duplicates apply in order
        for _ in range(rng.choice([0, 1, 1, 2, 3])):
            r = rng.random()
            if fmu.tunable_float_params and r < 0.2:
                vr, x, ok, taint, unsure = self._tunable_value(rng, m, initialized, refused_tuning)
                valid, taint_p, uncertain = valid and ok, taint_p or taint, uncertain or unsure
            elif r < 0.55:
                vr = rng.choice(fmu.float_inputs)
                x = rng.uniform(-1, 1) * PLAUSIBLE_INPUT[fmu.model]
                rr = rng.random()
                if rr < 0.08:
                    x, valid = rng.choice([NAN, INF, -INF]), False
                elif rr < 0.16:
                    x, taint_i = rng.choice([1e308, -1e308, 1e200, 1e12]), True
            elif r < 0.85:
                vr, x, ok, taint = self._fixed_value(rng, initialized)
                valid, taint_p = valid and ok, taint_p or taint
            elif r < 0.93:
                vr, x, valid = rng.choice(fmu.float_outputs + [v.valueReference for v in fmu.independent]), 0.5, False
            else:
                vr, x, valid = rng.choice([fmu.first_unknown_vr, 2**32 - 1, fmu.int_params[0].valueReference]), 1.0, False
            vrs.append(vr)
            vals.append(x)
        if any(refused_tuning.values()):
            valid = False
        if vrs and rng.random() < 0.03:
            s = inst.array_call("set_float", fmi.uints(vrs), len(vrs), None, len(vrs))
            self.record(fn, s, log, f"{fn}({vrs}, value=NULL)")
            self.expect(fn, m, s, False)
            return
        nv, ok_n = self._n_values(rng, len(vrs))
        s = inst.array_call("set_float", fmi.uints(vrs), len(vrs), fmi.doubles(vals + [0.0] * max(0, nv - len(vals))), nv)
        self.record(fn, s, log, f"{fn}({vrs}, {vals}, nValues={nv})")
        if self.expect(fn, m, s, valid and ok_n, uncertain=uncertain):
            m.taint_params |= taint_p
            m.taint_inputs |= taint_i

    def do_int(self, rng, inst, m, handles, log):
        fmu = self.fmu
        if rng.random() < 0.4:
            fn = fmu.fn("get_int")
            vrs = [rng.choice(fmu.int_params).valueReference for _ in range(rng.choice([0, 1, 2]))]
            valid = True
            if rng.random() < 0.15:
                vrs.append(rng.choice([fmu.float_outputs[0], fmu.first_unknown_vr, 2**32 - 1]))
                valid = False
            nv, ok_n = self._n_values(rng, len(vrs))
            s = inst.array_call("get_int", fmi.uints(vrs), len(vrs), fmi.ints([0] * max(len(vrs), nv)), nv)
            self.record(fn, s, log, f"{fn}({vrs}, nValues={nv})")
            self.expect(fn, m, s, valid and ok_n)
            return
        fn = fmu.fn("set_int")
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
                if m.state in self.T.AFTER_INIT:
                    valid = False  # every integer parameter is fixed
            else:
                vrs.append(rng.choice([fmu.float_inputs[0], fmu.first_unknown_vr, 2**32 - 1]))
                vals.append(1)
                valid = False
        nv, ok_n = self._n_values(rng, len(vrs))
        s = inst.array_call("set_int", fmi.uints(vrs), len(vrs), fmi.ints(vals + [0] * max(0, nv - len(vals))), nv)
        self.record(fn, s, log, f"{fn}({vrs}, {vals}, nValues={nv})")
        if self.expect(fn, m, s, valid and ok_n):
            m.taint_params |= taint
            m.delay1 = computation_delay_1(fmu, vrs, vals, m.delay1)

    def do_other_types(self, rng, inst, m, handles, log):
        """A type the models have no variables of: valid with no value references, refused with."""
        fn = rng.choice(self.fmu.OTHER_TYPES)
        n = 0 if rng.random() < 0.6 else rng.choice([1, 2])
        s = inst.other_type_call(fn, n)
        self.record(fn, s, log, f"{fn}(nvr={n})")
        self.expect(fn, m, s, n == 0)

    def do_dependencies(self, rng, inst, m, handles, log):
        fmu = self.fmu
        vr = rng.choice(fmu.float_outputs + [fmu.max_vr + 1])
        n = c_size_t(99)
        s = inst.call("fmi3GetNumberOfVariableDependencies", vr, byref(n))
        self.record("fmi3GetNumberOfVariableDependencies", s, log, f"fmi3GetNumberOfVariableDependencies({vr})")
        self.expect("fmi3GetNumberOfVariableDependencies", m, s, vr in fmu.float_outputs)

    def do_status(self, rng, inst, m, handles, log):
        """The FMI 2.0 status functions (FMI 3.0 has none)."""
        from hostile.fmi2 import LAST_SUCCESSFUL_TIME, TERMINATED_KIND
        fn = rng.choice(["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
                         "fmi2GetStringStatus"])
        holder = {"fmi2GetRealStatus": c_double(-1.0), "fmi2GetStringStatus": c_char_p()}.get(fn, c_int(-7))
        natural = {"fmi2GetStatus": 0, "fmi2GetRealStatus": LAST_SUCCESSFUL_TIME, "fmi2GetIntegerStatus": 0,
                   "fmi2GetBooleanStatus": TERMINATED_KIND, "fmi2GetStringStatus": 1}[fn]
        kind = natural if rng.random() < 0.7 else rng.choice([0, 1, 2, 3, -1, 4, 99, 2**31 - 1])
        null = rng.random() < 0.05
        s = inst.call(fn, kind, None if null else byref(holder))
        self.record(fn, s, log, f"{fn}(kind={kind}{', NULL' if null else ''})")
        answerable = (fn, kind) in (("fmi2GetRealStatus", LAST_SUCCESSFUL_TIME), ("fmi2GetBooleanStatus", TERMINATED_KIND))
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

    # FMU state: the moves of hostile/fuzz_state.py
    do_get_state = FmuStateMoves.state_get
    do_set_state = FmuStateMoves.state_set
    do_free_state = FmuStateMoves.state_free
    do_serialize = FmuStateMoves.state_serialize


def main(argv):
    root, model, seed, n = argv[1], argv[2], int(argv[3]), int(argv[4])
    if root == "-":
        root = fmi.extract_all()
    fmu = fmi.load(root, model)
    fz = Fuzzer(fmu, seed)
    t0 = time.perf_counter()
    for i in range(n):
        if i % 100 == 0:
            sys.stderr.write(f"SEQ {i}\n")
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
