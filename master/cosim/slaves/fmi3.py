"""FMI 3.0 instances as slaves, through fmpy's FMI 3 binding: co-simulation here, Model Exchange in
me.py (the master's integrator over this binding).

The same interface as the FMI 2.0 slave (base.Slave): the master's types map onto FMI 3.0's
(Real: Float64 or Float32; Integer: Int8 ... UInt64; Boolean, String, Enumeration: Int64), each
variable read and written with the function of its own type (`Variable.fmi_type`).  Ports of
Float64 variables go straight to fmi3GetFloat64 / fmi3SetFloat64 on the master's buffers; a port
with a Float32 variable goes through fmpy.  The FMI 3.0 call order: instantiate -> (set start
values) -> enterInitializationMode(start, stop) -> exitInitializationMode -> (doStep)* ->
terminate -> freeInstance.  fmi3DoStep's terminateSimulation ends the run as FMI 2.0's
fmi2Terminated does (`Terminated`).

Events of a co-simulation FMU: one with hasEventMode is instantiated with eventModeUsed and
earlyReturnAllowed; where fmi3DoStep returns eventHandlingNeeded the master runs the event iteration
(fmi3EnterEventMode, fmi3UpdateDiscreteStates until no new discrete states are needed,
fmi3EnterStepMode) with the inputs held, and where it returns early (earlyReturn) it continues the
step from lastSuccessfulTime, so that the master's step ends where it asked.  An FMU without event
mode handles its events itself: one that asks for event handling or returns early all the same
breaks the standard, and its step fails with a message.
"""

from __future__ import annotations

import ctypes

import numpy as np

from ..errors import InputError, SimulationError, Terminated
from .fmi2 import STATUS, LogSink, ModelInfo, Variable, extracted

_GETTERS = {"Float64": "Float64", "Float32": "Float32", "Boolean": "Boolean", "String": "String",
            "Enumeration": "Int64", **{t: t for t in ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                                                     "Int64", "UInt64")}}


