"""The EMA's full right-hand side: the dynamics with losses, the thermal network and the energy flows.

The state is dynamics.py's eight (i_d, i_q, theta, omega, x_n, v_n, x_h, v_h), then the four node
temperatures of thermal.py, then the energies since the start, integrated by the same RK4 as the
rest (so that an energy balance over a run holds to the integrator's accuracy, not to that of a
quadrature of sampled powers):

    E_el   DC-bus input: 1.5 (u_d i_d + u_q i_q) + P_inv  (the inverter's loss is drawn on top of
           the ideal voltage source the paper's inverter is; negative = regeneration into the bus)
    E_mech work on the load at the nut, rod_force * v_n (positive driving it)
    E_cu   1.5 R(T_w) (i_d^2 + i_q^2)
    E_fe   T_fe * omega (the Bertotti loss, losses.py)
    E_inv  the inverter's conduction + switching loss
    E_fr   the PRSM's Eq. 19 friction and the motor's viscous friction: (f p/2pi + B omega) omega
    E_damp the structural damping of the PRSM contact and of the anchorage
    E_amb  the heat the housing gives the ambient, and the inverter's loss (its own cooling)

Power balance, at every instant (docs/ema.md derives it):
    P_el = P_mech + P_cu + P_fe + P_inv + P_fr + P_damp + d/dt (magnetic + kinetic + spring energy)
and sum of C_i T_i' = P_cu + P_fe + P_fr + P_damp - (heat to ambient through the housing).
"""

import math

from .anchorage import anchorage_force
from .dynamics import I_D, I_Q, OMEGA, THETA, V_H, V_N, X_H, X_N
from .inverter import svpwm_duties
from .jit import njit
from .losses import flux_at, flux_density, inverter_loss, iron_loss_torque, phase_currents, resistance_at
from .parameters import (P_ALPHA, P_B, P_BETA, P_BFE, P_CA, P_CP, P_ESW, P_FB, P_FC, P_FPWM, P_FQ, P_FS, P_GAP,
                         P_IREF, P_J, P_KA, P_KE, P_KH, P_KP, P_KPSI, P_KX, P_LD, P_LEAD, P_LQ, P_MFE, P_MH, P_MN,
                         P_PN, P_PSI, P_R, P_RCE, P_RF, P_SW_FE, P_SW_INV, P_SW_PSIT, P_SW_RT, P_TREF, P_VCE0,
                         P_VDC, P_VF, P_VREF, P_W1R, P_WEPS)
from .pmsm import inverse_park
from .roller_screw import contact_force, friction_force
from .thermal import network_derivatives

T_W, T_S, T_R, T_H = 8, 9, 10, 11
E_EL, E_MECH, E_CU, E_FE, E_INV, E_FR, E_DAMP, E_AMB = range(12, 20)
NX = 20
ENERGY_NAMES = ("electrical", "mechanical", "copper", "iron", "inverter", "friction", "damping", "ambient")

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def motor_constants(x, p):
    """(R, psi_f) at the state's winding and magnet temperatures (or the parameters, switched off)."""
    r = p[P_R]
    if p[P_SW_RT] != 0.0:
        r = resistance_at(p[P_R], p[P_ALPHA], x[T_W], p[P_TREF])
    psi = p[P_PSI]
    if p[P_SW_PSIT] != 0.0:
        psi = flux_at(p[P_PSI], p[P_KPSI], x[T_R], p[P_TREF])
    return r, psi


@njit(cache=True)
def iron_torque(x, psi, p):
    """The iron-loss torque on the rotor at the state (0 when switched off)."""
    if p[P_SW_FE] == 0.0:
        return 0.0
    b = flux_density(p[P_LD] * x[I_D] + psi, p[P_LQ] * x[I_Q], p[P_PSI], p[P_BFE])
    return iron_loss_torque(x[OMEGA], p[P_PN], b, p[P_MFE], p[P_KH], p[P_BETA], p[P_KE], p[P_KX], p[P_WEPS])


@njit(cache=True)
def inverter_power(x, u_d, u_q, s, p):
    """The inverter's loss [W]: in the switching model (s[3] >= 0), conduction from the legs' on-time
    over the substep s[0:3] and switching from the carrier duties s[3:6]; in the average-value model
    (s[3] < 0), both from the duties of the SVPWM it stands for (the applied u_dq at the rotor angle)."""
    if p[P_SW_INV] == 0.0:
        return 0.0
    th = p[P_PN] * x[THETA]
    ia_, ib_ = inverse_park(x[I_D], x[I_Q], th)
    ia, ib, ic = phase_currents(ia_, ib_)
    if s[3] < 0.0:
        ua, ub = inverse_park(u_d, u_q, th)
        da, db, dc = svpwm_duties(ua, ub, p[P_VDC])
        return inverter_loss(ia, ib, ic, da, db, dc, p[P_VDC], p[P_FPWM], p[P_VCE0], p[P_RCE], p[P_VF], p[P_RF],
                             p[P_ESW], p[P_IREF], p[P_VREF])
    return inverter_loss(ia, ib, ic, s[3], s[4], s[5], p[P_VDC], p[P_FPWM], p[P_VCE0], p[P_RCE], p[P_VF], p[P_RF],
                         p[P_ESW], p[P_IREF], p[P_VREF], s[0], s[1], s[2])


