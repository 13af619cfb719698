"""Normal and tangential contact laws of a revolute clearance joint ([A24] Eqs. 1-3).

All laws give exactly zero force for penetration <= 0 and are clamped >= 0 (the
hysteresis damping can otherwise pull during restitution).  The damping of every
law is written with the contact-onset speed `dd0` latched by the integrator at the
first instant of contact (floored, sheet A8).

Models (selected by name, see parameters.CONTACT_MODELS):
  0 wan2024  Fn = (pi/2) L E* delta^n / sqrt(2 (dR + delta)) * (1 + (1-cr^2)/cr * dd/dd0)
             (Eq. 1 as reconstructed in the sheet, 5.2: variable-stiffness cylindrical law of Wang
             with Gonthier's hysteresis factor)
  1 hertz    Fn = K delta^n, K = 4/3 E* sqrt(R*), R* = RB RJ / (RB - RJ) (internal contact)
  2 lankarani_nikravesh  Fn = K delta^n (1 + 3 (1-cr^2)/4 * dd/dd0)
  3 flores   Fn = K delta^n (1 + 8 (1-cr)/(5 cr) * dd/dd0)
Tangential: Ambrosio's law Ft = -cf cd(|vt|) Fn sgn(vt) with the linear ramp cd between v0 and v1.
"""

from __future__ import annotations

import math

from .jit import njit

WAN2024, HERTZ, LANKARANI_NIKRAVESH, FLORES = 0, 1, 2, 3


@njit(cache=True)
def effective_modulus(e_b, nu_b, e_j, nu_j):
    """E* = 1 / ((1 - nuB^2)/EB + (1 - nuJ^2)/EJ)."""
    return 1.0 / ((1.0 - nu_b * nu_b) / e_b + (1.0 - nu_j * nu_j) / e_j)


@njit(cache=True)
def hertz_stiffness(e_star, r_b, r_j):
    """K [N/m^1.5] of the Hertz law for a journal of radius r_j inside a bearing r_b."""
    r_eff = r_b * r_j / (r_b - r_j)
    return 4.0 / 3.0 * e_star * math.sqrt(r_eff)


@njit(cache=True)
def normal_force(model, delta, ddelta, ddelta0, clearance, r_b, r_j, length, e_star, cr, n):
    """Normal force [N] for penetration delta [m] and penetration rate ddelta [m/s]."""
    if delta <= 0.0:
        return 0.0
    if model == WAN2024:
        k = 0.5 * math.pi * length * e_star / math.sqrt(2.0 * (clearance + delta))
        chi = (1.0 - cr * cr) / cr
    else:
        k = hertz_stiffness(e_star, r_b, r_j)
        if model == HERTZ:
            chi = 0.0
        elif model == LANKARANI_NIKRAVESH:
            chi = 0.75 * (1.0 - cr * cr)
        else:
            chi = 8.0 * (1.0 - cr) / (5.0 * cr)
    f = k * delta**n * (1.0 + chi * ddelta / ddelta0)
    return f if f > 0.0 else 0.0


@njit(cache=True)
def elastic_energy_wan(delta, clearance, length, e_star, n):
    """Potential of the elastic part of the wan2024 law, by Simpson's rule (for energy checks)."""
    if delta <= 0.0:
        return 0.0
    m = 64
    h = delta / m
    s = 0.0
    for i in range(m + 1):
        x = i * h
        f = 0.5 * math.pi * length * e_star / math.sqrt(2.0 * (clearance + x)) * x**n
        w = 1.0 if (i == 0 or i == m) else (4.0 if i % 2 == 1 else 2.0)
        s += w * f
    return s * h / 3.0


@njit(cache=True)
def dynamic_correction(vt_abs, v0, v1):
    """Ambrosio's cd: 0 below v0, linear ramp to 1 at v1, 1 above."""
    if vt_abs <= v0:
        return 0.0
    if vt_abs <= v1:
        return (vt_abs - v0) / (v1 - v0)
    return 1.0


@njit(cache=True)
def tangential_force(fn, vt, cf, v0, v1):
    """Signed friction force along the tangent, opposing the slip velocity vt."""
    a = abs(vt)
    cd = dynamic_correction(a, v0, v1)
    if cd == 0.0:
        return 0.0
    return -cf * cd * fn * (1.0 if vt > 0.0 else -1.0)