class FMI3Slave:
    """One FMI 3.0 instance of an FMU, driven through fmpy: what co-simulation and Model Exchange share."""

    FMPY_CLASS = "FMU3Slave"

    def __init__(self, name: str, info: ModelInfo, log: LogSink | None = None):
        import fmpy.fmi3

        self.name = name
        self.info = info
        self.time = None
        self._start = self._stop = None
        self._fmu = getattr(fmpy.fmi3, self.FMPY_CLASS)(guid=info.guid, unzipDirectory=str(extracted(info)),
                                                         modelIdentifier=info.identifier, instanceName=name)

        def on_log(env, status, category, message):
            if log is not None:
                log(name, STATUS.get(status, str(status)), (category or b"").decode(errors="replace"),
                    (message or b"").decode(errors="replace"))

        self._instantiated = False
        self._call("instantiate", lambda: self._fmu.instantiate(loggingOn=log is not None, logMessage=on_log,
                                                                **self._instantiate_options()))
        self._instantiated = True
        self._arrays: dict[int, list] = {}  # array vr -> the values the master last set (set_value)
        f = self._fmu
        self._component = f.component
        self._get64, self._set64 = f.dll.fmi3GetFloat64, f.dll.fmi3SetFloat64
        for fn in (self._get64, self._set64):
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
            fn.restype = ctypes.c_int

    def _instantiate_options(self) -> dict:
        return {}

    # -- error choke point -------------------------------------------------
    def _fail(self, function: str, detail: str) -> SimulationError:
        at = "" if self.time is None else f" at t={self.time:.9g} s"
        return SimulationError(f"instance '{self.name}': {function} {detail}{at}", self.time)

    def _call(self, function: str, thunk):
        from fmpy.fmi1 import FMICallException

        name = f"fmi3{function[0].upper()}{function[1:]}"
        try:
            return thunk()
        except FMICallException as e:
            raise self._fail(name, f"returned {STATUS.get(e.status, e.status)}") from None
        except Exception as e:  # fmpy raises plain Exception for failed instantiation / loading
            raise self._fail(name, f"failed: {e}") from None

    def _check(self, function: str, status: int):
        if status > 1:
            raise self._fail(function, f"returned {STATUS.get(status, status)}")

    # -- life cycle --------------------------------------------------------
    def setup_experiment(self, start: float, stop: float | None):
        """FMI 3.0 has no fmi3SetupExperiment: the times go with enterInitializationMode."""
        self.time = self._start = start
        self._stop = stop

    def enter_initialization_mode(self):
        self._call("enterInitializationMode",
                   lambda: self._fmu.enterInitializationMode(startTime=self._start, stopTime=self._stop))

    def exit_initialization_mode(self):
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self):
        self._call("terminate", self._fmu.terminate)

    def free(self):
        # fmi3FreeInstance only: the shared library stays loaded (as for FMI 2.0, fmi2.Slave.free)
        if self._instantiated:
            self._instantiated = False
            self._fmu.fmi3FreeInstance(self._component)

    def reset(self):
        self._call("reset", self._fmu.reset)
        self._arrays.clear()  # back to the start values

    # -- values by name (set-up, recording) --------------------------------
    # An array element (Variable.element) is read and written with its whole array: fmpy's calls
    # with nValues = the array's size.  The values the master last set of each array it writes (its
    # inputs and parameters: only the master changes them) are kept, so that setting one element
    # writes the others unchanged.
    def _fmi_type(self, var_or_type) -> str:
        return _GETTERS[var_or_type.fmi_type] if isinstance(var_or_type, Variable) else var_or_type

    def set_value(self, var: Variable, value):
        t = self._fmi_type(var)
        convert = {"Float64": float, "Float32": float, "Boolean": bool, "String": str}.get(t, int)
        if var.element is None:
            self._call(f"set{t}", lambda: getattr(self._fmu, f"set{t}")([var.vr], [convert(value)]))
            return
        vr, k, _ = var.element
        values = self._array_values(vr)
        values[k] = convert(value)
        self._call(f"set{t}", lambda: getattr(self._fmu, f"set{t}")([vr], values))

    def _array_values(self, vr: int) -> list:
        """The values the master last set of the array `vr` (at first: the start values)."""
        values = self._arrays.get(vr)
        if values is None:
            members = sorted((v for v in self.info.variables.values() if v.element and v.element[0] == vr),
                             key=lambda v: v.element[1])
            t = _GETTERS[members[0].fmi_type]
            convert = {"Float64": float, "Float32": float, "Boolean": _boolean, "String": str}.get(t, int)
            values = self._arrays[vr] = [convert(0 if m.start is None else m.start) for m in members]
        return values

    def _get_array(self, t: str, vr: int, size: int) -> list:
        return self._call(f"get{t}", lambda: getattr(self._fmu, f"get{t}")([vr], size))

    def get_values(self, type_: str, vrs: list[int]) -> list:
        """Values of variables of one master type; the FMI 3.0 type is looked up per variable."""
        by_vr = {v.vr: v for v in self.info.variables.values() if v.type == type_}
        out = []
        for vr in vrs:
            v = by_vr.get(vr)
            if v is None:
                raise InputError(f"instance '{self.name}': no {type_} variable with value reference {vr}")
            t = _GETTERS[v.fmi_type]
            if v.element is None:
                value = self._call(f"get{t}", lambda: getattr(self._fmu, f"get{t}")([vr]))[0]
            else:
                value = self._get_array(t, v.element[0], v.element[2])[v.element[1]]
            out.append(value.decode() if isinstance(value, bytes) else value)
        return out

    # -- hot path (do_step: CoSimulation3Slave; Model Exchange: me.ModelExchange3Slave) --------
    def real_port(self, vrs: list[int], buffer: np.ndarray):
        by_vr = {v.vr: v for v in self.info.variables.values() if v.type == "Real"}
        if all(vr in by_vr and by_vr[vr].fmi_type == "Float64" and by_vr[vr].element is None for vr in vrs):
            return Float64Port(self, vrs, buffer)
        return _MixedPort(self, buffer, [by_vr[vr] for vr in vrs])


    # -- FMU state -------------------------------------------------------------
    def get_state(self):
        return self._call("getFMUState", self._fmu.getFMUState)

    def set_state(self, state):
        self._call("setFMUState", lambda: self._fmu.setFMUState(state))

    def free_state(self, state):
        self._call("freeFMUState", lambda: self._fmu.freeFMUState(state))

    def serialize_state(self, state) -> bytes:
        return bytes(self._call("serializeFMUState", lambda: self._fmu.serializeFMUState(state)))

    def deserialize_state(self, data: bytes):
        return self._call("deserializeFMUState", lambda: self._fmu.deserializeFMUState(data))


