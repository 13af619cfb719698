"""The one module of the master that talks FMI (through fmpy).

A `Slave` is one FMI 2.0 co-simulation instance.  Every FMI call goes through
`_call`, which turns a bad status into a `SimulationError` naming the instance,
the function, the status and the simulation time.  The rest of the master speaks
of slaves, variables and connections, never of fmi2* functions.

Call order (FMI 2.0 CS): instantiate -> setupExperiment -> set start values ->
enterInitializationMode -> set initial values / exchange -> exitInitializationMode
-> (set inputs -> doStep -> get outputs)* -> terminate -> freeInstance.

The hot path (`get_reals`, `set_reals`, `do_step`) calls the C functions with
ctypes arrays prepared once, because fmpy's convenience wrappers rebuild the
arrays on every call.
"""

from __future__ import annotations

import ctypes
import hashlib
import itertools
import math
import os
import shutil
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import InputError, SimulationError, Terminated

STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


@dataclass
class Variable:
    name: str
    vr: int
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    variability: str
    initial: str | None
    start: object
    unit: str | None
    description: str | None
    dependencies: list[str] | None = None  # outputs: inputs it depends on directly; None = all
    items: dict[str, int] | None = None  # Enumeration: item name -> value
    structural: str | None = None  # FMI 3.0 structural parameter: the arrays it sizes
    nominal: float = 1.0  # Real: the magnitude step control scales by (FMI default 1)
    fmi_type: str | None = None  # FMI 3.0: the variable's own type (Float32, Int8 ...); `type` is the master's
    element: tuple[int, int, int] | None = None  # an element of an FMI 3.0 array: (the array's value reference,
    #   its index in the array's row-major order, the array's size); `vr` is then a key of the master's own


@dataclass
class ModelInfo:
    """What the master needs from a modelDescription.xml."""

    path: Path
    sha256: str
    fmi_version: str
    model_name: str
    identifier: str
    guid: str
    generation_tool: str | None
    variables: dict[str, Variable]
    units: dict[str, tuple]  # unit name -> (base-unit exponents (kg, m, s, A, K, mol, cd, rad), factor, offset)
    capabilities: dict[str, bool] = field(default_factory=dict)
    _md: object = None
    sampled_inputs: tuple[str, ...] = ()  # inputs annotated as sampled at the step's start (fmubuild)
    default_step: float | None = None  # DefaultExperiment stepSize, if the FMU gives one
    interface: str = "cs"  # the interface this instance uses: "cs" (co-simulation) or "me" (model exchange)
    interfaces: tuple[str, ...] = ("cs",)  # the interfaces the FMU has
    n_states: int = 0  # model exchange: continuous states and event indicators
    n_indicators: int = 0
    arrays: dict[str, tuple[int, ...]] = field(default_factory=dict)  # FMI 3.0 array name -> its shape


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


INTERFACE_NAMES = {"cs": "co-simulation", "me": "Model Exchange"}
# FMI 3.0 variable types -> the master's (FMI 2.0's) types
FMI3_TYPES = {"Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String",
              "Enumeration": "Enumeration", **{t: "Integer" for t in ("Int8", "UInt8", "Int16", "UInt16", "Int32",
                                                                    "UInt32", "Int64", "UInt64")}}


