"""EmaModel: the stepping EMA (what the FMU adapter drives), FMI-free.

    m = EmaModel({"prsm.clearance": 0.0})
    m.initialize(t0=0.0)
    m.step(t, dt, position_command, rod_position, rod_force)   # -> True, or False on failure
    m.output("nut_position")

Inputs are held over a step.  get_state()/set_state() copy everything that evolves, so a
restored model repeats a trajectory bit for bit.
"""

from __future__ import annotations

import copy

import numpy as np

from . import compiled, kernel
from .parameters import DEFAULTS, INVERTER_AVERAGE, INVERTER_SWITCHING, pack

OUTPUT_INDEX = {name: i for i, name in enumerate(kernel.Y_NAMES)}


class EmaModel:
    def __init__(self, parameters: dict[str, float] | None = None, inverter_model: int = INVERTER_AVERAGE):
        self.parameters: dict[str, float] = dict(DEFAULTS)
        if parameters:
            unknown = sorted(set(parameters) - set(DEFAULTS))
            if unknown:
                raise ValueError(f"unknown EMA parameter(s): {', '.join(unknown)}")
            self.parameters.update(parameters)
        self.inverter_model = inverter_model
        self.y = np.zeros(kernel.NY)
        self._p = None
        self.x = self.d = self.k = None

    def initialize(self, t0: float = 0.0) -> None:
        """Check and pack the parameters; start at rest at `initial.position`."""
        if self.inverter_model not in (INVERTER_AVERAGE, INVERTER_SWITCHING):
            raise ValueError(f"inverter model must be 0 (average) or 1 (switching), got {self.inverter_model}")
        self._p = pack(self.parameters)
        self.x, self.d, self.k = kernel.initial_state(self._p, float(t0))
        compiled.outputs(self.x, self.d, self._p, self.y)

    def step(self, t: float, dt: float, position_command: float, rod_position: float, rod_force: float) -> bool:
        status = compiled.advance(self.x, self.d, self.k, float(t), float(t) + float(dt), float(position_command),
                                  float(rod_position), float(rod_force), self._p, self.inverter_model, self.y)
        return status == 0

    def output(self, name: str) -> float:
        return float(self.y[OUTPUT_INDEX[name]])

    def outputs(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(kernel.Y_NAMES, self.y)}

    @property
    def packed_parameters(self) -> np.ndarray:
        return self._p

    def get_state(self) -> dict:
        """A deep copy of everything that evolves (and the parameters it was packed from)."""
        return {"x": self.x.copy(), "d": self.d.copy(), "k": self.k.copy(), "y": self.y.copy(),
                "p": None if self._p is None else self._p.copy(),
                "parameters": copy.deepcopy(self.parameters), "inverter_model": self.inverter_model}

    def set_state(self, state: dict) -> None:
        self.x = state["x"].copy()
        self.d = state["d"].copy()
        self.k = state["k"].copy()
        self.y = state["y"].copy()
        self._p = None if state["p"] is None else state["p"].copy()
        self.parameters = copy.deepcopy(state["parameters"])
        self.inverter_model = state["inverter_model"]


def simulate(parameters=None, command=None, stop=2.0, step=1e-4, rod_force=0.0, feedback="self",
             inverter_model=INVERTER_AVERAGE, record=("nut_position",)):
    """Run the EMA alone (rod_position = its own nut_position of the last step, as in a
    Gauss-Seidel self-connection) and return (time, {name: array}).

    command: callable t -> position command [m].
    """
    m = EmaModel(parameters, inverter_model)
    m.initialize(0.0)
    n = int(round(stop / step))
    t = np.arange(n + 1) * step
    out = {name: np.empty(n + 1) for name in record}
    for name in record:
        out[name][0] = m.output(name)
    for i in range(n):
        rod = m.output("nut_position") if feedback == "self" else feedback(t[i])
        if not m.step(t[i], step, command(t[i]), rod, rod_force):
            raise FloatingPointError(f"EMA state became non-finite at t = {t[i]}")
        for name in record:
            out[name][i + 1] = m.output(name)
    return t, out
