"""OscillatorMass: mass 1 of the two-mass oscillator (pythonfmu adapter)."""

import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from flap_demo_mass.guards import keep_thread_state  # libcosim's and Ecos's threads: guards.py
from flap_demo_mass.oscillator import HeldInputStep, mass_matrices

UNITS = {"m": "kg", "k": "N/m", "d": "N.s/m", "x0": "m", "v0": "m/s", "fail_at": "s",
         "force": "N", "x": "m", "v": "m/s"}


class OscillatorMass(Fmi2Slave):
    description = "Mass on a spring to ground, driven by an input force"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0 drops one reference too many to log_queue when a slave
        # raises; the list is then freed under the slave and the host's garbage
        # collector crashes.  Spare references keep it alive.
        self._log_queue_pins = [self.log_queue] * 16
        self.m, self.k, self.d = 1.0, 4.0 * math.pi**2, 0.0
        self.x0, self.v0 = 1.0, 0.0
        self.fail_at = -1.0  # fault injection for the master's tests: raise at this time (< 0: never)
        self.force = 0.0
        self.x, self.v = self.x0, self.v0
        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("m", description="mass", **par))
        self.register_variable(Real("k", description="spring stiffness to ground", **par))
        self.register_variable(Real("d", description="damping to ground", **par))
        self.register_variable(Real("x0", description="initial position", **par))
        self.register_variable(Real("v0", description="initial velocity", **par))
        self.register_variable(Real("fail_at", description="raise in do_step at this time (test aid; <0 never)", **par))
        self.register_variable(Real("force", causality=Fmi2Causality.input, description="force on the mass"))
        self.register_variable(Real("x", causality=Fmi2Causality.output, description="position"))
        self.register_variable(Real("v", causality=Fmi2Causality.output, description="velocity"))

    def enter_initialization_mode(self):
        self._step = HeldInputStep(*mass_matrices(self.m, self.k, self.d))
        self.x, self.v = self.x0, self.v0

    def do_step(self, current_time, step_size):
        keep_thread_state()
        if 0.0 <= self.fail_at <= current_time:
            self.log(f"failing on purpose at t={current_time:g} (fail_at)", Fmi2Status.error)
            raise RuntimeError(f"injected failure at t={current_time}")
        self.x, self.v = self._step(np.array([self.x, self.v]), self.force, step_size)
        return True

    def _get_fmu_state(self):
        return {"x": self.x, "v": self.v, "force": self.force}

    def _set_fmu_state(self, state):
        self.x, self.v, self.force = state["x"], state["v"], state["force"]
