"""EMA: pythonfmu adapter of the electromechanical actuator (flapcosim.ema, shipped as flap_ema).

Declarations only; the physics and the stepping live in flap_ema.  Every parameter of
flap_ema.parameters is an FMI parameter with its unit; `inverter.model` (Integer) picks the
average-value (0) or switching (1) inverter.
"""

import math
import pickle

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from flap_ema.guards import Guarded, WholePorts, keep_thread_state, never_raise, step_problem
from flap_ema.kernel import K_SUBSTEPS, Y_NAMES
from flap_ema.model import EmaModel
from flap_ema.parameters import PARAMETERS
from flap_ema.parameters import UNITS as PARAMETER_UNITS

INPUTS = (
    ("position_command", "m", "commanded EMA output displacement"),
    ("rod_position", "m", "rod displacement measured at the EMA output (position-loop feedback)"),
    ("rod_force", "N", "axial force in the actuating rod, positive in compression (acts on the nut/rod mass)"),
)
OUTPUTS = {
    "nut_velocity": ("m/s", "velocity of the EMA output point (nut/rod mass): drives the linkage"),
    "nut_position": ("m", "displacement of the EMA output point (nut/rod mass)"),
    "motor_speed": ("rad/s", "rotor speed relative to the housing"),
    "motor_angle": ("rad", "rotor angle relative to the housing"),
    "i_d": ("A", "d-axis stator current (phase peak)"),
    "i_q": ("A", "q-axis stator current (phase peak)"),
    "u_d": ("V", "d-axis voltage command of the inverter (limited, phase peak)"),
    "u_q": ("V", "q-axis voltage command of the inverter (limited, phase peak)"),
    "motor_torque": ("N.m", "electromagnetic torque"),
    "prsm_force": ("N", "axial force of the screw on the nut, positive outward (= rod force in a static balance)"),
    "anchorage_deflection": ("m", "housing displacement on the anchorage, positive outward"),
    "nut_velocity_mean": ("m/s", "mean velocity of the EMA output point over the last step (its displacement / step)"),
    # losses and temperatures (docs/ema.md, "Losses"): powers are means over the last step (its energy / step)
    "power.electrical": ("W", "DC-bus input power (motor terminals + inverter loss; negative = regeneration)"),
    "power.mechanical": ("W", "power the nut delivers to the rod, rod_force * nut velocity (positive driving the load)"),
    "loss.copper": ("W", "winding copper loss 1.5 R(T) |i_dq|^2"),
    "loss.iron": ("W", "stator iron loss (Bertotti: hysteresis + eddy current + excess)"),
    "loss.inverter": ("W", "inverter conduction + switching loss"),
    "loss.friction": ("W", "PRSM friction (Eq. 19) + motor viscous friction"),
    "loss.damping": ("W", "structural damping of the PRSM contact and the anchorage"),
    "efficiency": ("1", "power.mechanical / power.electrical when motoring, the inverse when regenerating, else 0"),
    "temperature.winding": ("K", "winding temperature"),
    "temperature.stator": ("K", "stator iron temperature"),
    "temperature.magnet": ("K", "rotor / magnet temperature"),
    "temperature.housing": ("K", "housing temperature"),
    "energy.electrical": ("J", "DC-bus input energy since the start"),
    "energy.mechanical": ("J", "work done on the rod at the nut since the start"),
    "energy.copper": ("J", "copper loss energy since the start"),
    "energy.iron": ("J", "iron loss energy since the start"),
    "energy.inverter": ("J", "inverter loss energy since the start"),
    "energy.friction": ("J", "friction loss energy since the start"),
    "energy.damping": ("J", "structural damping energy since the start"),
    "energy.ambient": ("J", "heat given to the ambient since the start (housing + inverter)"),
    "energy.stored": ("J", "magnetic + kinetic + spring energy of the state"),
    "energy.thermal": ("J", "heat stored in the thermal network above ambient, sum C_i (T_i - T_ambient)"),
}

UNITS = {**PARAMETER_UNITS, **{n: u for n, u, _ in INPUTS}, **{n: u for n, (u, _) in OUTPUTS.items()}}
# every output is a function of the state: no direct feed-through
FEEDTHROUGH = {}
# the digital controller reads these at its sample instants (each step's start), rod_force acts
# continuously: a master that extrapolates must hand the first two their step-start value
SAMPLED_INPUTS = ("position_command", "rod_position")
# the magnitudes of the coupled outputs (FMI nominal): an adaptive master scales its error by them
NOMINALS = {"nut_velocity": 0.1, "nut_position": 0.01}


