"""Archard wear in the clearance joints (flapcosim.linkage.wear): the closed form, the worn
geometry's interpolation, bit-exact state, and a joint without wear unchanged (physics, no FMI)."""

import math

import numpy as np
import pytest

from flapcosim.linkage import dynamics as D
from flapcosim.linkage import wear as W
from flapcosim.linkage.contact_force import hertz_stiffness
from flapcosim.linkage.model import LinkageModel

from linkage_helpers import CLEAR4, V_AMP, run, sine_velocity


def _pressed_journal(share, force=800.0, omega=2.0, t_end=1.0, dt=1e-3, a0=0.7):
    """J3 (bearing = ground) with a journal pressed along a0 by a constant normal force (Hertz law,
    its penetration re-solved on the worn clearance at every step) and turned at omega."""
    m = LinkageModel({**CLEAR4, "contact.model": "hertz", "joint3.wear.enabled": True,
                      "joint3.wear.coefficient": 1e-3, "joint3.wear.hardness": 1e9,
                      "joint3.wear.journal_share": share})
    G = m.G
    c0, rb = G[D.G_CL1 + 2], G[D.G_RB]
    rj = rb - c0
    delta = (force / hertz_stiffness(G[D.G_ESTAR], rb, rj)) ** (1.0 / 1.5)

    def contact(t):
        aj = omega * t
        c = c0 + W.profile_at(G, 4, a0) + W.profile_at(G, 5, a0 - aj)
        e = c + delta
        aux = np.zeros(D.AUX_SIZE)
        D._contact(G, 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, e * math.cos(a0), e * math.sin(a0), 0.0, 0.0,
                   omega, aj, 1, 1.0, aux)
        return aux

    # the integrator's trapezoidal rule: each step's start point laid with its half and the half of
    # the step that ended there, the end's contact taken on the profile as it is (integrator.advance)
    n = int(round(t_end / dt))
    aux, owed = contact(0.0), 0.0
    for i in range(n):
        W.deposit(G, D.G_CL1, D.G_RB, D.G_LB, aux, W.AUX_WEAR, owed + 0.5 * dt)
        aux, owed = contact((i + 1) * dt), 0.5 * dt
    W.deposit(G, D.G_CL1, D.G_RB, D.G_LB, aux, W.AUX_WEAR, owed)
    fn = contact(t_end)[W.AUX_WEAR + 2 * W.AUX_WEAR_PER + 2]
    return m, fn, omega * rj * t_end, rj


@pytest.mark.parametrize("share", [0.0, 0.5])
def test_archard_closed_form_pressed_turning_journal(share):
    """Wear volume = k F s / H for a journal pressed with a constant force and turned at a constant
    speed; the bearing's wear sits under the load, the journal's is spread around it."""
    force = 800.0
    m, fn, s, rj = _pressed_journal(share, force)
    assert fn == pytest.approx(force, rel=1e-9)  # the contact law gives the force the test imposes
    out = m.outputs(0.0, 0.0)
    vol = out["joint3.wear.volume"]
    expected = 1e-3 * force * s / 1e9
    assert vol == pytest.approx(expected, rel=0.01)
    b, j = m.profiles[4], m.profiles[5]
    # the output sums the deposits; the profiles hold them: their integral and deepest points agree
    assert W.volume(b, j, m.G[D.G_RB], rj, m.G[D.G_LB]) == pytest.approx(vol, rel=1e-12)
    assert out["joint3.wear.depth_max"] == b.max() + j.max()
    nodes = b.shape[0]
    assert nodes >= 360
    ang = 2 * math.pi * np.arange(nodes) / nodes
    centre = math.atan2(np.sum(b * np.sin(ang)), np.sum(b * np.cos(ang)))
    assert centre == pytest.approx(0.7, abs=0.5 * 2 * math.pi / nodes)  # under the load at a0 = 0.7 rad
    # the bearing's wear spans the contact arc 2 beta, beta from the overlap: cos beta = c / (c + delta)
    worn = np.count_nonzero(b > 0.0) * 2 * math.pi / nodes
    assert 0.02 < worn < 1.5
    if share:
        # the journal turned two radians under the load: worn over that arc plus the contact's
        assert np.count_nonzero(j > 0.0) * 2 * math.pi / nodes > 2.0
        assert W.volume(np.zeros(nodes), j, 7.5e-3, rj, 0.015) == pytest.approx(share * expected, rel=0.01)
    else:
        assert not j.any()


