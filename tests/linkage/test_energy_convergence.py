"""Energy balance over impacts; clearance -> 0 and stiff flexible rod -> the ideal/rigid limits."""

import math

import numpy as np
import pytest

from flapcosim.linkage.integrator import ST_ONSETS
from flapcosim.linkage.model import LinkageModel

from linkage_helpers import IDEAL, NO_GRAVITY, V_AMP, run, sine_velocity

RATTLE = {  # J1 rattles; hinge spring keeps the linkage oscillating, drive spring holds the rod
    **NO_GRAVITY, "joint1.clearance": 1e-4, "joint2.clearance": 0.0, "joint3.clearance": 0.0, "joint4.clearance": 0.0,
    "contact.friction_coefficient": 0.0, "drive.damping": 0.0, "load.hinge_stiffness": 6100.0,
    "initial.rod_velocity": 0.05, "solver.rtol": 1e-8, "solver.atol_position": 1e-12,
    "solver.atol_velocity": 1e-8,
}


def _energies(m, t_end, h=1e-4):
    """Energy sampled whenever no joint is in contact (the contact potential is then zero)."""
    e = []
    for _ in range(int(round(t_end / h))):
        assert m.step(h, 0.0, 0.0)
        if not m.flags.any():
            e.append(m.energy())
    return np.array(e)


def test_elastic_impacts_conserve_energy():
    m = LinkageModel({**RATTLE, "contact.restitution": 1.0})
    e = _energies(m, 0.6)
    assert m.stats[ST_ONSETS] >= 100
    assert np.ptp(e) / e[0] < 1e-3


def test_inelastic_impacts_only_dissipate():
    m = LinkageModel({**RATTLE, "contact.restitution": 0.46})
    e = _energies(m, 0.3)
    assert m.stats[ST_ONSETS] >= 20
    assert np.max(np.diff(e)) < 1e-6 * e[0]  # never gains more than integration noise
    assert e[-1] < 0.2 * e[0]


def _speed(params, t_end=0.15, h=1e-4):
    m = LinkageModel({**params, "initial.rod_velocity": V_AMP})
    return np.array([o["shaft_speed"] for _, o in run(m, t_end, h, sine_velocity)])


def test_clearance_to_zero_converges_to_ideal_joint():
    ref = _speed(IDEAL)
    errs = []
    for c in (1e-4, 1e-5, 1e-6):
        w = _speed({**IDEAL, "joint1.clearance": c})
        errs.append(np.sqrt(np.mean((w - ref) ** 2)) / np.sqrt(np.mean(ref**2)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 2e-3


def test_stiff_flexible_rod_converges_to_rigid():
    ref = _speed({**IDEAL, "joint1.clearance": 1e-4})
    errs = []
    for scale in (1.0, 100.0):
        w = _speed({**IDEAL, "joint1.clearance": 1e-4, "aux_rod.flexible": True,
                    "aux_rod.modulus": 206e9 * scale}, t_end=0.05)
        errs.append(np.sqrt(np.mean((w - ref[: len(w)]) ** 2)) / np.sqrt(np.mean(ref[: len(w)] ** 2)))
    assert errs[1] < errs[0]
    assert errs[1] < 1e-3


def test_beam_modes_match_pinned_pinned_theory():
    m = LinkageModel({"aux_rod.flexible": True, "aux_rod.modes": 3})
    L, d, E, mass = 0.35, 0.02, 206e9, 0.86
    ei = E * math.pi * d**4 / 64
    for i, w in enumerate(m.beam.omega, start=1):
        theory = (i * math.pi / L) ** 2 * math.sqrt(ei / (mass / L))
        assert w == pytest.approx(theory, rel=1e-3)
    assert m.beam.k_axial == pytest.approx(E * math.pi * d**2 / 4 / L, rel=1e-12)
    # rigid-motion mass of the ends: isotropic m/6 [[2, 1], [1, 2]]
    assert m.beam.m_bb[1, 1] == pytest.approx(mass / 3, rel=1e-12)
    assert m.beam.m_bb[0, 2] == pytest.approx(mass / 6, rel=1e-12)
