"""Direct-drive planetary roller screw (PRSM): compliant contact with backlash, and Eq. 19 friction.

Sign conventions (x positive = EMA extension, relative to the structure):
  delta  = x_h + theta * p / (2 pi) - x_n   kinematic screw position minus nut position [m]
  F_prsm = force of the screw on the nut, positive pushing the nut outward (+x).
           In a static balance it equals the rod force (positive in compression).
The reaction -F_prsm acts axially on the housing; the torque F_prsm * p / (2 pi) loads the rotor.
"""

import math

from .jit import njit


@njit(cache=True)
def contact_force(delta, delta_dot, stiffness, damping, clearance):
    """Axial PRSM force [N] for the deflection delta and its rate.

    clearance = total axial play: no force while |delta| <= clearance/2.  With play,
    the force is clamped so that the contact never pulls (the damping cannot make
    a separating contact sticky).  Without play it is a linear spring-damper.
    """
    if clearance <= 0.0:
        return stiffness * delta + damping * delta_dot
    half = 0.5 * clearance
    if delta > half:
        f = stiffness * (delta - half) + damping * delta_dot
        return f if f > 0.0 else 0.0
    if delta < -half:
        f = stiffness * (delta + half) + damping * delta_dot
        return f if f < 0.0 else 0.0
    return 0.0


@njit(cache=True)
def smooth_sign(w, w_eps):
    """sgn(w) regularised as tanh(w / w_eps): a steep viscous law near zero instead of chatter."""
    return math.tanh(w / w_eps)


@njit(cache=True)
def friction_force(omega, load, fc, fs, w1r, b, c, w_eps):
    """PRSM friction [N] at the nut, [A24] Eq. 19, signed like omega (it opposes the motion):

        f = [fc + fs exp(-|w|/w1r) + |Fe| (b + c sgn(w Fe))] sgn(w)

    omega = screw speed relative to the nut [rad/s], load = Fe = the PRSM force [N].
    |Fe| as in the Mare/Fu convention.  sgn(w Fe) is written sgn(w) sgn(Fe) with the
    regularised sgn(w), so the quadrant term is continuous: it is +c (more loss) when the
    motor drives against the load (w Fe > 0), -c when the load aids the motion.
    """
    s = smooth_sign(omega, w_eps)
    sf = 1.0 if load > 0.0 else (-1.0 if load < 0.0 else 0.0)
    mag = fc + fs * math.exp(-abs(omega) / w1r) + abs(load) * (b + c * s * sf)
    return mag * s


def transmission_ratio(lead):
    """Screw angle per nut travel [rad/m]: 2 pi / p."""
    return 2.0 * math.pi / lead
