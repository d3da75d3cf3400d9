"""The FMI 2.0 binding of fmi.py: the C signatures of fmi2Functions.h, the variadic logger
(formatted by fmpy's native logger proxy: the message a printf-style C master would print), and
the calls whose arguments are FMI 2.0's own (fmi2SetupExperiment before
fmi2EnterInitializationMode, no nValues, fmi2GetRealStatus for the time reached)."""
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_void_p

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

from . import fmi, table
from .fmi import OK

# fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED_KIND = 0, 1, 2, 3

V, I, D, Z = c_void_p, c_int, c_double, c_size_t
# The C signatures, grouped by signature: (restype, argtypes), the component first where there is one.
SIGNATURES = {
    **dict.fromkeys(["fmi2GetTypesPlatform", "fmi2GetVersion"], (c_char_p, [])),
    "fmi2SetDebugLogging": (I, [V, I, Z, V]),
    "fmi2Instantiate": (V, [c_char_p, I, c_char_p, c_char_p, V, I, I]),
    "fmi2FreeInstance": (None, [V]),
    "fmi2SetupExperiment": (I, [V, I, D, D, I, D]),
    **dict.fromkeys(["fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
                     "fmi2CancelStep"], (I, [V])),
    **dict.fromkeys([f"fmi2{op}{t}" for op in ("Get", "Set") for t in ("Real", "Integer", "Boolean", "String")],
                    (I, [V, V, Z, V])),
    **dict.fromkeys(["fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate"], (I, [V, V])),
    **dict.fromkeys(["fmi2SerializedFMUstateSize"], (I, [V, V, V])),
    **dict.fromkeys(["fmi2SerializeFMUstate"], (I, [V, V, V, Z])),
    **dict.fromkeys(["fmi2DeSerializeFMUstate"], (I, [V, V, Z, V])),
    "fmi2GetDirectionalDerivative": (I, [V, V, Z, V, Z, V, V]),
    **dict.fromkeys(["fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"], (I, [V, V, Z, V, V])),
    "fmi2DoStep": (I, [V, D, D, I]),
    **dict.fromkeys([f"fmi2Get{t}Status" for t in ("", "Real", "Integer", "Boolean", "String")], (I, [V, I, V])),
}


_LOGGER = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message:
                                 fmi.dispatch(env, name, status, category, message))  # alive for the whole process
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def make_callbacks(env, logger="proxy"):
    """The callbacks struct of an instance. logger: 'proxy' | 'null' (a NULL logger pointer)."""
    cb = fmi2CallbackFunctions()
    cb.allocateMemory = _ALLOC
    cb.freeMemory = _FREE
    cb.componentEnvironment = env
    if logger == "proxy":
        cb.logger = _LOGGER
        addLoggerProxy(byref(cb))  # formats the variadic message, then calls _LOGGER
    elif logger == "null":
        cb.logger = fmi2CallbackLoggerTYPE()  # NULL function pointer
    else:
        raise ValueError(logger)
    return cb