class CoSimulation3Slave(FMI3Slave):
    """One FMI 3.0 co-simulation instance: the FMU steps itself (fmi3DoStep), with event mode where it has it."""

    def __init__(self, name: str, info: ModelInfo, log: LogSink | None = None):
        self._event_mode = info.capabilities.get("hasEventMode", False)
        super().__init__(name, info, log)
        self._do_step = self._fmu.dll.fmi3DoStep
        self._do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + [ctypes.c_void_p] * 4
        self._do_step.restype = ctypes.c_int
        self._flags = (ctypes.c_bool * 3)()  # fmi3Boolean (C bool): eventHandlingNeeded, terminateSimulation, earlyReturn
        self._last = ctypes.c_double(0.0)
        size = ctypes.sizeof(ctypes.c_bool)
        base = ctypes.addressof(self._flags)
        self._step_out = (base, base + size, base + 2 * size, ctypes.addressof(self._last))

    def _instantiate_options(self) -> dict:
        return {"eventModeUsed": self._event_mode, "earlyReturnAllowed": self._event_mode}

    def do_step(self, t: float, h: float):
        self.time = t
        status = self._do_step(self._component, t, h, True, *self._step_out)
        if status > 1:
            raise self._fail("fmi3DoStep", f"returned {STATUS.get(status, status)}")
        flags = self._flags
        if flags[1]:  # terminateSimulation
            raise Terminated(self.name, t, self._last.value)
        if flags[0] or flags[2]:  # eventHandlingNeeded, earlyReturn
            self._events(t, t + h)

    def _events(self, t: float, t_end: float):
        """The rest of a step in which the FMU asked for event handling or returned early."""
        flags, stalled = self._flags, 0
        for _ in range(MAX_STEP_EVENTS):
            last = self._last.value
            if not self._event_mode:
                what = "asked for event handling (eventHandlingNeeded)" if flags[0] else "returned early (earlyReturn)"
                raise self._fail("fmi3DoStep", f"{what} at {last:.12g} s, though it has no event mode and the master"
                                               f" instantiated it with eventModeUsed = earlyReturnAllowed = false;")
            if flags[0]:
                self.time = last
                self._event_iteration(t, last)
            if not flags[2] or last >= t_end:
                self.time = t
                return
            stalled = stalled + 1 if last <= self.time else 0
            if stalled > ZENO_RETURNS:
                raise self._fail("fmi3DoStep", f"returned early {ZENO_RETURNS} times in a row at {last:.12g} s"
                                               f" without advancing;")
            self.time = last
            status = self._do_step(self._component, last, t_end - last, True, *self._step_out)
            if status > 1:
                raise self._fail("fmi3DoStep", f"returned {STATUS.get(status, status)}")
            if flags[1]:
                raise Terminated(self.name, t, self._last.value)
            if not (flags[0] or flags[2]):
                self.time = t
                return
        raise self._fail("fmi3DoStep", f"more than {MAX_STEP_EVENTS} events or early returns in one step;")

    def _event_iteration(self, t_step: float, te: float):
        """fmi3EnterEventMode, fmi3UpdateDiscreteStates until no new discrete states are needed, fmi3EnterStepMode."""
        self._call("enterEventMode", self._fmu.enterEventMode)
        for _ in range(MAX_EVENT_ITERATIONS):
            need, terminate, *_ = self._call("updateDiscreteStates", self._fmu.updateDiscreteStates)
            if terminate:
                raise Terminated(self.name, t_step, te)
            if not need:
                break
        else:
            raise self._fail("the event iteration:", f"asked for new discrete states {MAX_EVENT_ITERATIONS} times"
                                                      f" in a row (the event iteration does not converge)")
        self._call("enterStepMode", self._fmu.enterStepMode)


