"""Helpers shared by the linkage tests (physics package, no FMI)."""

import math

# the hand results of these tests are for the mechanism without gravity (the FMU's default has it)
NO_GRAVITY = {"gravity.acceleration": 0.0}
IDEAL = {**NO_GRAVITY, **{f"joint{j}.clearance": 0.0 for j in range(1, 5)}}
CLEAR4 = {**NO_GRAVITY, **{f"joint{j}.clearance": 1e-4 for j in range(1, 5)}}
W2HZ = 2 * math.pi * 2.0
V_AMP = W2HZ * 0.01  # velocity amplitude of the 10 mm, 2 Hz sine


def run(model, t_end, h, nut_velocity, load_torque=0.0, every=1):
    """Step `model` with ZOH inputs nut_velocity(t), load_torque(t); list of (t, outputs)."""
    out = []
    n = int(round(t_end / h))
    for i in range(n):
        t = i * h
        v = nut_velocity(t) if callable(nut_velocity) else nut_velocity
        tau = load_torque(t) if callable(load_torque) else load_torque
        assert model.step(h, v, tau, t_start=t), f"step failed at t={t}"
        if (i + 1) % every == 0:
            out.append(((i + 1) * h, dict(model.outputs(v, tau))))
    return out


def sine_velocity(t):
    """Nut velocity of the 10 mm, 2 Hz sine displacement (its derivative)."""
    return V_AMP * math.cos(W2HZ * t)
