"""Trajectories of the two physics models through their compiled entry points.

Run once with the source tree's packages (numba's JIT) and once, in a child process, with the
packages extracted from the FMUs (the kernels compiled ahead of time), by
test_ahead_of_time.py.  The linkage runs loaded, with clearance in every joint, so that contact
onsets, rejected steps and the stiff (Rosenbrock) method all happen; the EMA runs both inverter
models.
"""

import math

import numpy as np

STEP = 1e-4


def linkage(model_cls, flexible: bool, steps: int) -> dict:
    m = model_cls({"aux_rod.flexible": flexible, "load.hinge_stiffness": 6.1e3})
    ys, outs = [], []
    for n in range(steps):
        v = 0.126 * math.cos(2 * math.pi * 4.0 * n * STEP)
        torque = -2000.0 * min(n * STEP / 0.05, 1.0)
        assert m.step(STEP, v, torque)
        ys.append(m.y.copy())
        outs.append(m.output_values(v, torque))
    dx, aux = m.derivatives(m.t, m.y, (0.05, -2000.0))
    return {"y": np.array(ys), "outputs": np.array(outs), "stats": m.stats.copy(), "dx": dx, "aux": aux}


def ema(model_cls, inverter_model: int, steps: int) -> dict:
    m = model_cls(inverter_model=inverter_model)
    m.initialize(0.0)
    ys = []
    for n in range(steps):
        t = n * STEP
        cmd = 0.005 * math.sin(2 * math.pi * 2.0 * t)
        rod = m.output("nut_position")
        assert m.step(t, STEP, cmd, rod, -2.0e6 * rod)
        ys.append(m.y.copy())
    return {"y": np.array(ys), "k": m.k.copy(), "x": m.x.copy(), "d": m.d.copy()}


def all_trajectories(linkage_cls, ema_cls) -> dict:
    out = {}
    for flexible, steps in ((False, 2000), (True, 300)):
        for key, value in linkage(linkage_cls, flexible, steps).items():
            out[f"linkage_flexible{int(flexible)}_{key}"] = value
    for mode in (0, 1):
        for key, value in ema(ema_cls, mode, 400).items():
            out[f"ema_inverter{mode}_{key}"] = value
    return out