def read_model(path: Path, interface: str | None = None) -> ModelInfo:
    """Read and check an FMU file; InputError if it is not a usable FMI 2.0 FMU.

    `interface` ("cs" or "me") picks the interface of an FMU that has both; None: co-simulation
    where the FMU has it, else Model Exchange."""
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such FMU file")
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an FMU (not a zip archive)")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as e:  # fmpy raises bare Exceptions of several kinds for broken archives
        raise InputError(f"{path}: not an FMU ({e})") from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise InputError(f"{path}: FMI {md.fmiVersion} is not supported (FMI 2.0 and 3.0)")
    have = tuple(k for k, e in (("cs", md.coSimulation), ("me", md.modelExchange)) if e is not None)
    if not have:
        raise InputError(f"{path}: neither a co-simulation nor a Model Exchange FMU")
    if interface is None:
        interface = have[0]
    elif interface not in have:
        raise InputError(f"{path}: has no {INTERFACE_NAMES[interface]} interface (it has "
                         f"{' and '.join(INTERFACE_NAMES[k] for k in have)})")
    units = {}
    for u in md.unitDefinitions:
        b = u.baseUnit
        exps = (0,) * 8 if b is None else (b.kg, b.m, b.s, b.A, b.K, b.mol, b.cd, b.rad)
        units[u.name] = (exps, 1.0 if b is None else b.factor, 0.0 if b is None else b.offset)
    variables = {}
    fmi3 = md.fmiVersion == "3.0"
    arrays: dict[str, tuple[int, ...]] = {}
    sized: dict[str, list[str]] = {}  # structural parameter -> the arrays it sizes
    for v in md.modelVariables:
        for d in v.dimensions:
            if getattr(d, "variable", None) is not None and v.name not in sized.setdefault(d.variable.name, []):
                sized[d.variable.name].append(v.name)
    sizing = {name: ", ".join(names) for name, names in sized.items()}
    for v in md.modelVariables:
        unit = v.unit if v.unit else (v.declaredType.unit if v.declaredType is not None else None)
        type_ = v.type
        if fmi3:
            if v.causality == "independent":
                continue
            type_ = FMI3_TYPES.get(v.type)
            if type_ is None:
                what = f"{v.type} variables" + (" (clocks)" if v.type == "Clock" else "")
                raise InputError(f"{path}: variable '{v.name}': {what} are not supported")
        items = ({i.name: int(i.value) for i in v.declaredType.items}
                 if v.type == "Enumeration" and v.declaredType is not None else None)

        def var(name, vr, start, element=None):
            return Variable(name, vr, type_, v.causality, v.variability, v.initial, start, unit, v.description,
                            items=items, nominal=_nominal(v), fmi_type=v.type if fmi3 else None, element=element,
                            structural=sizing.get(v.name))

        if fmi3 and v.dimensions:
            shape = tuple(int(n) for n in v.shape)
            arrays[v.name] = shape
            for k, name in enumerate(element_names(v.name, shape)):
                start = v.start if v.type == "String" else _element_start(v.start, k, shape)
                variables[name] = var(name, _ELEMENT_KEYS + len(variables), start,
                                      (v.valueReference, k, math.prod(shape)))
        else:
            variables[v.name] = var(v.name, v.valueReference, v.start)
    for u in md.outputs:
        if u.dependencies is None:
            continue
        deps = u.dependencies
        if interface == "me":  # an ME output may depend on states too: the master needs its inputs only
            deps = [d for d in deps if d.causality == "input"]
        names = [n for d in deps for n in (element_names(d.name, arrays[d.name]) if d.name in arrays else [d.name])]
        for out in (element_names(u.variable.name, arrays[u.variable.name]) if u.variable.name in arrays
                    else [u.variable.name]):
            if out in variables:
                variables[out].dependencies = names
    cs = md.coSimulation if interface == "cs" else md.modelExchange
    de = md.defaultExperiment
    caps = {
        "canGetAndSetFMUstate": bool(cs.canGetAndSetFMUstate),
        "canSerializeFMUstate": bool(cs.canSerializeFMUstate),
        # the master's integrator takes any step
        "canHandleVariableCommunicationStepSize": interface == "me" or bool(cs.canHandleVariableCommunicationStepSize),
    }
    if interface == "me":
        caps["needsCompletedIntegratorStep"] = bool(cs.needsCompletedIntegratorStep)
    elif fmi3:
        caps["hasEventMode"] = bool(cs.hasEventMode)  # fmi3DoStep may ask for event handling, return early
    return ModelInfo(
        path, sha256_of(path), md.fmiVersion, md.modelName, cs.modelIdentifier, md.guid,
        md.generationTool, variables, units, caps, md, _sampled_inputs(path),
        float(de.stepSize) if de is not None and de.stepSize not in (None, "") else None,
        interface, have, int(md.numberOfContinuousStates or 0), int(md.numberOfEventIndicators or 0), arrays,
    )


