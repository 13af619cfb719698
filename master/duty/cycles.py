"""One representative cycle with the full model: the EMA's energies over it, from a co-simulation.

The case's scenario runs for `warmup` + 1 periods with the EMA's thermal network starting at the
given node temperatures; the last period's increments of the EMA's `energy.*` outputs are the cycle's
energies (`stored`: the change of its magnetic, kinetic and spring energy), divided by the period its
mean losses.
"""

from __future__ import annotations

import copy

import numpy as np

from ..cosim.errors import InputError
from ..cosim.runner import run_scenario
from ..cosim.scenario import check
from ..ema import thermal
from ..ema.parameters import DEFAULTS, pack
from ..ema.power import ENERGY_NAMES

RISES = tuple(f"thermal.initial_rise.{n}" for n in thermal.NODES)
TEMPERATURES = ("temperature.winding", "temperature.stator", "temperature.magnet", "temperature.housing")
# the node each loss heats (thermal.py): copper -> winding, iron -> stator, friction -> rotor, damping -> housing
NODE_LOSSES = ("copper", "iron", "friction", "damping")


def ema_parameters(data: dict, instance: str) -> np.ndarray:
    """The EMA's packed parameters in a scenario's data (defaults + its values)."""
    values = dict(DEFAULTS)
    values.update((data["fmus"][instance].get("parameters") or {}))
    try:
        return pack({k: float(v) for k, v in values.items() if k in DEFAULTS})
    except ValueError as e:
        raise InputError(f"instance '{instance}': {e}") from None


def run_cycle(case, instance: str, temperatures: np.ndarray, t_ambient: float) -> dict:
    """Run the case from the node temperatures; {"energy": {name: J over the last period},
    "losses": node losses [W] (NODE_LOSSES order), "temperatures_end": [K], "wall": s}."""
    data = copy.deepcopy(case.data)
    par = data["fmus"][instance].setdefault("parameters", {})
    for name, t in zip(RISES, temperatures):
        par[name] = float(t - t_ambient)
    exp = data.setdefault("experiment", {})
    start = float(exp.get("start", 0.0))
    exp["stop"] = start + (case.warmup + 1) * case.period
    names = ([f"{instance}.energy.{n}" for n in ENERGY_NAMES + ("stored",)]
             + [f"{instance}.{n}" for n in TEMPERATURES])
    outs = data.setdefault("outputs", {})
    outs["variables"] = list(dict.fromkeys(list(outs.get("variables") or []) + names))
    sc = check(data, case.scenario)
    res = run_scenario(sc)
    if res.status != "ok":
        raise RuntimeError(f"{case.name}: the cycle's run {res.status} at t = {res.failed_at}: {res.message}")
    t = res["time"]
    t_a = start + case.warmup * case.period
    i0 = int(np.argmin(np.abs(t - t_a)))
    if abs(t[i0] - t_a) > 1e-6 * case.period:
        raise RuntimeError(f"{case.name}: no output point at t = {t_a} (output interval must divide the period)")
    energy = {n: float(res[f"{instance}.energy.{n}"][-1] - res[f"{instance}.energy.{n}"][i0])
              for n in ENERGY_NAMES + ("stored",)}
    span = float(t[-1] - t[i0])
    losses = np.array([energy[n] / span for n in NODE_LOSSES])
    t_end = np.array([float(res[f"{instance}.{n}"][-1]) for n in TEMPERATURES])
    return {"energy": energy, "losses": losses, "temperatures_end": t_end, "wall": res.wall_time, "span": span}
