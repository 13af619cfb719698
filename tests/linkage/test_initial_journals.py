"""Initial journal positions inside the clearances (jointN.initial_eccentricity / initial_direction)."""

import math

import numpy as np
import pytest

from flapcosim.linkage import dynamics as D
from flapcosim.linkage.model import LinkageModel

from linkage_helpers import CLEAR4, NO_GRAVITY

FRACTIONS = (0.3, 0.6, 0.9, 1.0)
DIRECTIONS = (0.4, -2.0, 2.9, -0.7)


def _offsets(**over):
    p = dict(CLEAR4, **over)
    for j, (f, b) in enumerate(zip(FRACTIONS, DIRECTIONS), start=1):
        p[f"joint{j}.initial_eccentricity"], p[f"joint{j}.initial_direction"] = f, b
    return p


def _journal_vectors(m: LinkageModel) -> list[np.ndarray]:
    """journal - bearing of J1..J4 from the coordinates, as dynamics.py places the bodies."""
    g, q = m.geom, m.y[:m.n]
    c3 = np.array([q[D.X3], q[D.Y3]])
    pe = np.array(g.p1) + (g.d0 + q[D.S]) * np.array([math.cos(q[D.PSI]), math.sin(q[D.PSI])])
    p1 = c3 + g.a * np.array([math.cos(q[D.PHI] - g.gamma), math.sin(q[D.PHI] - g.gamma)])
    p2 = c3 + g.b * np.array([math.cos(q[D.PHI]), math.sin(q[D.PHI])])
    th = q[9 + m.k]
    p4 = np.array(g.o4) + g.c * np.array([math.cos(th), math.sin(th)])
    return [p1 - pe, p2 - q[D.XA:D.YA + 1], c3, p4 - q[D.XB:D.YB + 1]]


@pytest.mark.parametrize("flexible", [False, True])
def test_journals_start_where_asked(flexible):
    m = LinkageModel(_offsets(**{"aux_rod.flexible": flexible}))
    out = m.outputs(0.0, 0.0)
    q = m.y[:m.n]
    for j, (vec, f, b) in enumerate(zip(_journal_vectors(m), FRACTIONS, DIRECTIONS), start=1):
        assert np.hypot(*vec) == pytest.approx(f * 1e-4, rel=1e-6, abs=1e-12)
        assert math.atan2(vec[1], vec[0]) == pytest.approx(b, abs=1e-5)
        assert out[f"joint{j}.eccentricity"] == pytest.approx(f * 1e-4, rel=1e-6)
        assert out[f"joint{j}.contact_force"] == 0.0  # inside or just touching: no force yet
    # the mechanism is closed: rod extension and drive spring as centred, auxiliary rod at its length
    assert q[D.S] == LinkageModel(CLEAR4).y[D.S]
    assert math.hypot(q[D.XB] - q[D.XA], q[D.YB] - q[D.YA]) == pytest.approx(m.geom.rod_len, rel=1e-12)
    assert abs(out["rod_force"]) < 1e-3


def test_centred_default_is_unchanged():
    """Fraction 0 in any direction is the centred start, bit for bit."""
    base = LinkageModel(CLEAR4)
    zero = LinkageModel({**CLEAR4, **{f"joint{j}.initial_direction": 1.0 for j in range(1, 5)}})
    assert np.array_equal(base.y, zero.y)
    # an ideal joint ignores its offset
    ideal = {**NO_GRAVITY, **{f"joint{j}.clearance": 0.0 for j in range(1, 5)}}
    assert np.array_equal(LinkageModel({**ideal, "joint1.initial_eccentricity": 1.0}).y, LinkageModel(ideal).y)


def test_offset_mechanism_at_rest_stays_at_rest():
    """Without gravity and drive, journals placed inside their clearances feel no force and stay."""
    p = _offsets()
    p["joint4.initial_eccentricity"] = 0.5  # strictly inside everywhere
    m = LinkageModel(p)
    y0, e0 = m.y.copy(), m.energy()
    for i in range(200):
        assert m.step(1e-4, 0.0, 0.0, t_start=i * 1e-4)
    out = m.outputs(0.0, 0.0)
    assert all(out[f"joint{j}.contact_force"] == 0.0 for j in range(1, 5))
    assert np.max(np.abs(m.y[m.n:2 * m.n])) < 1e-9
    assert np.max(np.abs(m.y[:m.n] - y0[:m.n])) < 1e-12
    assert m.energy() == pytest.approx(e0, abs=1e-12)


def _first_hit(fraction):
    """J3 alone clear (1e-4 m), its journal placed on the +x side (gravity is along -x by default), no
    drive damper: (energy at the start, energies before the first contact, time of it, final energy)."""
    p = {"joint1.clearance": 0.0, "joint2.clearance": 0.0, "joint4.clearance": 0.0, "joint3.clearance": 1e-4,
         "joint3.initial_eccentricity": fraction, "joint3.initial_direction": 0.0, "drive.damping": 0.0}
    m = LinkageModel(p)
    e0, free, t_hit, h = m.energy(), [], None, 1e-5
    for i in range(600):
        assert m.step(h, 0.0, 0.0, t_start=i * h)
        out = m.outputs(0.0, 0.0)
        if t_hit is None and (out["joint3.contact_force"] > 0.0 or out["joint3.penetration"] > 0.0):
            t_hit = (i + 1) * h
        elif t_hit is None:
            free.append(m.energy())
    return e0, free, t_hit, m.energy()


def test_journal_released_under_gravity_flies_then_hits():
    """The journal flies inside its clearance conserving energy (no damper, no contact), then hits the
    bearing, which dissipates (restitution 0.46); placed elsewhere, it hits at another time."""
    scale = 1e-4 * 9.80665 * 1.6  # [J]: the lever's weight over one clearance
    e0, free, t_hit, e_end = _first_hit(0.9)
    assert t_hit is not None and len(free) > 50
    assert max(abs(e - e0) for e in free) < 1e-3 * scale
    assert e_end < e0 - 1e-2 * scale
    t_centred = _first_hit(0.0)[2]
    assert t_centred is not None and abs(t_centred - t_hit) > 1e-4