_ELEMENT_KEYS = 1 << 32  # the master's keys of array elements: above every FMI value reference (32 bit)


def element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """The names of an FMI 3.0 array's elements in row-major order, as the master shows them:
    `v[1]`, `v[2]`; `m[1,1]`, `m[1,2]`, ... (indices from 1, as FMI 3.0's structured names)."""
    return [f"{name}[{','.join(map(str, k))}]" for k in itertools.product(*(range(1, n + 1) for n in shape))]


def _element_start(start, k: int, shape: tuple[int, ...]):
    """The start value of element k of a numeric or Boolean array whose start attribute lists its values
    (or one for all)."""
    if start is None:
        return None
    values = start.split() if isinstance(start, str) else list(start) if isinstance(start, (list, tuple)) else [start]
    if len(values) == math.prod(shape):
        return values[k]
    return values[0] if len(values) == 1 else None


def _nominal(v) -> float:
    text = v.nominal if v.nominal else (v.declaredType.nominal if v.declaredType is not None else None)
    try:
        value = abs(float(text)) if text else 1.0
    except ValueError:
        return 1.0
    return value if value > 0 else 1.0


def _sampled_inputs(path: Path) -> tuple[str, ...]:
    """Inputs with the flapcosim annotation <Tool name="flapcosim"><SampledInput/> (fmpy does not read
    annotations); a third-party FMU has none."""
    from xml.etree import ElementTree as ET

    from ...fmutools.fmubuild import ANNOTATION_TOOL, SAMPLED_TAG

    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return tuple(sv.get("name") for sv in root.iterfind("ModelVariables/ScalarVariable")
                 if sv.get("causality") == "input"
                 and sv.find(f"Annotations/Tool[@name='{ANNOTATION_TOOL}']/{SAMPLED_TAG}") is not None)


def extracted(info: ModelInfo) -> Path:
    """A persistent extraction of the FMU, one per content hash.

    Extracting once (instead of into a new temporary folder per run) keeps
    compiled caches next to the FMU's code (numba's cache=True) valid across runs.
    """
    from fmpy import extract

    from ...fmutools.project_fmus import cache_dir

    target = cache_dir() / "extracted" / info.sha256[:20]
    if not (target / "modelDescription.xml").is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".x-", dir=target.parent))
        try:
            extract(str(info.path), str(tmp))
        except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, ValueError) as e:
            shutil.rmtree(tmp, ignore_errors=True)
            raise InputError(f"{info.path}: damaged FMU archive: {e}") from None
        try:
            os.rename(tmp, target)
        except OSError:  # another process won the race: use its copy
            shutil.rmtree(tmp, ignore_errors=True)
    return target


LogSink = Callable[[str, str, str, str], None]  # instance, status, category, message

# One callback structure for the whole process, never freed: an FMU may keep the
# pointer for as long as it likes.  Messages go to the sink of the instance's name.
_LOG_SINKS: dict[str, LogSink] = {}
_CALLBACKS = None


def _callbacks():
    global _CALLBACKS
    if _CALLBACKS is None:
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
        )

        def logger(env, instance, status, category, message):
            name = (instance or b"").decode(errors="replace")
            sink = _LOG_SINKS.get(name)
            if sink is not None:
                sink(name, STATUS.get(status, str(status)), (category or b"").decode(errors="replace"),
                     (message or b"").decode(errors="replace"))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _CALLBACKS = cb
    return _CALLBACKS