class Instance2(fmi.Instance):
    """An fmi2Component. Extra keywords: fmu_type (1, Co-Simulation), callbacks ('struct' or None)."""

    REFUSED_INSTANTIATIONS = [
        # The plant provides Model Exchange too; the controller is Co-Simulation only.
        ("fmuType = ModelExchange (0)", lambda fmu: dict(fmu_type=0), lambda fmu: fmu.model != "plant"),
        ("fmuType = 2", lambda fmu: dict(fmu_type=2), lambda fmu: True),
        ("fmuType = -1", lambda fmu: dict(fmu_type=-1), lambda fmu: True),
        ("functions = NULL", lambda fmu: dict(callbacks=None), lambda fmu: "silent"),
    ]

    def _instantiate(self, name, token, logging_on, logger, resource, fmu_type=1, callbacks="struct"):
        assert not self.event_mode_used, "FMI 2.0 has no Event Mode in Co-Simulation"
        self.cb = make_callbacks(self.env, logger)
        if resource is None and not self.null_resource:
            resource = (self.fmu.dir / "resources").as_uri().encode()
        cbp = byref(self.cb) if callbacks == "struct" else None
        return self.lib.fmi2Instantiate(name, fmu_type, token, resource, cbp, 0, int(logging_on))

    def setup(self, start=0.0, stop=None, tol=None):
        return self.call("fmi2SetupExperiment", int(tol is not None), tol or 0.0, start,
                         int(stop is not None), 0.0 if stop is None else stop)

    def enter_statuses(self, start=0.0, stop=None, tol=None):
        s = self.setup(start, stop, tol)
        return [s] if s != OK else [s, self.call("fmi2EnterInitializationMode")]

    def other_type_call(self, fn, n):
        """fn (OTHER_TYPES) with n values: NULL pointers for 0, buffers otherwise."""
        arr = (c_char_p * 2)(b"a", b"b") if "String" in fn else fmi.ints([1, 0])
        return self.call(fn, fmi.uints([0, 1]) if n else None, n, arr if n else None)

    def enter_mode(self):
        return self.call("fmi2EnterInitializationMode")

    def leave_event_mode(self):
        raise AssertionError("no Event Mode in FMI 2.0 Co-Simulation")

    def refusal(self, fn, state, legal):
        if not legal:
            return "illegal call sequence", False, None, False
        if capability_refusal(self.fmu, fn):
            return "capability flag false", False, None, False
        if fn in UNANSWERABLE:
            return "nothing to report", True, None, True
        return None

    def call_other(self, fn, t, state, extra):
        fmu = self.fmu
        out0, in0 = fmu.float_outputs[0], fmu.float_inputs[0]
        if fn == "fmi2SetupExperiment":
            return self.setup(0.0)
        if fn == "fmi2CancelStep":
            return self.call(fn)
        if fn in ("fmi2GetBoolean", "fmi2GetString", "fmi2SetBoolean", "fmi2SetString"):
            return self.call(fn, None, 0, None)
        if fn == "fmi2GetDirectionalDerivative":
            return self.call(fn, fmi.uints([out0]), 1, fmi.uints([in0]), 1, fmi.doubles([1.0]), fmi.doubles([0.0]))
        if fn == "fmi2SetRealInputDerivatives":
            return self.call(fn, fmi.uints([in0]), 1, fmi.ints([1]), fmi.doubles([0.0]))
        if fn == "fmi2GetRealOutputDerivatives":
            return self.call(fn, fmi.uints([out0]), 1, fmi.ints([1]), fmi.doubles([0.0]))
        if fn == "fmi2GetStatus":
            return self.status_status(DO_STEP_STATUS)[0]
        if fn == "fmi2GetRealStatus":
            s, v = self.real_status(LAST_SUCCESSFUL_TIME)
            extra["expect"] = [("fmi2LastSuccessfulTime", v, t)]
            return s
        if fn == "fmi2GetIntegerStatus":
            return self.call(fn, DO_STEP_STATUS, byref(c_int(0)))
        if fn == "fmi2GetBooleanStatus":
            s, v = self.bool_status(TERMINATED_KIND)
            extra["expect"] = [("fmi2Terminated", v, 0)]
            return s
        if fn == "fmi2GetStringStatus":
            return self.call(fn, PENDING_STATUS, byref(c_char_p()))
        raise ValueError(fn)

    def step(self, t, h, no_set_prior=True):
        return self.call("fmi2DoStep", t, h, int(no_set_prior))

    def array_call(self, name, vrs, n_vrs, values, n_values):
        return self.call(self.fmu.fn(name), vrs, n_vrs, values)

    def track_time(self):
        return self.real_status(LAST_SUCCESSFUL_TIME)

    def terminated_flag(self):
        """fmi2GetBooleanStatus(fmi2Terminated): the FMU asks to stop."""
        return self.bool_status(TERMINATED_KIND)

    def real_status(self, kind=LAST_SUCCESSFUL_TIME):
        v = c_double(-12345.0)
        return self.call("fmi2GetRealStatus", kind, byref(v)), v.value

    def bool_status(self, kind=TERMINATED_KIND):
        v = c_int(-7)
        return self.call("fmi2GetBooleanStatus", kind, byref(v)), v.value

    def status_status(self, kind=DO_STEP_STATUS):
        v = c_int(-7)
        return self.call("fmi2GetStatus", kind, byref(v)), v.value


def capability_refusal(fmu, fn):
    """Functions this FMU refuses whatever the state, because of a capability flag."""
    cs = fmu.md.coSimulation
    if fn in ("fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate"):
        return not fmu.can_get_set_state
    if fn in ("fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate"):
        return not (fmu.can_get_set_state and fmu.can_serialize)
    if fn == "fmi2GetDirectionalDerivative":
        return not cs.providesDirectionalDerivative
    if fn == "fmi2SetRealInputDerivatives":
        return not cs.canInterpolateInputs
    if fn == "fmi2GetRealOutputDerivatives":
        return not (cs.maxOutputDerivativeOrder or 0)
    if fn == "fmi2CancelStep":
        return True
    return False


# Status functions whose kind cannot be answered (no asynchronous step): fmi2Discard per the standard
# ("if a status is required which cannot be retrieved by the slave it returns fmi2Discard"), or Error.
UNANSWERABLE = {"fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetStringStatus"}


class Fmu2(fmi.Fmu):
    """Beyond fmi.Fmu: the fuzzer's version-specific alphabet."""
    VERSION = 2
    OTHER_TYPES = ("fmi2GetBoolean", "fmi2GetString", "fmi2SetBoolean", "fmi2SetString")

    def capability_refused(self, fn):
        return capability_refusal(self, fn)

    def always_refused(self):
        """The functions this FMU refuses whatever the state and the arguments."""
        return [f for f in ("fmi2CancelStep", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
                            "fmi2GetRealOutputDerivatives") if capability_refusal(self, f)]

    def fuzz_instantiation(self, rng):
        """Instantiation keywords of FMI 2.0 only, drawn at random."""
        return {}

    SIGNATURES = SIGNATURES
    TABLE = table
    STATES = ["Instantiated", "InitializationMode", "StepComplete", "Terminated", "Error", "AfterReset"]
    NO_INSTANCE = ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate")
    INSTANCE = Instance2
