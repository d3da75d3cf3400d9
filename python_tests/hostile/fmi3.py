"""The FMI 3.0 binding of fmi.py: all 75 functions of fmi3Functions.h, the non-variadic
fmi3LogMessageCallback, and the calls whose arguments are FMI 3.0's own (the experiment given to
fmi3EnterInitializationMode, nValues, fmi3DoStep's four out-pointers, Event Mode with
eventModeUsed, the independent variable `time` for the time reached)."""
from ctypes import CFUNCTYPE, byref, c_bool, c_char_p, c_double, c_int, c_int32, c_size_t, c_uint32, c_uint64, c_void_p

from . import fmi, table3
from .table3 import VALUE_TYPES
from .fmi import OK, WARNING, doubles, ints, uints

V, I, D, Z, B, U = c_void_p, c_int, c_double, c_size_t, c_bool, c_uint32
SIGNATURES = {
    "fmi3GetVersion": (c_char_p, []),
    "fmi3SetDebugLogging": (I, [V, B, Z, V]),
    "fmi3InstantiateModelExchange": (V, [c_char_p, c_char_p, c_char_p, B, B, V, V]),
    "fmi3InstantiateCoSimulation": (V, [c_char_p, c_char_p, c_char_p, B, B, B, B, V, Z, V, V, V]),
    "fmi3InstantiateScheduledExecution": (V, [c_char_p, c_char_p, c_char_p, B, B, V, V, V, V, V]),
    "fmi3FreeInstance": (None, [V]),
    "fmi3EnterInitializationMode": (I, [V, B, D, D, B, D]),
    "fmi3ExitInitializationMode": (I, [V]),
    "fmi3EnterEventMode": (I, [V]),
    "fmi3Terminate": (I, [V]),
    "fmi3Reset": (I, [V]),
    **{f"fmi3Get{t}": (I, [V, V, Z, V, Z]) for t in VALUE_TYPES},
    **{f"fmi3Set{t}": (I, [V, V, Z, V, Z]) for t in VALUE_TYPES},
    "fmi3GetBinary": (I, [V, V, Z, V, V, Z]),
    "fmi3SetBinary": (I, [V, V, Z, V, V, Z]),
    "fmi3GetClock": (I, [V, V, Z, V]),
    "fmi3SetClock": (I, [V, V, Z, V]),
    "fmi3GetNumberOfVariableDependencies": (I, [V, U, V]),
    "fmi3GetVariableDependencies": (I, [V, U, V, V, V, V, Z]),
    "fmi3GetFMUState": (I, [V, V]),
    "fmi3SetFMUState": (I, [V, V]),
    "fmi3FreeFMUState": (I, [V, V]),
    "fmi3SerializedFMUStateSize": (I, [V, V, V]),
    "fmi3SerializeFMUState": (I, [V, V, V, Z]),
    "fmi3DeserializeFMUState": (I, [V, V, Z, V]),
    "fmi3GetDirectionalDerivative": (I, [V, V, Z, V, Z, V, Z, V, Z]),
    "fmi3GetAdjointDerivative": (I, [V, V, Z, V, Z, V, Z, V, Z]),
    "fmi3EnterConfigurationMode": (I, [V]),
    "fmi3ExitConfigurationMode": (I, [V]),
    "fmi3GetIntervalDecimal": (I, [V, V, Z, V, V]),
    "fmi3GetIntervalFraction": (I, [V, V, Z, V, V, V]),
    "fmi3GetShiftDecimal": (I, [V, V, Z, V]),
    "fmi3GetShiftFraction": (I, [V, V, Z, V, V]),
    "fmi3SetIntervalDecimal": (I, [V, V, Z, V]),
    "fmi3SetIntervalFraction": (I, [V, V, Z, V, V]),
    "fmi3SetShiftDecimal": (I, [V, V, Z, V]),
    "fmi3SetShiftFraction": (I, [V, V, Z, V, V]),
    "fmi3EvaluateDiscreteStates": (I, [V]),
    "fmi3UpdateDiscreteStates": (I, [V, V, V, V, V, V, V]),
    "fmi3EnterContinuousTimeMode": (I, [V]),
    "fmi3CompletedIntegratorStep": (I, [V, B, V, V]),
    "fmi3SetTime": (I, [V, D]),
    "fmi3SetContinuousStates": (I, [V, V, Z]),
    "fmi3GetContinuousStateDerivatives": (I, [V, V, Z]),
    "fmi3GetEventIndicators": (I, [V, V, Z]),
    "fmi3GetContinuousStates": (I, [V, V, Z]),
    "fmi3GetNominalsOfContinuousStates": (I, [V, V, Z]),
    "fmi3GetNumberOfEventIndicators": (I, [V, V]),
    "fmi3GetNumberOfContinuousStates": (I, [V, V]),
    "fmi3EnterStepMode": (I, [V]),
    "fmi3GetOutputDerivatives": (I, [V, V, Z, V, V, Z]),
    "fmi3DoStep": (I, [V, D, D, B, V, V, V, V]),
    "fmi3ActivateModelPartition": (I, [V, U, D]),
}
assert len(SIGNATURES) == 75
INSTANTIATE = ("fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation", "fmi3InstantiateScheduledExecution")

