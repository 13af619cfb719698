"""PMSM in the rotor dq frame ([A24] Eqs. 14-18), amplitude-invariant Park transform.

Currents and voltages are dq components of the phase peak values.  Electrical angle
theta_e = pn * theta (mechanical rotor angle relative to the housing).

    Ld did/dt = ud - R id + we Lq iq
    Lq diq/dt = uq - R iq - we (Ld id + psi_f)
    Te = 1.5 pn (psi_f iq + (Ld - Lq) id iq)          (Eq. 17; id = 0 gives Eq. 18)
"""

import math

from .jit import njit

SQRT2 = math.sqrt(2.0)
SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def current_derivatives(i_d, i_q, omega, u_d, u_q, r, ld, lq, pn, psi_f):
    """(did/dt, diq/dt) of the stator currents at rotor speed omega [rad/s]."""
    we = pn * omega
    did = (u_d - r * i_d + we * lq * i_q) / ld
    diq = (u_q - r * i_q - we * (ld * i_d + psi_f)) / lq
    return did, diq


@njit(cache=True)
def electromagnetic_torque(i_d, i_q, ld, lq, pn, psi_f):
    """Te [N.m] of Eq. 17."""
    return 1.5 * pn * (psi_f * i_q + (ld - lq) * i_d * i_q)


def torque_constant_per_rms_amp(pn, psi_f):
    """Kt [N.m/A_rms] with id = 0: Te per rms phase current (the Table 1 convention)."""
    return 1.5 * pn * psi_f * SQRT2


def back_emf_constant_line_rms_per_krpm(pn, psi_f):
    """Ke [V/krpm], line-to-line rms back-EMF (the Table 1 convention)."""
    phase_peak_per_rad_s = pn * psi_f
    return phase_peak_per_rad_s * SQRT3 / SQRT2 * (1000.0 * 2.0 * math.pi / 60.0)


@njit(cache=True)
def park(u_alpha, u_beta, theta_e):
    """alpha-beta -> dq (amplitude invariant)."""
    c = math.cos(theta_e)
    s = math.sin(theta_e)
    return c * u_alpha + s * u_beta, -s * u_alpha + c * u_beta


@njit(cache=True)
def inverse_park(u_d, u_q, theta_e):
    """dq -> alpha-beta (amplitude invariant)."""
    c = math.cos(theta_e)
    s = math.sin(theta_e)
    return c * u_d - s * u_q, s * u_d + c * u_q
