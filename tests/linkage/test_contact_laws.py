"""Contact laws against hand computation (sheet 5.2 magnitudes) and Ambrosio's friction bands."""

import math

import pytest

from flapcosim.linkage.contact_force import (
    FLORES, HERTZ, LANKARANI_NIKRAVESH, WAN2024, effective_modulus, normal_force, tangential_force,
)

E_STAR = 1.0 / (2 * (1 - 0.3**2) / 206e9)  # steel/steel, by hand: 113.2 GPa
L, RB = 0.015, 7.5e-3


def test_effective_modulus_steel():
    assert effective_modulus(206e9, 0.3, 206e9, 0.3) == pytest.approx(113.19e9, rel=1e-3)


@pytest.mark.parametrize(
    "clearance, delta, sheet_force",
    [(1e-4, 1e-6, 188.0), (1e-4, 5e-6, 2060.0), (1e-4, 10e-6, 5700.0),
     (0.0395e-3, 1e-6, 296.0), (0.0395e-3, 5e-6, 3160.0), (0.0395e-3, 10e-6, 8500.0)],
)
def test_wan2024_elastic_part(clearance, delta, sheet_force):
    hand = math.pi / 2 * L * E_STAR * delta**1.5 / math.sqrt(2 * (clearance + delta))
    f = normal_force(WAN2024, delta, 0.0, 1.0, clearance, RB, RB - clearance, L, E_STAR, 0.46, 1.5)
    assert f == pytest.approx(hand, rel=1e-12)
    assert f == pytest.approx(sheet_force, rel=0.02)  # the sheet's table is rounded


def test_wan2024_damping_factor_and_zero_outside():
    chi = (1 - 0.46**2) / 0.46  # 1.714
    el = normal_force(WAN2024, 5e-6, 0.0, 0.1, 1e-4, RB, RB - 1e-4, L, E_STAR, 0.46, 1.5)
    for rate in (0.1, 0.05, -0.02):
        f = normal_force(WAN2024, 5e-6, rate, 0.1, 1e-4, RB, RB - 1e-4, L, E_STAR, 0.46, 1.5)
        assert f == pytest.approx(el * (1 + chi * rate / 0.1), rel=1e-12)
    # restitution phase fast enough to pull: clamped at zero
    assert normal_force(WAN2024, 5e-6, -0.2, 0.1, 1e-4, RB, RB - 1e-4, L, E_STAR, 0.46, 1.5) == 0.0
    for d in (0.0, -1e-9, -1e-4):
        assert normal_force(WAN2024, d, 1.0, 0.1, 1e-4, RB, RB - 1e-4, L, E_STAR, 0.46, 1.5) == 0.0


def test_point_contact_laws():
    rj = RB - 1e-4
    k = 4 / 3 * E_STAR * math.sqrt(RB * rj / (RB - rj))
    d, rate, rate0, cr = 2e-6, 0.03, 0.1, 0.46
    base = k * d**1.5
    assert normal_force(HERTZ, d, rate, rate0, 1e-4, RB, rj, L, E_STAR, cr, 1.5) == pytest.approx(base, rel=1e-12)
    ln = base * (1 + 0.75 * (1 - cr**2) * rate / rate0)
    assert normal_force(LANKARANI_NIKRAVESH, d, rate, rate0, 1e-4, RB, rj, L, E_STAR, cr, 1.5) == pytest.approx(ln, rel=1e-12)
    fl = base * (1 + 8 * (1 - cr) / (5 * cr) * rate / rate0)
    assert normal_force(FLORES, d, rate, rate0, 1e-4, RB, rj, L, E_STAR, cr, 1.5) == pytest.approx(fl, rel=1e-12)


def test_ambrosio_three_bands():
    cf, v0, v1, fn = 0.01, 1e-4, 1e-3, 1000.0
    # band 1: |vt| <= v0: no friction
    assert tangential_force(fn, 0.5e-4, cf, v0, v1) == 0.0
    assert tangential_force(fn, -1e-4, cf, v0, v1) == 0.0
    # band 2: linear ramp
    vt = 5.5e-4
    assert tangential_force(fn, vt, cf, v0, v1) == pytest.approx(-cf * fn * (vt - v0) / (v1 - v0), rel=1e-12)
    assert tangential_force(fn, -vt, cf, v0, v1) == pytest.approx(cf * fn * 0.5, rel=1e-12)
    # band 3: full Coulomb, opposing the slip
    assert tangential_force(fn, 0.2, cf, v0, v1) == pytest.approx(-10.0, rel=1e-12)
    assert tangential_force(fn, -3e-3, cf, v0, v1) == pytest.approx(10.0, rel=1e-12)
