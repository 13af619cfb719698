"""Reliability guards of the project's pythonfmu slaves: refused calls are logged, never raised.

fmubuild ships this file into every FMU package as `guards.py` (as fmu_numba_cache.py is shipped
as `numba_cache.py`), so that each FMU stays self-contained; the EMA and linkage adapters import
it from their package (`from flap_ema.guards import ...`).  A slave class takes `Guarded` as a
mixin, keeps its FMI life-cycle state in `self.phase` ("instantiated", "initialization",
"stepping", "terminated") and is wrapped by `never_raise` after its definition; its do_step
calls `keep_thread_state` first.  `WholePorts` is their shared hot path: a whole fmi2GetReal /
fmi2SetReal of outputs or inputs in one call.
"""

import ctypes
import functools
import math
import threading

from pythonfmu.enums import Fmi2Status

MAX_STEP = 1e3  # s


def step_problem(phase: str, t: float, h: float, t_stop: float, inputs: dict) -> str | None:
    """Why fmi2DoStep(t, h) cannot be done, or None."""
    if phase != "stepping":
        return f"the FMU is in its {phase} state (fmi2DoStep needs fmi2ExitInitializationMode, and not fmi2Terminate)"
    if not (math.isfinite(h) and h > 0):
        return f"step size {h!r} s: must be positive and finite"
    if h > MAX_STEP:
        return f"step size {h!r} s: longer than {MAX_STEP:g} s (the model steps in microseconds: it would not return)"
    if not math.isfinite(t):
        return f"communication point {t!r} s is not finite"
    if t + h > t_stop + 1e-9 * max(1.0, abs(t_stop)):
        return f"the step ends at {t + h!r} s, after the stop time {t_stop!r} s"
    if not all(map(math.isfinite, inputs.values())):
        return f"input(s) not finite: {', '.join(n for n, v in inputs.items() if not math.isfinite(v))}"
    return None


_THREADS = set()  # threads whose Python thread state is kept


def keep_thread_state() -> None:
    """Keep the calling thread's Python thread state from one FMI call to the next.

    pythonfmu wraps every call in PyGILState_Ensure/Release.  On a thread that Python did not start
    (libcosim's and Ecos's workers) that creates and destroys a thread state per call: in libcosim
    the coupled system spent 2.5x the CPU time per step (docs/performance.md).  One Ensure that is
    never released keeps the state; the GIL is still released at the end of every call.  A thread
    that Python started (a Python host's, the master's) keeps its own state anyway: it is left as
    it is (threading knows such a foreign thread only as a _DummyThread).
    """
    ident = threading.get_ident()
    if ident not in _THREADS:
        _THREADS.add(ident)
        if isinstance(threading.current_thread(), threading._DummyThread):
            ctypes.pythonapi.PyGILState_Ensure()


class Guarded:
    """Checks of a pythonfmu slave's setters and life-cycle calls against its `phase`."""

    phase: str

    def _settable(self, name, parameter=False) -> bool:
        """Whether `name` may be set now; if not, the value is ignored and the reason logged (a setter
        never raises: see `never_raise`)."""
        if self.phase == "terminated":
            why = "after fmi2Terminate"
        elif parameter and self.phase == "stepping":
            why = "after initialisation: it is a fixed parameter"
        else:
            return True
        self.log(f"fmi2Set: {name} cannot be set {why} (value ignored)", Fmi2Status.error)
        return False

    def _out_of_order(self, function, phases) -> bool:
        """A life-cycle call in a state that does not allow it: logged and ignored (raising gives
        fmi2Fatal, and exceptions are what pythonfmu handles worst: see `never_raise`)."""
        if self.phase in phases:
            return False
        self.log(f"{function} ignored: not allowed in the {self.phase} state", Fmi2Status.error)
        return True


# pythonfmu 0.7.0 crashes the host after a few exceptions from a slave's setters (found by
# tests/fuzz/test_fuzz_fmi.py: five refused fmi2SetReal calls, then a segfault at the next
# fmi2Instantiate; sys.getrefcount shows the slave and its class losing a reference per exception).
# So the setters and do_step never raise: what they refuse is a logged error (a set is then
# ignored, as pythonfmu has no fmi2Error; a step is fmi2Discard).
REFUSING = ("do_step", "set_integer", "set_real", "set_boolean", "set_string")


def _refusing(method):
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except Exception as e:
            self.log(f"{method.__name__} refused: {type(e).__name__}: {e}", Fmi2Status.error)
            return False
    return call


def never_raise(cls):
    """Wrap the REFUSING methods of the slave class `cls`; returns `cls`."""
    for name in REFUSING:
        setattr(cls, name, _refusing(getattr(cls, name)))
    return cls


class WholePorts:
    """fmi2GetReal of outputs and fmi2SetReal of inputs in one call each (pythonfmu calls a getter or
    setter per variable, and a master reads and writes several per step); other variables go through
    pythonfmu's per-variable path.  The slave provides `inputs` (name -> value), `_in_name` (value
    reference -> input name), `_out_index` (value reference -> position) and `_output_values()` (the
    outputs in that order), and takes `Guarded` too."""

    def _input_getter(self, name):
        return lambda: self.inputs[name]

    def _input_setter(self, name):
        def setter(value):
            if self._settable(name):
                self.inputs[name] = float(value)
        return setter

    def get_real(self, vrs):
        try:
            where = [self._out_index[vr] for vr in vrs]
        except KeyError:  # not only outputs
            return super().get_real(vrs)
        values = self._output_values()
        return [values[i] for i in where]

    def set_real(self, vrs, values):
        try:
            names = [self._in_name[vr] for vr in vrs]
        except KeyError:  # not only inputs
            return super().set_real(vrs, values)
        if self.phase == "terminated":  # the one phase that refuses inputs: each one is logged
            for name in names:
                self._settable(name)
            return
        inputs = self.inputs
        for name, value in zip(names, values):
            inputs[name] = float(value)
