"""Three-phase inverter with SVPWM.

Average-value model (default): the applied dq voltage equals the controller's command,
limited to the SVPWM linear range |u_dq| <= Vdc / sqrt(3) (the limit is applied in the
current controller, which also handles anti-windup).

Switching model: the dq command is turned into phase references (inverse Park with the
angle advanced by half a sample, inverse Clarke), min-max zero-sequence injection (the
carrier-based equivalent of SVPWM) gives the leg duties, and each leg switches against a
centre-aligned triangular carrier.  The integrator uses, over every substep, the exact
time average of the switched leg voltages, so the ripple is resolved at the substep scale.
"""

import math

from .jit import njit

SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def svpwm_duties(u_alpha, u_beta, vdc):
    """Leg duty cycles (0..1) for an alpha-beta voltage reference (phase peak)."""
    va = u_alpha
    vb = -0.5 * u_alpha + 0.5 * SQRT3 * u_beta
    vc = -0.5 * u_alpha - 0.5 * SQRT3 * u_beta
    vmax = max(va, max(vb, vc))
    vmin = min(va, min(vb, vc))
    v0 = -0.5 * (vmax + vmin)
    da = min(1.0, max(0.0, 0.5 + (va + v0) / vdc))
    db = min(1.0, max(0.0, 0.5 + (vb + v0) / vdc))
    dc = min(1.0, max(0.0, 0.5 + (vc + v0) / vdc))
    return da, db, dc


@njit(cache=True)
def _high_time(t, duty, period):
    """Time a centre-aligned leg has been high since the carrier origin (t >= 0).

    The carrier rises 0 -> 1 over the first half period and falls back; the leg is high
    while carrier < duty, i.e. at both ends of every period.
    """
    n = math.floor(t / period)
    tau = t - n * period
    h = min(tau, 0.5 * duty * period) + max(0.0, tau - period * (1.0 - 0.5 * duty))
    return n * duty * period + h


@njit(cache=True)
def leg_average(t_a, t_b, duty, period):
    """Mean of the leg's switching function (0/1) over [t_a, t_b] (times from the carrier origin)."""
    if duty <= 0.0:
        return 0.0
    if duty >= 1.0:
        return 1.0
    return (_high_time(t_b, duty, period) - _high_time(t_a, duty, period)) / (t_b - t_a)


@njit(cache=True)
def legs_to_alpha_beta(sa, sb, sc, vdc):
    """Phase-to-neutral alpha-beta voltage of a star load from the leg switching means."""
    va0 = (sa - 0.5) * vdc
    vb0 = (sb - 0.5) * vdc
    vc0 = (sc - 0.5) * vdc
    vn = (va0 + vb0 + vc0) / 3.0
    va = va0 - vn
    vb = vb0 - vn
    vc = vc0 - vn
    return (2.0 / 3.0) * (va - 0.5 * vb - 0.5 * vc), (vb - vc) / SQRT3
