"""The integrator's switch to its stiff (Rosenbrock) method in loaded persistent contact.

A 500 N.m load presses all four clearance joints into contact: Dormand-Prince alone is held to
steps of about 1e-6 s by stability.  The switching integrator must give the same trajectory
within the same tolerance (checked against a tight Dormand-Prince reference), converge as the
tolerance shrinks, cost far fewer evaluations, and leave runs that never turn stiff untouched.
"""

import math

import numpy as np
import pytest

from flapcosim.linkage.integrator import ST_EVALS, ST_STIFF_STEPS
from flapcosim.linkage.model import LinkageModel

V, W = 2 * math.pi * 2 * 0.01, 2 * math.pi * 2
H = 1e-4
BASE = {"gravity.acceleration": 9.80665, "gravity.angle": math.pi}
LOADED = {**BASE, "load.constant_torque": -500.0, **{f"joint{j}.clearance": 3.9e-5 for j in range(1, 5)}}
TIGHT = {"solver.rtol": 1e-9, "solver.atol_position": 1e-12, "solver.atol_velocity": 1e-8}
FINE = {"solver.rtol": 1e-6, "solver.atol_position": 1e-10, "solver.atol_velocity": 1e-6}


def run(params, T):
    m = LinkageModel(params)
    rows = []
    for i in range(int(round(T / H))):
        t = i * H
        assert m.step(H, V * math.sin(W * t), 0.0, t_start=t)
        o = m.output_values(V * math.sin(W * (t + H)), 0.0)
        rows.append((o[2], o[3]))  # shaft angle, shaft speed
    return np.array(rows), m


def error(a, ref):
    return np.max(np.abs(a - ref), axis=0) / np.max(np.abs(ref), axis=0)


@pytest.fixture(scope="module")
def loaded_runs():
    T = 0.1
    ref, _ = run({**LOADED, **TIGHT, "solver.stiff_switching": False}, T)
    explicit, m_explicit = run({**LOADED, "solver.stiff_switching": False}, T)
    switching, m_switching = run(LOADED, T)
    fine, _ = run({**LOADED, **FINE}, T)
    return ref, (explicit, m_explicit), (switching, m_switching), fine


def test_switching_matches_the_explicit_accuracy_at_a_fraction_of_the_cost(loaded_runs):
    ref, (explicit, m_e), (switching, m_s), _ = loaded_runs
    e_explicit, e_switching = error(explicit, ref), error(switching, ref)
    # the same tolerance gives an error of the same size (angle and speed)
    assert np.all(e_switching < 3 * e_explicit + 1e-7), (e_switching, e_explicit)
    assert m_s.stats[ST_STIFF_STEPS] > 0.5 * (0.1 / H)  # it did switch, and stayed
    assert m_e.stats[ST_EVALS] > 5 * m_s.stats[ST_EVALS]


def test_switching_converges_with_the_tolerance(loaded_runs):
    ref, _, (switching, _), fine = loaded_runs
    assert np.all(error(fine, ref) < error(switching, ref))


def test_a_run_that_never_turns_stiff_is_plain_dormand_prince():
    params = {**BASE, **{f"joint{j}.clearance": 0.0 for j in range(2, 5)}}
    a, m_a = run(params, 0.05)
    b, m_b = run({**params, "solver.stiff_switching": False}, 0.05)
    assert m_a.stats[ST_STIFF_STEPS] == 0
    assert np.array_equal(a, b)


def test_state_restore_in_the_stiff_method_is_bit_exact():
    m = LinkageModel(LOADED)
    for i in range(300):
        assert m.step(H, V * math.sin(W * i * H), 0.0, t_start=i * H)
    assert m.mode[0] == 1  # in the Rosenbrock method now
    saved = m.get_state()
    first = []
    for i in range(300, 400):
        assert m.step(H, V * math.sin(W * i * H), 0.0, t_start=i * H)
        first.append(m.y.copy())
    m.set_state(saved)
    for i, y in zip(range(300, 400), first):
        assert m.step(H, V * math.sin(W * i * H), 0.0, t_start=i * H)
        assert np.array_equal(m.y, y)