MAX_EVENT_ITERATIONS = 1000  # fmi3UpdateDiscreteStates passes at one event (as me.py)
MAX_STEP_EVENTS = 100_000  # events and early returns in one step of the master
ZENO_RETURNS = 10  # early returns in a row that do not advance


class Float64Port:
    """Float64 variables of one FMI 3.0 slave, read into or written from the master's buffer in one call."""

    def __init__(self, slave: FMI3Slave, vrs: list[int], buffer: np.ndarray):
        if buffer.dtype != np.float64 or not buffer.flags.c_contiguous or len(buffer) != len(vrs):
            raise ValueError("a port needs a contiguous float64 buffer of one value per variable")
        self.slave = slave
        self.n = len(vrs)
        self.values = buffer
        self._vrs = (ctypes.c_uint * max(self.n, 1))(*vrs)
        self._args = (slave._component, ctypes.addressof(self._vrs), self.n,
                      buffer.ctypes.data if self.n else 0, self.n)

    def read(self) -> np.ndarray:
        if self.n:
            status = self.slave._get64(*self._args)
            if status > 1:
                self.slave._check("fmi3GetFloat64", status)
        return self.values

    def write(self):
        if self.n:
            status = self.slave._set64(*self._args)
            if status > 1:
                self.slave._check("fmi3SetFloat64", status)


class _MixedPort:
    """Real variables of one FMI 3.0 slave of which some are Float32 or array elements: each scalar
    through its own type, each array read or written whole, once per port read or write."""

    def __init__(self, slave: FMI3Slave, buffer: np.ndarray, variables: list[Variable]):
        self.slave, self.values = slave, buffer
        self._scalars = [(i, v.vr, v.fmi_type) for i, v in enumerate(variables) if v.element is None]
        self._arrays: dict[int, tuple[str, int, list]] = {}  # array vr -> (type, size, [(port index, element)])
        for i, v in enumerate(variables):
            if v.element is not None:
                vr, k, size = v.element
                self._arrays.setdefault(vr, (v.fmi_type, size, []))[2].append((i, k))

    def read(self) -> np.ndarray:
        f, values = self.slave._fmu, self.values
        for i, vr, t in self._scalars:
            values[i] = self.slave._call(f"get{t}", lambda: getattr(f, f"get{t}")([vr]))[0]
        for vr, (t, size, items) in self._arrays.items():
            got = self.slave._get_array(t, vr, size)
            for i, k in items:
                values[i] = got[k]
        return values

    def write(self):
        f, values = self.slave._fmu, self.values
        for i, vr, t in self._scalars:
            self.slave._call(f"set{t}", lambda: getattr(f, f"set{t}")([vr], [float(values[i])]))
        for vr, (t, _, items) in self._arrays.items():
            array = self.slave._array_values(vr)
            for i, k in items:
                array[k] = float(values[i])
            self.slave._call(f"set{t}", lambda: getattr(f, f"set{t}")([vr], array))


def _boolean(value) -> bool:
    return value.lower() in ("true", "1") if isinstance(value, str) else bool(value)