@njit(cache=True)
def full_derivatives(x, u_d, u_q, s, rod_force, p, dx):
    """Fill dx (NX) with x' for the applied dq voltage and the rod force (s: inverter_power's)."""
    k = p[P_LEAD] / TWO_PI
    r, psi = motor_constants(x, p)
    we = p[P_PN] * x[OMEGA]
    i_d = x[I_D]
    i_q = x[I_Q]
    dx[I_D] = (u_d - r * i_d + we * p[P_LQ] * i_q) / p[P_LD]
    dx[I_Q] = (u_q - r * i_q - we * (p[P_LD] * i_d + psi)) / p[P_LQ]
    te = 1.5 * p[P_PN] * (psi * i_q + (p[P_LD] - p[P_LQ]) * i_d * i_q)
    # the PRSM contact: force and the power its damping takes (dynamics.prsm_force's law)
    delta = x[X_H] + x[THETA] * k - x[X_N]
    ddot = x[V_H] + x[OMEGA] * k - x[V_N]
    fp = contact_force(delta, ddot, p[P_KP], p[P_CP], p[P_GAP])
    fr = friction_force(x[OMEGA], fp, p[P_FC], p[P_FS], p[P_W1R], p[P_FB], p[P_FQ], p[P_WEPS])
    tfe = iron_torque(x, psi, p)
    fa = anchorage_force(x[X_H], x[V_H], p[P_KA], p[P_CA])
    dx[THETA] = x[OMEGA]
    dx[OMEGA] = (te - p[P_B] * x[OMEGA] - tfe - (fp + fr) * k) / p[P_J]
    dx[X_N] = x[V_N]
    dx[V_N] = (fp - rod_force) / p[P_MN]
    dx[X_H] = x[V_H]
    dx[V_H] = (-fp + fa) / p[P_MH]
    # powers
    p_cu = 1.5 * r * (i_d * i_d + i_q * i_q)
    p_fe = tfe * x[OMEGA]
    p_inv = inverter_power(x, u_d, u_q, s, p)
    p_fr = (fr * k + p[P_B] * x[OMEGA]) * x[OMEGA]
    p_damp = (fp - p[P_KP] * _spring_stretch(delta, p[P_GAP])) * ddot + p[P_CA] * x[V_H] * x[V_H]
    q_amb = network_derivatives(x[T_W], x[T_S], x[T_R], x[T_H], p_cu, p_fe, p_fr, p_damp, p, dx, T_W)
    dx[E_EL] = 1.5 * (u_d * i_d + u_q * i_q) + p_inv
    dx[E_MECH] = rod_force * x[V_N]
    dx[E_CU] = p_cu
    dx[E_FE] = p_fe
    dx[E_INV] = p_inv
    dx[E_FR] = p_fr
    dx[E_DAMP] = p_damp
    dx[E_AMB] = q_amb + p_inv


@njit(cache=True)
def _spring_stretch(delta, gap):
    """The PRSM contact spring's stretch: delta outside the dead band, less half the play."""
    if gap <= 0.0:
        return delta
    half = 0.5 * gap
    if delta > half:
        return delta - half
    if delta < -half:
        return delta + half
    return 0.0


@njit(cache=True)
def stored_energy(x, p):
    """Magnetic (1.5 * L i^2 / 2), kinetic and spring energy [J] of the state (zero at rest)."""
    k = p[P_LEAD] / TWO_PI
    mag = 0.75 * (p[P_LD] * x[I_D] * x[I_D] + p[P_LQ] * x[I_Q] * x[I_Q])
    kin = 0.5 * (p[P_J] * x[OMEGA] * x[OMEGA] + p[P_MN] * x[V_N] * x[V_N] + p[P_MH] * x[V_H] * x[V_H])
    s = _spring_stretch(x[X_H] + x[THETA] * k - x[X_N], p[P_GAP])
    spring = 0.5 * (p[P_KP] * s * s + p[P_KA] * x[X_H] * x[X_H])
    return mag + kin + spring
