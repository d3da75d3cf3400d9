"""One FMU instance addressed by variable name, with preallocated ctypes buffers
so that the per-step calls cost what fmpy's own call layer costs and no more."""

from __future__ import annotations

import ctypes
import itertools
import tempfile
import weakref
from functools import lru_cache
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE
from fmpy.logging import addLoggerProxy


_EXTRACTED = tempfile.TemporaryDirectory(prefix="cosim-")  # removed at interpreter exit

# fmpy's native logger proxy keeps one Python logger for the whole process (the one given
# last), so every instance gets that same logger and a key as its componentEnvironment,
# which the FMU passes back with each message: the key says whose `messages` it goes to.
_LOGGING_SLAVES: "weakref.WeakValueDictionary[int, Slave]" = weakref.WeakValueDictionary()
_NEXT_KEY = itertools.count(1)


def _log(env, _instance, status, category, message):
    slave = _LOGGING_SLAVES.get(env or 0)
    if slave is not None:
        slave.messages.append((status, category.decode(), message.decode(errors="replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_log)


@lru_cache(maxsize=None)
def _unpacked(fmu_path: str):
    """Extracts an FMU once per process and reads its description."""
    md = read_model_description(fmu_path)
    directory = extract(fmu_path, unzipdir=tempfile.mkdtemp(dir=_EXTRACTED.name))
    return md, directory


def start_values(fmu_path) -> dict:
    """Declared start values of an FMU's parameters, by name."""
    md, _ = _unpacked(str(fmu_path))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.start is not None}


class Slave:
    """A Co-Simulation instance of `fmu_path`; `messages` collects its log."""

    def __init__(self, fmu_path: str | Path, name: str = "instance", start_values: dict | None = None,
                 start_time: float = 0.0, stop_time: float | None = None, logging: bool = False):
        md, directory = _unpacked(str(fmu_path))
        self.description = md
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []
        key = next(_NEXT_KEY)
        _LOGGING_SLAVES[key] = self
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOGGER
        callbacks.componentEnvironment = key
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
        callbacks.stepFinished = fmi2StepFinishedTYPE(0)
        # ctypes cannot read the variadic arguments: fmpy's native proxy formats
        # "%s" + text before calling `log`.
        addLoggerProxy(ctypes.byref(callbacks))
        self._callbacks = callbacks
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging)
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        for key, value in (start_values or {}).items():
            self.set(key, value)
        self.fmu.exitInitializationMode()
        self.time = start_time

    def vr(self, name: str) -> int:
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{self.description.modelName} has no variable {name!r}") from None

    def set(self, name: str, value) -> None:
        v = self.variables[name] if name in self.variables else None
        if v is None:
            raise KeyError(f"{self.description.modelName} has no variable {name!r}")
        if v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def get(self, name: str) -> float:
        v = self.variables[name]
        if v.type == "Integer":
            return self.fmu.getInteger([v.valueReference])[0]
        return self.fmu.getReal([v.valueReference])[0]

    def reals(self, names: list[str]) -> "RealBuffer":
        """A reusable buffer for getting or setting these Real variables in one call."""
        return RealBuffer(self, names)

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time = self.time + h

    def free(self) -> None:
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()


class RealBuffer:
    """Value references and a ctypes array for repeated fmi2GetReal/fmi2SetReal."""

    def __init__(self, slave: Slave, names: list[str]):
        self.slave = slave
        self.names = list(names)
        n = len(self.names)
        self.vr = (ctypes.c_uint * n)(*[slave.vr(x) for x in self.names])
        self.values = (ctypes.c_double * n)()
        self.n = n

    def read(self):
        self.slave.fmu.fmi2GetReal(self.slave.fmu.component, self.vr, self.n, self.values)
        return self.values

    def write(self, values) -> None:
        self.values[:] = values
        self.slave.fmu.fmi2SetReal(self.slave.fmu.component, self.vr, self.n, self.values)