# ------------------------------------------------------------------ logging
LOG_MESSAGE = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
_LOGGER = LOG_MESSAGE(lambda env, status, category, message: fmi.dispatch(env, None, status, category, message))
NULL_LOGGER = LOG_MESSAGE()


class Instance3(fmi.Instance):
    """An fmi3Instance (Co-Simulation). Extra keywords: early_return_allowed, required (the
    requiredIntermediateVariables). After each fmi3DoStep, step_out holds its out-arguments
    (eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""

    REFUSED_INSTANTIATIONS = [
        ("a required intermediate variable", lambda fmu: dict(required=[fmu.float_inputs[0]]), lambda fmu: True),
    ]

    def _instantiate(self, name, token, logging_on, logger, resource, early_return_allowed=False, required=None):
        if resource is None and not self.null_resource:
            resource = (str(self.fmu.dir / "resources") + "/").encode()
        log = _LOGGER if logger == "proxy" else NULL_LOGGER
        req = uints(required) if required else None
        self.step_out = None
        self.terminate_simulation = False
        return self.lib.fmi3InstantiateCoSimulation(name, token, resource, False, bool(logging_on),
                                                    self.event_mode_used, early_return_allowed, req,
                                                    len(required or []), self.env, log, None)

    def enter_statuses(self, start=0.0, stop=None, tol=None):
        return [self.call("fmi3EnterInitializationMode", tol is not None, tol or 0.0, start, stop is not None,
                          0.0 if stop is None else stop)]

    def other_type_call(self, fn, n):
        if fn.endswith("Binary"):
            return self.call(fn, uints([0, 1]) if n else None, n, (c_size_t * 2)() if n else None,
                             (c_void_p * 2)() if n else None, n)
        return self.call(fn, uints([0, 1]) if n else None, n, (c_double * 2)() if n else None, n)

    def enter_mode(self):
        return self.enter()

    def refusal(self, fn, state, legal):
        T = table3
        if legal:
            return None
        if T.model_exchange_only(self.fmu.key, fn):
            if state in T.ME_PHASES[fn]:
                return "Model Exchange only", False, _says_me_on_cs(fn), False
            return "Model Exchange only", False, _says_illegal_in(fn, state), False
        if fn in T.UNSUPPORTED:
            return "not provided", False, _says_not_supported(fn), False
        if fn in T.EVENT_MODE_ONLY and state in T.LEGAL[fn]:
            return "illegal in this state", False, _says_event_mode_used, False
        return "illegal in this state", False, _says_illegal, False

    def call_other(self, fn, t, state, extra):
        fmu = self.fmu
        out0, in0 = fmu.float_outputs[0], fmu.float_inputs[0]
        if fn == "fmi3UpdateDiscreteStates":
            r = self.update_discrete_states()
            extra["expect"] = [("flags", r[1:6], (False,) * 5)]
            return r[0]
        if fn.startswith(("fmi3Get", "fmi3Set")) and fn[7:] in VALUE_TYPES + ["Binary"]:
            # a type the model has no variables of: an empty call is valid
            if fn.endswith("Binary"):
                return self.call(fn, None, 0, None, None, 0)
            return self.call(fn, None, 0, None, 0)
        if fn == "fmi3GetNumberOfVariableDependencies":
            return self.call(fn, out0, byref(c_size_t(99)))
        if fn == "fmi3GetVariableDependencies":
            n = c_size_t(0)
            self.call("fmi3GetNumberOfVariableDependencies", out0, byref(n))
            k = max(n.value, 1)
            arrays = [(c_size_t * k)(), (c_uint32 * k)(), (c_size_t * k)(), (c_int32 * k)()]
            return self.call(fn, out0, *arrays, n.value)
        # -------- functions neither FMU provides: well-formed arguments
        one_u, one_d, one_b = uints([out0]), doubles([0.0]), (c_bool * 1)()
        u64 = (c_uint64 * 1)()
        if fn in ("fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative"):
            return self.call(fn, one_u, 1, uints([in0]), 1, doubles([1.0]), 1, one_d, 1)
        if fn == "fmi3GetOutputDerivatives":
            return self.call(fn, one_u, 1, ints([1]), one_d, 1)
        if fn in ("fmi3GetClock", "fmi3SetClock"):
            return self.call(fn, one_u, 1, one_b)
        if fn == "fmi3GetIntervalDecimal":
            return self.call(fn, one_u, 1, one_d, ints([0]))
        if fn == "fmi3GetIntervalFraction":
            return self.call(fn, one_u, 1, u64, (c_uint64 * 1)(), ints([0]))
        if fn in ("fmi3GetShiftDecimal", "fmi3SetIntervalDecimal", "fmi3SetShiftDecimal"):
            return self.call(fn, one_u, 1, one_d)
        if fn in ("fmi3GetShiftFraction", "fmi3SetIntervalFraction", "fmi3SetShiftFraction"):
            return self.call(fn, one_u, 1, u64, (c_uint64 * 1)(1))
        if fn == "fmi3CompletedIntegratorStep":
            return self.call(fn, True, byref(c_bool()), byref(c_bool()))
        if fn == "fmi3SetTime":
            return self.call(fn, 0.0)
        if fn in ("fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators",
                  "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates"):
            return self.call(fn, one_d, 1)
        if fn in ("fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates"):
            return self.call(fn, byref(c_size_t()))
        if fn == "fmi3ActivateModelPartition":
            return self.call(fn, 0, 0.0)
        return self.call(fn)  # no arguments besides the instance

    def leave_event_mode(self):
        """fmi3UpdateDiscreteStates + fmi3EnterStepMode: the statuses."""
        return [self.update_discrete_states()[0], self.call("fmi3EnterStepMode")]

    def step(self, t, h, no_set_prior=True):
        flags = [c_bool(True), c_bool(True), c_bool(True)]
        last = c_double(-12345.0)
        s = self.call("fmi3DoStep", t, h, no_set_prior, *(byref(f) for f in flags), byref(last))
        self.step_out = (*(f.value for f in flags), last.value)
        if s in (OK, WARNING):
            self.terminate_simulation = flags[1].value
        return s

    def terminated_flag(self):
        """(OK, terminateSimulation of the last successful fmi3DoStep): the FMU asks to stop."""
        return OK, int(self.terminate_simulation)

    def update_discrete_states(self):
        flags = [c_bool(True) for _ in range(5)]
        nxt = c_double(-1.0)
        s = self.call("fmi3UpdateDiscreteStates", *(byref(f) for f in flags), byref(nxt))
        return (s, *(f.value for f in flags), nxt.value)

    def array_call(self, name, vrs, n_vrs, values, n_values):
        return self.call(self.fmu.fn(name), vrs, n_vrs, values, n_values)

    def track_time(self):
        s, t = self.get_float([self.fmu.independent[0].valueReference])
        return s, t[0]


# What the message of a refused call must say (the docstring completes "the message does not say").
def _says_me_on_cs(fn):
    def check(m):
        """that it is a Model Exchange function on a Co-Simulation instance"""
        return fn in m and "a Model Exchange function, but the instance was instantiated for Co-Simulation" in m
    return check


def _says_illegal_in(fn, state):
    def check(m):
        """'illegal call sequence' in the state"""
        return fn in m and f"illegal call sequence: not allowed in state {state}" in m
    return check


def _says_not_supported(fn):
    def check(m):
        """'<function>: not supported'"""
        return "not supported" in m and fn in m
    return check


def _says_event_mode_used(m):
    """eventModeUsed"""
    return "eventModeUsed" in m


def _says_illegal(m):
    """'illegal call sequence'"""
    return "illegal call sequence" in m


class Fmu3(fmi.Fmu):
    """Beyond fmi.Fmu: the fuzzer's version-specific alphabet."""
    VERSION = 3
    OTHER_TYPES = tuple(g + t for t in VALUE_TYPES + ["Binary"] if t not in ("Float64", "Int32")
                        for g in ("fmi3Get", "fmi3Set"))

    def capability_refused(self, fn):
        return False  # what these FMUs do not provide, the state table says (table3.UNSUPPORTED)

    def always_refused(self):
        return sorted(table3.UNSUPPORTED)

    def fuzz_instantiation(self, rng):
        return {"early_return_allowed": rng.random() < 0.3}

    SIGNATURES = SIGNATURES
    TABLE = table3
    STATES = ["Instantiated", "InitializationMode", "EventMode", "StepMode", "StepMode(eventModeUsed)", "Terminated",
              "Error", "AfterReset"]
    NO_INSTANCE = ("fmi3GetVersion",) + INSTANTIATE
    INSTANCE = Instance3
