"""Ideal mechanism: closed-form kinematics, transmission arm, statics under 500 N.m."""

import math

import numpy as np
import pytest

from flapcosim.linkage import dynamics as D
from flapcosim.linkage.geometry import shaft_angle_from_rod, transmission_arm
from flapcosim.linkage.model import LinkageModel



def _cross2(a, b):
    return float(a[0] * b[1] - a[1] * b[0])


from linkage_helpers import CLEAR4, IDEAL, V_AMP, run, sine_velocity


def test_shaft_angle_follows_closed_form():
    m = LinkageModel({**IDEAL, "initial.rod_velocity": V_AMP})
    res = run(m, 0.5, 1e-3, sine_velocity)
    err = [abs(o["shaft_angle"] - shaft_angle_from_rod(m.geom, o["rod_position"])) for _, o in res]
    amp = max(abs(o["shaft_angle"]) for _, o in res)
    assert amp == pytest.approx(0.01 / 0.1144, rel=0.01)  # about 5 deg for the 10 mm stroke
    assert max(err) < 1e-5  # constraint drift (Baumgarte) below 10 microradians


def test_transmission_arm_mid_stroke():
    m = LinkageModel({**IDEAL, "initial.rod_velocity": V_AMP})
    assert transmission_arm(m.geom, 0.0) == pytest.approx(0.1144, rel=1e-3)
    res = run(m, 0.02, 1e-4, sine_velocity)  # near mid-stroke at full speed
    t, o = res[-1]
    assert o["rod_position"] / o["shaft_angle"] == pytest.approx(0.1144, rel=5e-3)


@pytest.mark.parametrize("clearances", [IDEAL, CLEAR4], ids=["ideal", "clearance4"])
def test_statics_500Nm(clearances):
    """Slow rod motion against -500 N.m: rod force = 500 / local arm; every body in equilibrium."""
    m = LinkageModel({**clearances, "contact.onset_velocity_floor": 1e-2})
    v = 2e-3
    res = run(m, 0.6, 1e-3, lambda t: 0.0 if t < 0.2 else v, -500.0)
    g = m.geom
    checked = 0
    for t, o in res:
        if t < 0.3:
            continue
        arm = transmission_arm(g, o["rod_position"])
        assert o["rod_force"] == pytest.approx(500.0 / arm, rel=0.01)
        checked += 1
    assert checked > 100
    # action = reaction: with the forces on the journals (aux vector), every body obeys
    # Newton-Euler exactly (inertia included), and is quasi-static (inertia small)
    dx, aux = m.derivatives(m.t, m.y, (v, -500.0))
    F = [np.array(aux[j * D.AUX_PER_JOINT + 3: j * D.AUX_PER_JOINT + 5]) for j in range(4)]
    n, G = m.n, m.G
    q, acc = m.y[:n], dx[n:2 * n]
    scale = 500.0 / 0.1
    # auxiliary rod: forces on it at J2 (-F2) and J4 (-F4) = its momentum rate
    aA, aB = acc[D.XA:D.YA + 1], acc[D.XB:D.YB + 1]
    mom_rate = (G[D.G_MAA] + G[D.G_MAB]) * aA + (G[D.G_MAB] + G[D.G_MBB]) * aB
    assert np.linalg.norm(-F[1] - F[3] - mom_rate) < 1e-9 * scale
    assert np.linalg.norm(F[1] + F[3]) < 2e-3 * scale
    # auxiliary lever (CG at J3): J1 + J2 + J3 forces; moments about J3 (contact-point lever arms
    # and friction moments are below 1e-3 of the arms for clearance joints)
    a3 = acc[D.X3:D.Y3 + 1]
    assert np.linalg.norm(F[0] + F[1] + F[2] - G[D.G_M3] * a3) < 1e-9 * scale
    phi, gam = q[D.PHI], g.gamma
    r1 = np.array([g.a * math.cos(phi - gam), g.a * math.sin(phi - gam)])
    r2 = np.array([g.b * math.cos(phi), g.b * math.sin(phi)])
    assert abs(_cross2(r1, F[0]) + _cross2(r2, F[1]) - G[D.G_I3] * acc[D.PHI]) < 2e-3 * 500.0
    # shaft: moment of the J4 force about the shaft axis balances the load (quasi-static)
    th = q[9 + m.k]
    r4 = np.array([g.c * math.cos(th), g.c * math.sin(th)])
    assert _cross2(r4, F[3]) == pytest.approx(500.0, rel=2e-3)
    # actuating rod: drive force balances the J1 force along the EMA axis
    u = np.array([math.cos(q[D.PSI]), math.sin(q[D.PSI])])
    assert u @ F[0] == pytest.approx(o["rod_force"], rel=2e-3)