class EMA(Guarded, WholePorts, Fmi2Slave):
    author = "flapcosim"
    description = "Direct-drive EMA: PMSM (id=0), position/speed/current cascade, SVPWM inverter, roller screw, anchorage"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0 drops one reference too many to log_queue when a slave
        # raises; the list is then freed under the slave and the host's garbage
        # collector crashes.  Spare references keep it alive.
        self._log_queue_pins = [self.log_queue] * 16
        self.model = EmaModel()
        self.inputs = {n: 0.0 for n, _, _ in INPUTS}
        self.t0 = 0.0
        self.t_stop = math.inf
        # FMI 2.0 CS state, for refusing calls out of order: instantiated, initialization, stepping, terminated
        self.phase = "instantiated"
        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for p in PARAMETERS:
            self.register_variable(
                Real(p.name, description=f"{p.description} [{p.tag}]", getter=self._param_getter(p.name),
                     setter=self._param_setter(p.name), **par), nested=False)
        self.register_variable(
            Integer("inverter.model", description="inverter model: 0 = SVPWM average value, 1 = switching",
                    getter=lambda: self.model.inverter_model, setter=self._set_inverter_model, **par),
            nested=False)
        for name, _, desc in INPUTS:
            self.register_variable(
                Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous, description=desc,
                     getter=self._input_getter(name), setter=self._input_setter(name)), nested=False)
        self._out_index = {}  # value reference -> index into the model's output vector
        for i, name in enumerate(Y_NAMES):
            var = Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                       description=OUTPUTS[name][1], getter=self._output_getter(i))
            self.register_variable(var, nested=False)
            self._out_index[var.value_reference] = i
        self._in_name = {v.value_reference: v.name for v in self.vars.values() if v.name in self.inputs}
        # the integrator's effort, for benchmarks (locals: no other tool needs to look at them)
        for name, desc, scale in (("solver.steps", "RK4 substeps taken", 1),
                                  ("solver.evaluations", "right-hand-side evaluations", 4)):
            self.register_variable(
                Integer(name, causality=Fmi2Causality.local, variability=Fmi2Variability.discrete,
                        description=desc, getter=self._substeps_getter(scale)), nested=False)

    # getters/setters bound by name (closures: the names contain dots)
    def _param_getter(self, name):
        return lambda: self.model.parameters[name]

    def _param_setter(self, name):
        def setter(value):
            if self._settable(name, parameter=True):
                self.model.parameters[name] = float(value)
        return setter

    def _set_inverter_model(self, value):
        if self._settable("inverter.model", parameter=True):
            self.model.inverter_model = int(value)

    def _substeps_getter(self, scale):
        return lambda: 0 if self.model.k is None else scale * int(self.model.k[K_SUBSTEPS])

    def _output_getter(self, i):
        return lambda: float(self.model.y[i])

    def _output_values(self):  # WholePorts: the outputs in _out_index order
        return self.model.y.tolist()

    def setup_experiment(self, start_time, stop_time, tolerance):
        if self._out_of_order("fmi2SetupExperiment", ("instantiated",)):
            return
        self.t0 = float(start_time)
        self.t_stop = math.inf if stop_time is None else float(stop_time)

    def _initialize(self):
        # the range checks of flap_ema.parameters let a NaN through (every comparison is false)
        bad = [n for n, v in self.model.parameters.items() if not math.isfinite(v)]
        if bad:
            raise ValueError(f"parameter(s) not finite: {', '.join(bad)}")
        self.model.initialize(self.t0)

    def enter_initialization_mode(self):
        if self._out_of_order("fmi2EnterInitializationMode", ("instantiated",)):
            return
        self._initialize()  # compiles the kernel (cached) on first use
        self.phase = "initialization"

    def exit_initialization_mode(self):
        if self._out_of_order("fmi2ExitInitializationMode", ("initialization",)):
            return
        self._initialize()  # parameters may have been set during initialization
        self.phase = "stepping"

    def terminate(self):
        self.phase = "terminated"

    def do_step(self, current_time, step_size):
        keep_thread_state()
        why = step_problem(self.phase, current_time, step_size, self.t_stop, self.inputs)
        if why:  # fmi2Discard with the reason: the kernel would hang on a NaN step, or step a model not set up
            self.log(f"fmi2DoStep refused: {why}", Fmi2Status.discard)
            return False
        i = self.inputs
        if self.model.step(current_time, step_size, i["position_command"], i["rod_position"], i["rod_force"]):
            return True
        self.log(f"fmi2DoStep: the state is not finite after the step from t={current_time!r} s", Fmi2Status.discard)
        return False

    def _get_fmu_state(self):
        # before initialisation the model has no state yet (FMI allows the call: nothing to copy)
        model = None if self.model.x is None else self.model.get_state()
        return {"model": model, "inputs": dict(self.inputs), "t0": self.t0}

    def _set_fmu_state(self, state):
        if state["model"] is not None:
            self.model.set_state(state["model"])
        self.inputs = dict(state["inputs"])
        self.t0 = state["t0"]

    @staticmethod
    def _fmu_state_to_bytes(state):
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state):
        return pickle.loads(state)


# the setters and do_step never raise (guards.py says why)
never_raise(EMA)
