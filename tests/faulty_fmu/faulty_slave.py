"""Faulty: the demo's mass on a spring (OscillatorMass's variables) that crashes or hangs on request.

The isolation tests drop it in for OscillatorMass.  `fault` says how it fails
once the simulation time reaches `fault_at`, in `fault_call` (doStep, or
getReal of its outputs): segfault (reads address 0), abort, exit (os._exit(3)),
hang (sleeps for an hour) or none; or, with `log`, it logs a warning in every such call
and goes on.
"""

import ctypes
import os
import time

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

UNITS = {"m": "kg", "k": "N/m", "d": "N.s/m", "x0": "m", "v0": "m/s", "fault_at": "s",
         "force": "N", "x": "m", "v": "m/s"}


class Faulty(Fmi2Slave):
    description = "Mass on a spring to ground that segfaults, aborts, exits or hangs at a given time"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._log_queue_pins = [self.log_queue] * 16  # pythonfmu 0.7.0 drops a reference too many (see the demo)
        self.m, self.k, self.d = 1.0, 39.47841760435743, 0.0
        self.x0, self.v0 = 1.0, 0.0
        self.fault, self.fault_at, self.fault_call = "none", 0.0, "doStep"
        self.force = 0.0
        self.x, self.v = self.x0, self.v0
        self.t = 0.0
        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for name in ("m", "k", "d", "x0", "v0", "fault_at"):
            self.register_variable(Real(name, **par))
        self.register_variable(String("fault", description="none | segfault | abort | exit | hang | log", **par))
        self.register_variable(String("fault_call", description="doStep | getReal", **par))
        self.register_variable(Real("force", causality=Fmi2Causality.input))
        self.register_variable(Real("x", causality=Fmi2Causality.output, getter=self._x))
        self.register_variable(Real("v", causality=Fmi2Causality.output))

    def _fail(self, call):
        if self.fault != "none" and self.fault_call == call and self.t >= self.fault_at:
            if self.fault == "segfault":
                ctypes.string_at(0)
            elif self.fault == "abort":
                os.abort()
            elif self.fault == "exit":
                os._exit(3)
            elif self.fault == "hang":
                time.sleep(3600)
            elif self.fault == "log":
                self.log(f"{call} at t={self.t:g}", Fmi2Status.warning)

    def _x(self):
        self._fail("getReal")
        return self.x

    def enter_initialization_mode(self):
        self.x, self.v = self.x0, self.v0

    def do_step(self, current_time, step_size):
        self.t = current_time
        self._fail("doStep")
        self.v += step_size * (self.force - self.k * self.x - self.d * self.v) / self.m  # semi-implicit Euler
        self.x += step_size * self.v
        self.t = current_time + step_size
        return True