def test_profile_interpolation_is_c1_and_periodic():
    m = LinkageModel({**CLEAR4, "joint1.wear.enabled": True})
    rng = np.random.default_rng(1)
    m.profiles[0] = rng.uniform(0.0, 1e-5, m.profiles.shape[1])
    n = m.profiles.shape[1]
    d = 2 * math.pi / n
    for i in (0, 1, 17, n - 1):
        assert W.profile_at(m.G, 0, i * d) == pytest.approx(m.profiles[0, i], abs=1e-18)
        assert W.profile_at(m.G, 0, i * d + 2 * math.pi) == pytest.approx(m.profiles[0, i], abs=1e-18)
        eps = 1e-9 * d
        left, right = W.profile_at(m.G, 0, i * d - eps), W.profile_at(m.G, 0, i * d + eps)
        assert abs(right - left) < 1e-12
        # slopes from both sides agree (C1)
        sl = (W.profile_at(m.G, 0, i * d - eps) - W.profile_at(m.G, 0, i * d - 1e-4 * d)) / (1e-4 * d)
        sr = (W.profile_at(m.G, 0, i * d + 1e-4 * d) - W.profile_at(m.G, 0, i * d + eps)) / (1e-4 * d)
        assert sl == pytest.approx(sr, rel=1e-2, abs=1e-6)
    # a diverging trial stage's angle reads nothing off the profile (an out-of-bounds read once made
    # a worn run fail at random): NaN, so that the step is rejected
    assert math.isnan(W.profile_at(m.G, 0, 1.2e39)) and math.isnan(W.profile_at(m.G, 0, math.inf))
    assert W.profile_at(m.G, 0, -1e-17) == pytest.approx(m.profiles[0, 0], abs=1e-15)


def _sine_run(params, t_end=0.3, h=1e-4):
    m = LinkageModel({**params, "initial.rod_velocity": V_AMP})
    return m, run(m, t_end, h, sine_velocity)


def test_zero_worn_profile_is_bit_identical_to_no_wear(tmp_path):
    """The worn-geometry path with an unworn profile gives the numbers of a joint without wear."""
    prof = tmp_path / "zero.csv"
    W.write_profile(prof, np.zeros(360), np.zeros(360))
    _, ref = _sine_run(CLEAR4)
    m, worn = _sine_run({**CLEAR4, **{f"joint{j}.wear.profile_file": str(prof) for j in range(1, 5)}})
    assert m.worn == [1, 2, 3, 4]
    for (t1, a), (t2, b) in zip(ref, worn):
        assert t1 == t2
        assert [a[k] for k in a] == [b[k] for k in a]


def test_wear_state_save_restore_bit_exact_and_profile_file_round_trip(tmp_path):
    wear = {f"joint{j}.wear.{q}": v for j in range(1, 5) for q, v in (("enabled", True), ("coefficient", 0.05))}
    m, _ = _sine_run({**CLEAR4, **wear}, t_end=0.1)
    state = m.get_state()
    run_a = [m.step(1e-4, sine_velocity(0.1 + i * 1e-4), 0.0) for i in range(800)]
    prof_a, y_a = m.profiles.copy(), m.y.copy()
    assert all(run_a) and prof_a.max() > 0.0
    m.set_state(state)
    for i in range(800):
        m.step(1e-4, sine_velocity(0.1 + i * 1e-4), 0.0)
    assert np.array_equal(prof_a, m.profiles) and np.array_equal(y_a, m.y)
    # a profile written and read back is the same, bit for bit
    params = {**CLEAR4, **wear}
    for j in range(1, 5):
        params[f"joint{j}.wear.profile_output"] = str(tmp_path / f"j{j}.csv")
    m2 = LinkageModel(params)
    m2.profiles[:] = prof_a
    assert len(m2.write_profiles()) == 4
    m3 = LinkageModel({**CLEAR4, **{f"joint{j}.wear.profile_file": str(tmp_path / f"j{j}.csv") for j in range(1, 5)}})
    assert np.array_equal(m3.profiles, prof_a)
    out = m3.outputs(0.0, 0.0)
    assert out["joint1.wear.volume"] > 0.0 and out["joint1.wear.depth_max"] == prof_a[0].max() + prof_a[1].max()


