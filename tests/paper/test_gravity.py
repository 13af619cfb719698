"""Gravity in the linkage (added for the paper cases): energy balance and the static J1 load."""

import math

import numpy as np
import pytest

from flapcosim.linkage import dynamics as D
from flapcosim.linkage.model import LinkageModel

RATTLE = {"joint1.clearance": 1e-4, "joint2.clearance": 0.0, "joint3.clearance": 0.0, "joint4.clearance": 0.0,
          "contact.friction_coefficient": 0.0, "drive.damping": 0.0, "load.hinge_stiffness": 6100.0,
          "initial.rod_velocity": 0.05, "solver.rtol": 1e-8, "solver.atol_position": 1e-12,
          "solver.atol_velocity": 1e-8, "contact.restitution": 1.0}


@pytest.mark.parametrize("angle", [-math.pi / 2, math.pi, 0.7])
def test_elastic_rattle_conserves_energy_with_gravity(angle):
    m = LinkageModel({**RATTLE, "gravity.acceleration": 9.81, "gravity.angle": angle})
    e = []
    for _ in range(3000):
        assert m.step(1e-4, 0.0, 0.0)
        if not m.flags.any():  # contact potential is zero then
            e.append(m.energy())
    kinetic0 = 0.5 * 77 * 0.05**2  # about the start's kinetic energy (J); the potential is ~100 J
    assert m.stats[2] > 30  # J1 did rattle
    assert np.ptp(e) < 1e-3 * kinetic0


def test_ema_weight_loads_j1_across_the_axis():
    """At rest, all joints ideal: the J1 reaction across the EMA axis carries the housing and rod weight
    moments about BH1 (the rod's own axis takes no transverse load)."""
    p = {f"joint{j}.clearance": 0.0 for j in range(1, 5)}
    m = LinkageModel({**p, "gravity.acceleration": 9.81, "gravity.angle": math.pi})
    _, aux = m.derivatives(0.0, m.y, (0.0, 0.0))
    psi, s = m.y[D.PSI], m.y[D.S]
    ext = m.G[D.G_D0] + s
    dc = ext - 0.5 * m.G[D.G_ACT]
    moment = (m.p["ema.housing_mass"] * m.p["ema.housing_cg"] + m.p["rod.mass"] * dc) * 9.81 * abs(math.sin(psi))  # g along -x, the axis along y
    fx, fy = aux[3], aux[4]  # force on the J1 journal (the lever pin)
    transverse = abs(-math.sin(psi) * fx + math.cos(psi) * fy)
    assert transverse == pytest.approx(moment / ext, rel=1e-3)
