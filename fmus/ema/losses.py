"""The EMA's losses: copper with R(T), Bertotti iron loss, magnet-temperature flux, inverter devices.

Pure functions (numba-compiled), SI units, temperatures in K.  The state-dependent loss laws the
kernel evaluates at every right-hand-side evaluation (power.py); docs/ema.md, "Losses".

Iron loss enters the rotor's equation as a loss torque, not as a parallel resistance in the dq
circuit: Bertotti's hysteresis (~f) and excess (~f^1.5) terms have no constant-resistance
equivalent (a resistance across the back-EMF dissipates ~f^2, the eddy term only), and a loss torque
leaves the dq circuit - the plant the current loop was tuned on - as the paper has it.  The power
T_fe * omega is the Bertotti power exactly (away from omega = 0, where the hysteresis torque's sign
is regularised like the PRSM friction's).
"""

import math

from .jit import njit

SQRT3 = math.sqrt(3.0)
TWO_PI = 2.0 * math.pi


@njit(cache=True)
def resistance_at(r_ref, alpha, t_winding, t_ref):
    """R(T) = R_ref (1 + alpha (T - T_ref)) [Ohm]."""
    return r_ref * (1.0 + alpha * (t_winding - t_ref))


@njit(cache=True)
def flux_at(psi_ref, coefficient, t_magnet, t_ref):
    """Magnet flux linkage at the magnet temperature: psi_ref (1 + coefficient (T - T_ref)) [Wb]
    (coefficient < 0: NdFeB about -0.0012 1/K)."""
    return psi_ref * (1.0 + coefficient * (t_magnet - t_ref))


@njit(cache=True)
def bertotti_density(f, b, k_h, beta, k_e, k_x):
    """Iron loss per unit mass [W/kg] at electrical frequency f >= 0 [Hz] and peak flux density b [T]:
    k_h f B^beta + k_e f^2 B^2 + k_x f^1.5 B^1.5."""
    return k_h * f * b ** beta + k_e * f * f * b * b + k_x * f ** 1.5 * b ** 1.5


@njit(cache=True)
def iron_loss_torque(omega, pn, b, mass, k_h, beta, k_e, k_x, w_eps):
    """Loss torque [N.m] on the rotor, signed like omega, whose power torque * omega is the Bertotti
    loss of `mass` at f = pn |omega| / 2 pi: each term's P/|omega| (hysteresis a constant drag,
    eddy viscous, excess ~ sqrt|omega|), sgn(omega) regularised as tanh(omega / w_eps)."""
    c = pn / TWO_PI
    w = abs(omega)
    s = math.tanh(omega / w_eps)
    return mass * (k_h * c * b ** beta * s + k_e * c * c * b * b * omega + k_x * c ** 1.5 * b ** 1.5 * math.sqrt(w) * s)


@njit(cache=True)
def flux_density(psi_d, psi_q, psi_ref, b_ref):
    """Peak stator flux density [T]: b_ref at the magnet flux psi_ref, proportional to |psi_dq|
    (no saturation)."""
    return b_ref * math.sqrt(psi_d * psi_d + psi_q * psi_q) / psi_ref


@njit(cache=True)
def leg_conduction_loss(i, duty, v_ce0, r_ce, v_f, r_f):
    """Carrier-mean conduction loss [W] of one inverter leg carrying the phase current i (out of the
    leg, held over the carrier) with the upper switch on for the fraction `duty` of it.

    i > 0 flows through the upper IGBT (duty) or the lower diode (1 - duty); i < 0 through the
    upper diode (duty) or the lower IGBT (1 - duty).  Each device drops V0 + r |i|."""
    a = abs(i)
    if i >= 0.0:
        on_igbt = duty
    else:
        on_igbt = 1.0 - duty
    return on_igbt * (v_ce0 + r_ce * a) * a + (1.0 - on_igbt) * (v_f + r_f * a) * a


@njit(cache=True)
def leg_switching_loss(i, duty, vdc, f_sw, e_sw, i_ref, v_ref):
    """Switching loss [W] of one leg: per carrier period one turn-on, one turn-off and one diode
    recovery, their datasheet energies e_sw = E_on + E_off + E_rr at (i_ref, v_ref) scaled linearly
    with |i| and vdc; none when the leg is clamped (duty 0 or 1)."""
    if duty <= 0.0 or duty >= 1.0:
        return 0.0
    return f_sw * e_sw * (abs(i) / i_ref) * (vdc / v_ref)


@njit(cache=True)
def phase_currents(i_alpha, i_beta):
    """(i_a, i_b, i_c) of an amplitude-invariant alpha-beta current."""
    return i_alpha, -0.5 * i_alpha + 0.5 * SQRT3 * i_beta, -0.5 * i_alpha - 0.5 * SQRT3 * i_beta


@njit(cache=True)
def inverter_loss(ia, ib, ic, da, db, dc, vdc, f_sw, v_ce0, r_ce, v_f, r_f, e_sw, i_ref, v_ref, sa=-1.0, sb=-1.0,
                  sc=-1.0):
    """Conduction + switching loss [W] of the three legs (six switches, six diodes) at the carrier
    duties da, db, dc.  sa, sb, sc (when >= 0): the fractions of the upper switches' on-time over a
    stretch shorter than a carrier (the switching model's substep) for the conduction loss."""
    if sa < 0.0:
        sa, sb, sc = da, db, dc
    cond = (leg_conduction_loss(ia, sa, v_ce0, r_ce, v_f, r_f) + leg_conduction_loss(ib, sb, v_ce0, r_ce, v_f, r_f)
            + leg_conduction_loss(ic, sc, v_ce0, r_ce, v_f, r_f))
    sw = (leg_switching_loss(ia, da, vdc, f_sw, e_sw, i_ref, v_ref) + leg_switching_loss(ib, db, vdc, f_sw, e_sw, i_ref, v_ref)
          + leg_switching_loss(ic, dc, vdc, f_sw, e_sw, i_ref, v_ref))
    return cond + sw


def sinusoidal_inverter_loss(i_peak, m_cos_phi, vdc, f_sw, v_ce0, r_ce, v_f, r_f, e_sw, i_ref, v_ref):
    """The textbook mean over an electrical period for sinusoidal PWM (duty 1/2 (1 + m cos theta),
    current i_peak cos(theta - phi)), three legs: the reference of tests, and a quick estimate.

    per leg: (V_CE0 + V_F) I / pi + m cos(phi) (V_CE0 - V_F) I / 4 + (r_CE + r_F) I^2 / 4
             + 2 m cos(phi) (r_CE - r_F) I^2 / (3 pi) + f_sw e_sw (2 I / pi) / i_ref * vdc / v_ref"""
    i = i_peak
    leg = ((v_ce0 + v_f) * i / math.pi + m_cos_phi * (v_ce0 - v_f) * i / 4.0 + (r_ce + r_f) * i * i / 4.0
           + 2.0 * m_cos_phi * (r_ce - r_f) * i * i / (3.0 * math.pi)
           + f_sw * e_sw * (2.0 * i / math.pi) / i_ref * vdc / v_ref)
    return 3.0 * leg
