"""The EMA's heating over a long duty, cycle-averaged: the multi-scale loop of flapcosim.life.multiscale
with the thermal network's node temperatures as its slow states.

An update runs a representative cycle with the full model from the current temperatures (cycles.py),
takes its mean node losses, and solves the thermal network exactly (thermal.solve, constant losses)
for as many cycles as keep the winding and magnet temperatures within `max_step` of where the cycle
ran - the temperatures that set R(T) and the flux.  The rate handed to the loop is that exact change
per cycle, so the loop's forward step in the cycle count lands on the exact solution.
"""

from __future__ import annotations

import math

import numpy as np

from ..ema import thermal
from ..ema.parameters import P_TAMB
from ..life.multiscale import History, Loop, Sample, advance_all
from .cycles import NODE_LOSSES, ema_parameters, run_cycle

WATCHED = (0, 2)  # winding and rotor (magnet) nodes: R(T) and the flux


class HeatingModel:
    def __init__(self, heating, instance: str):
        self.h, self.instance = heating, instance
        self.case = heating.case
        self.p = ema_parameters(self.case.data, instance)
        self.t_amb = float(self.p[P_TAMB])
        self.planned = math.nan
        self.curve: list[tuple[float, np.ndarray]] = []  # (time, node temperatures), exact between updates
        self.simulated_cycles = 0
        self.wall = 0.0

    @property
    def total_cycles(self) -> float:
        return self.h.duration / self.case.period

    def initial_states(self) -> dict[str, np.ndarray]:
        rises = [self.case.data["fmus"][self.instance].get("parameters", {}).get(f"thermal.initial_rise.{n}", 0.0)
                 for n in thermal.NODES]
        return {"temperature": self.t_amb + np.array(rises, dtype=float)}

    def plan(self, temps: np.ndarray, losses: np.ndarray, remaining: float) -> float:
        """The cycles (<= remaining) after which a watched temperature has moved max_step."""
        per = self.case.period

        def moved(n):
            t = thermal.solve(self.p, temps, losses, n * per)
            return float(np.max(np.abs(t[list(WATCHED)] - temps[list(WATCHED)])))

        if moved(remaining) <= self.h.max_step:
            return remaining
        lo, hi = 0.0, remaining  # moved(lo) < step <= moved(hi); the first crossing, by bisection
        # a coarse scan first: the response need not be monotonic in every node
        grid = np.geomspace(max(remaining * 1e-6, 1e-3), remaining, 60)
        for n in grid:
            if moved(n) > self.h.max_step:
                hi = n
                break
            lo = n
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if moved(mid) <= self.h.max_step else (lo, mid)
        return max(lo, 1.0)  # at least a cycle: the averaging's own resolution

    def sample(self, loop: Loop) -> Sample:
        temps = loop.states["temperature"]
        cyc = run_cycle(self.case, self.instance, temps, self.t_amb)
        self.simulated_cycles += self.case.warmup + 1
        self.wall += cyc["wall"]
        remaining = loop.total_cycles - loop.history.cycles
        losses = cyc["losses"]
        n = self.plan(temps, losses, remaining) if remaining > 0 else 0.0
        self.planned = n
        t0 = loop.history.cycles * self.case.period
        if n > 0:
            for s in np.linspace(0.0, n * self.case.period, 41)[:-1]:
                self.curve.append((t0 + s, thermal.solve(self.p, temps, losses, s)))
            rate = (thermal.solve(self.p, temps, losses, n * self.case.period) - temps) / n
        else:
            self.curve.append((t0, temps.copy()))
            rate = np.zeros_like(temps)
        indices = {f"loss.{k}": float(v) for k, v in zip(NODE_LOSSES, losses)}
        indices["loss.inverter"] = cyc["energy"]["inverter"] / cyc["span"]
        indices.update({f"cycle_energy.{k}": v for k, v in cyc["energy"].items()})
        return Sample({"temperature": rate}, indices)

    # multiscale.Model
    def observe(self, states, sample: Sample) -> dict[str, float]:
        t = states["temperature"]
        obs = {f"temperature.{n}": float(v) for n, v in zip(thermal.NODES, t)}
        return {**obs, **sample.indices}

    def allowed_cycles(self, states, rates) -> float:
        return self.planned


def run_heating(heating, instance: str, on_update=None) -> tuple[HeatingModel, Loop]:
    model = HeatingModel(heating, instance)
    loop = Loop(model, model.initial_states(), model.total_cycles, {}, History())
    advance_all([loop], lambda loops: [model.sample(lp) for lp in loops], on_update)
    return model, loop