class Slave:
    """One FMI 2.0 co-simulation instance of an FMU, driven through fmpy."""

    def __init__(self, name: str, info: ModelInfo, log: LogSink | None = None):
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.info = info
        self.time = None  # simulation time of the last call, for error messages
        self._fmu = FMU2Slave(
            guid=info.guid, unzipDirectory=str(extracted(info)),
            modelIdentifier=info.identifier, instanceName=name,
        )
        self._hold_gil()
        if log is not None:
            _LOG_SINKS[name] = log
        cb = _callbacks()
        self._instantiated = False
        self._call("instantiate", lambda: self._fmu.instantiate(callbacks=cb, loggingOn=log is not None))
        self._instantiated = True
        f = self._fmu
        self._component = f.component
        self._doStep = f.dll.fmi2DoStep
        self._doStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self._doStep.restype = ctypes.c_int

    def _hold_gil(self):
        """Call the FMU's functions without releasing the GIL (ctypes.PyDLL).

        A plain CDLL releases the GIL around every foreign call, and a pythonfmu
        FMU takes it straight back (PyGILState_Ensure): two hand-overs per call
        for nothing, since the master is single-threaded.
        """
        from fmpy import platform, sharedLibraryExtension

        lib = os.path.join(self._fmu.unzipDirectory, "binaries", platform,
                           self.info.identifier + sharedLibraryExtension)
        dll = ctypes.PyDLL(lib)
        for fname, f in list(self._fmu._functions.items()):
            g = getattr(dll, fname)
            g.argtypes, g.restype = f.argtypes, f.restype
            g.argnames = getattr(f, "argnames", None)
            self._fmu._functions[fname] = g
        self._fmu.dll = dll

    # -- error choke point -------------------------------------------------
    def _fail(self, function: str, detail: str) -> SimulationError:
        at = "" if self.time is None else f" at t={self.time:.9g} s"
        return SimulationError(f"instance '{self.name}': {function} {detail}{at}", self.time)

    def _call(self, function: str, thunk):
        from fmpy.fmi1 import FMICallException

        try:
            return thunk()
        except FMICallException as e:
            raise self._fail(f"fmi2{function[0].upper()}{function[1:]}",
                             f"returned {STATUS.get(e.status, e.status)}") from None
        except Exception as e:  # fmpy raises plain Exception for failed instantiation / loading
            raise self._fail(f"fmi2{function[0].upper()}{function[1:]}", f"failed: {e}") from None

    def _check(self, function: str, status: int):
        if status > 1:
            raise self._fail(function, f"returned {STATUS.get(status, status)}")

    # -- life cycle --------------------------------------------------------
    def setup_experiment(self, start: float, stop: float | None):
        self.time = start
        self._call("setupExperiment", lambda: self._fmu.setupExperiment(startTime=start, stopTime=stop))

    def enter_initialization_mode(self):
        self._call("enterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization_mode(self):
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self):
        self._call("terminate", self._fmu.terminate)

    def free(self):
        # fmi2FreeInstance only: the shared library stays loaded.  Unloading it
        # (fmpy's freeInstance does) crashes the process later, when the garbage
        # collector frees Python objects a pythonfmu FMU created from its library.
        if self._instantiated:
            self._instantiated = False
            self._fmu.fmi2FreeInstance(self._component)
            _LOG_SINKS.pop(self.name, None)

    def reset(self):
        self._call("reset", self._fmu.reset)

    # -- values by name (set-up, recording) --------------------------------
    def set_value(self, var: Variable, value):
        vr = [var.vr]
        if var.type == "Real":
            self._call("setReal", lambda: self._fmu.setReal(vr, [float(value)]))
        elif var.type in ("Integer", "Enumeration"):
            self._call("setInteger", lambda: self._fmu.setInteger(vr, [int(value)]))
        elif var.type == "Boolean":
            self._call("setBoolean", lambda: self._fmu.setBoolean(vr, [bool(value)]))
        elif var.type == "String":
            self._call("setString", lambda: self._fmu.setString(vr, [str(value)]))  # fmpy encodes it
        else:
            raise InputError(f"instance '{self.name}': variable '{var.name}' has unsupported type {var.type}")

    def get_values(self, type_: str, vrs: list[int]) -> list:
        if type_ == "Real":
            return self._call("getReal", lambda: self._fmu.getReal(vrs))
        if type_ in ("Integer", "Enumeration"):
            return self._call("getInteger", lambda: self._fmu.getInteger(vrs))
        if type_ == "Boolean":
            return self._call("getBoolean", lambda: self._fmu.getBoolean(vrs))
        if type_ == "String":
            return [s.decode() for s in self._call("getString", lambda: self._fmu.getString(vrs))]
        raise InputError(f"instance '{self.name}': unsupported type {type_}")

    # -- hot path ------------------------------------------------------------
    def real_port(self, vrs: list[int], buffer: np.ndarray) -> "RealPort":
        return RealPort(self, vrs, buffer)

    def do_step(self, t: float, h: float):
        self.time = t
        status = self._doStep(self._component, t, h, 1)
        if status > 1:
            detail = f"returned {STATUS.get(status, status)}"
            if status == 2:  # Discard: did the FMU end the simulation (FMI 2.0 4.2.3), and how far did it get?
                last = self._status_query("getRealStatus", 2)  # fmi2LastSuccessfulTime
                if self._status_query("getBooleanStatus", 3) and not self._terminates_on_discard:
                    raise Terminated(self.name, t, last)
                if last is not None:
                    detail += f" (last successful time {last:.9g} s)"
            raise self._fail("fmi2DoStep", detail)

    @property
    def _terminates_on_discard(self) -> bool:
        """pythonfmu (0.7) answers fmi2Terminated = true after every Discard: its slaves' do_step has only
        True or False (cppfmu's "stop"), so a failed step cannot be told from a requested end.  Its
        Discards stay failures; an FMU of another tool is taken at its word."""
        return (self.info.generation_tool or "").lower().startswith("pythonfmu")

    def _status_query(self, method: str, kind: int):
        """An fmi2Get*Status value, or None: the queries are optional, and an FMU may refuse them."""
        try:
            return getattr(self._fmu, method)(kind)
        except Exception:
            return None

    # -- FMU state -------------------------------------------------------------
    def get_state(self):
        return self._call("getFMUstate", self._fmu.getFMUstate)

    def set_state(self, state):
        self._call("setFMUstate", lambda: self._fmu.setFMUstate(state))

    def free_state(self, state):
        self._call("freeFMUstate", lambda: self._fmu.freeFMUstate(state))

    def serialize_state(self, state) -> bytes:
        return bytes(self._call("serializeFMUstate", lambda: self._fmu.serializeFMUstate(state)))

    def deserialize_state(self, data: bytes):
        return self._call("deSerializeFMUstate", lambda: self._fmu.deSerializeFMUstate(data))