def test_bad_wear_input_names_the_parameter(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("angle,bearing_depth,journal_depth\n0,1e-6\n")
    with pytest.raises(ValueError, match="joint2.wear.profile_file"):
        LinkageModel({**CLEAR4, "joint2.wear.profile_file": str(bad)})
    with pytest.raises(ValueError, match="joint1.wear: wear needs a clearance"):
        LinkageModel({"joint1.clearance": 0.0, "joint1.wear.enabled": True})
    with pytest.raises(ValueError, match="joint3.wear.profile_file: cannot read"):
        LinkageModel({**CLEAR4, "joint3.wear.profile_file": str(tmp_path / "missing.csv")})


@pytest.mark.parametrize("bad_input", [math.nan, 1e30])
def test_a_failed_step_leaves_the_worn_profiles_as_they_were(bad_input):
    """A macro step lays its wear on the profiles only when it is committed (integrator.advance_or_keep):
    one that fails leaves them as they were, with the rest of the state."""
    wear = {f"joint{j}.wear.{q}": v for j in range(1, 5) for q, v in (("enabled", True), ("coefficient", 0.05))}
    m, _ = _sine_run({**CLEAR4, **wear, "joint2.wear.journal_share": 0.5}, t_end=0.05)
    before, y = m.profiles.copy(), m.y.copy()
    assert before[0].max() > 0.0 and before[3].max() > 0.0
    assert not m.step(1e-3, bad_input, 0.0)
    assert np.array_equal(m.profiles, before) and np.array_equal(m.y, y)
    assert all(m.step(1e-4, sine_velocity(0.05 + i * 1e-4), 0.0) for i in range(10))  # and it goes on wearing
    assert (m.profiles >= before).all() and (m.profiles > before).any()


def test_the_noted_contact_points_are_laid_as_deposited_one_by_one():
    """A macro step's contact points, noted in a buffer that grows past its first size, wear the
    profiles as depositing each point in turn does (wear.note_point, wear.lay_points)."""
    params = {**CLEAR4, "joint2.wear.journal_share": 0.5,
              **{f"joint{j}.wear.{q}": v for j in range(1, 5) for q, v in (("enabled", True), ("coefficient", 0.05))}}
    a, b = LinkageModel(params), LinkageModel(params)
    rng = np.random.default_rng(3)
    buf, k = np.empty(8 * W.WEAR_POINT), 0
    for _ in range(40):  # five times the buffer's first room
        aux = np.zeros(D.AUX_SIZE)
        for j in range(4):
            w = W.AUX_WEAR + j * W.AUX_WEAR_PER
            aux[w:w + 5] = [rng.uniform(-7, 7), rng.uniform(-7, 7), rng.uniform(0, 500), rng.uniform(0, 0.1),
                            rng.uniform(0.9, 1.0)]
        dt = rng.uniform(1e-7, 1e-4)
        buf = W.note_point(buf, k, aux, dt)
        k += 1
        W.deposit(a.G, D.G_CL1, D.G_RB, D.G_LB, aux, W.AUX_WEAR, dt)
    W.lay_points(b.G, D.G_CL1, D.G_RB, D.G_LB, buf, k)
    assert buf.shape[0] >= 40 * W.WEAR_POINT
    assert a.profiles.max() > 0.0 and a.profiles[3].max() > 0.0  # J2's journal wears too
    assert np.array_equal(b.profiles, a.profiles)  # each row takes the same deposits in the same order
