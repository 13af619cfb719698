"""Continuous EMA dynamics: PMSM + rotor + PRSM + nut/rod mass + anchorage, as x' = f(t, x, u, p).

State x (SI units):
  0 i_d, 1 i_q      stator currents [A]
  2 theta, 3 omega  rotor angle and speed relative to the housing [rad, rad/s]
  4 x_n, 5 v_n      nut/rod (EMA output point) position and velocity [m, m/s]
  6 x_h, 7 v_h      housing position on the anchorage (= anchorage deflection) [m, m/s]
Input u = (u_d, u_q, rod_force): applied dq voltages [V] and the rod force [N], positive in
compression (it pushes the nut inward, -x).

  J omega'  = Te - B omega - (F_prsm + f) p/(2 pi)       f = Eq. 19 friction at the nut
  m_n v_n'  = F_prsm - rod_force
  m_h v_h'  = -F_prsm - k_a x_h - c_a v_h
"""

import math

import numpy as np
from .jit import njit

from .anchorage import anchorage_force
from .parameters import (P_B, P_CA, P_CP, P_FB, P_FC, P_FQ, P_FS, P_GAP, P_J, P_KA, P_KP, P_LD, P_LEAD,
                         P_LQ, P_MH, P_MN, P_PN, P_PSI, P_R, P_W1R, P_WEPS)
from .pmsm import current_derivatives, electromagnetic_torque
from .roller_screw import contact_force, friction_force

NX = 8
I_D, I_Q, THETA, OMEGA, X_N, V_N, X_H, V_H = range(NX)
STATE_NAMES = ("i_d", "i_q", "theta", "omega", "x_n", "v_n", "x_h", "v_h")

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def prsm_deflection(x, p):
    """(delta, delta_dot): kinematic screw position minus nut position, and its rate."""
    k = p[P_LEAD] / TWO_PI
    delta = x[X_H] + x[THETA] * k - x[X_N]
    delta_dot = x[V_H] + x[OMEGA] * k - x[V_N]
    return delta, delta_dot


@njit(cache=True)
def prsm_force(x, p):
    """Axial force of the screw on the nut [N] (positive outward)."""
    delta, delta_dot = prsm_deflection(x, p)
    return contact_force(delta, delta_dot, p[P_KP], p[P_CP], p[P_GAP])


@njit(cache=True)
def derivatives(x, u_d, u_q, rod_force, p, dx):
    """Fill dx with x'; return (Te, F_prsm, friction) for outputs and tests."""
    k = p[P_LEAD] / TWO_PI
    did, diq = current_derivatives(x[I_D], x[I_Q], x[OMEGA], u_d, u_q, p[P_R], p[P_LD], p[P_LQ],
                                   p[P_PN], p[P_PSI])
    te = electromagnetic_torque(x[I_D], x[I_Q], p[P_LD], p[P_LQ], p[P_PN], p[P_PSI])
    fp = prsm_force(x, p)
    fr = friction_force(x[OMEGA], fp, p[P_FC], p[P_FS], p[P_W1R], p[P_FB], p[P_FQ], p[P_WEPS])
    dx[I_D] = did
    dx[I_Q] = diq
    dx[THETA] = x[OMEGA]
    dx[OMEGA] = (te - p[P_B] * x[OMEGA] - (fp + fr) * k) / p[P_J]
    dx[X_N] = x[V_N]
    dx[V_N] = (fp - rod_force) / p[P_MN]
    dx[X_H] = x[V_H]
    dx[V_H] = (-fp + anchorage_force(x[X_H], x[V_H], p[P_KA], p[P_CA])) / p[P_MH]
    return te, fp, fr


def f(t, x, u, p):
    """x' for state x, input u = (u_d, u_q, rod_force) and packed parameters p (numpy arrays).

    Pure function for scipy integrators and a monolithic (FMI-free) reference model.
    """
    dx = np.empty(NX)
    derivatives(np.asarray(x, dtype=np.float64), float(u[0]), float(u[1]), float(u[2]), p, dx)
    return dx