class RealPort:
    """A fixed set of Real variables of one slave, read or written in one call.

    `buffer` is a contiguous float64 numpy slice (of the master's Y or U vector):
    fmi2GetReal writes straight into it, fmi2SetReal reads straight from it.
    """

    def __init__(self, slave: Slave, vrs: list[int], buffer: np.ndarray):
        if buffer.dtype != np.float64 or not buffer.flags.c_contiguous or len(buffer) != len(vrs):
            raise ValueError("RealPort needs a contiguous float64 buffer of one value per variable")
        self.slave = slave
        self.n = len(vrs)
        self.values = buffer
        self._vrs = (ctypes.c_uint * max(self.n, 1))(*vrs)
        # the arguments as ctypes objects, built once, and functions of their own without argtypes:
        # ctypes then passes the objects as they are instead of converting four arguments per call
        self._args = (ctypes.c_void_p(slave._component), self._vrs, ctypes.c_size_t(self.n),
                      ctypes.c_void_p(buffer.ctypes.data if self.n else None))
        dll = slave._fmu.dll
        self._get, self._set = dll["fmi2GetReal"], dll["fmi2SetReal"]  # new function objects (not cached)
        self._get.restype = self._set.restype = ctypes.c_int

    def read(self) -> np.ndarray:
        if self.n:
            status = self._get(*self._args)
            if status > 1:
                self.slave._check("fmi2GetReal", status)
        return self.values

    def write(self):
        if self.n:
            status = self._set(*self._args)
            if status > 1:
                self.slave._check("fmi2SetReal", status)
