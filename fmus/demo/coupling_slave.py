"""OscillatorCoupling: mass 2 and the coupling spring-damper (pythonfmu adapter)."""

import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from flap_demo_coupling.guards import keep_thread_state  # libcosim's and Ecos's threads: guards.py
from flap_demo_coupling.oscillator import HeldInputStep, coupling_force, coupling_matrices

UNITS = {"m": "kg", "k": "N/m", "d": "N.s/m", "kc": "N/m", "dc": "N.s/m", "x0": "m", "v0": "m/s",
         "x1": "m", "v1": "m/s", "force": "N", "x": "m", "v": "m/s"}
# the coupling force is computed from the inputs of the same instant
FEEDTHROUGH = {"force": ["x1", "v1"]}


class OscillatorCoupling(Fmi2Slave):
    description = "Mass on a spring to ground, coupled to an input position by a spring-damper"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0 drops one reference too many to log_queue when a slave
        # raises; the list is then freed under the slave and the host's garbage
        # collector crashes.  Spare references keep it alive.
        self._log_queue_pins = [self.log_queue] * 16
        self.m, self.k, self.d = 1.0, 4.0 * math.pi**2, 0.0
        self.kc, self.dc = 10.0, 0.5
        self.x0, self.v0 = 0.0, 0.0
        self.x1, self.v1 = 0.0, 0.0
        self.x, self.v = self.x0, self.v0
        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("m", description="mass", **par))
        self.register_variable(Real("k", description="spring stiffness to ground", **par))
        self.register_variable(Real("d", description="damping to ground", **par))
        self.register_variable(Real("kc", description="coupling stiffness", **par))
        self.register_variable(Real("dc", description="coupling damping", **par))
        self.register_variable(Real("x0", description="initial position", **par))
        self.register_variable(Real("v0", description="initial velocity", **par))
        self.register_variable(Real("x1", causality=Fmi2Causality.input, description="position of mass 1"))
        self.register_variable(Real("v1", causality=Fmi2Causality.input, description="velocity of mass 1"))
        self.register_variable(Real("force", causality=Fmi2Causality.output, getter=self._force,
                                    description="coupling force on mass 1"))
        self.register_variable(Real("x", causality=Fmi2Causality.output, description="position of mass 2"))
        self.register_variable(Real("v", causality=Fmi2Causality.output, description="velocity of mass 2"))

    def _force(self):
        return coupling_force(self.x1, self.v1, self.x, self.v, self.kc, self.dc)

    def enter_initialization_mode(self):
        self._step = HeldInputStep(*coupling_matrices(self.m, self.k, self.d, self.kc, self.dc))
        self.x, self.v = self.x0, self.v0

    def do_step(self, current_time, step_size):
        keep_thread_state()
        self.x, self.v = self._step(np.array([self.x, self.v]), [self.x1, self.v1], step_size)
        return True

    def _get_fmu_state(self):
        return {"x": self.x, "v": self.v, "x1": self.x1, "v1": self.v1}

    def _set_fmu_state(self, state):
        self.x, self.v, self.x1, self.v1 = state["x"], state["v"], state["x1"], state["v1"]
