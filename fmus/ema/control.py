"""Discrete-time controllers of the three-loop cascade (Fig. 3): PI with output limit and anti-windup.

Each call is one sample: the integrator is advanced with the forward-Euler increment
ki*Ts*e and the output is kp*e + integrator.  Anti-windup by conditional integration:
when the output saturates, the increment is dropped if the error pushes the output
further into the limit, so the integrator never winds up past what the limit allows.
"""

import math

from .jit import njit


@njit(cache=True)
def pi_step(error, integ, kp, ki, ts, limit):
    """One sample of a scalar PI limited to [-limit, limit]. Returns (output, integrator)."""
    new = integ + ki * ts * error
    u = kp * error + new
    if u > limit or u < -limit:
        if error * u > 0.0:
            new = integ
            u = kp * error + new
        if u > limit:
            u = limit
        elif u < -limit:
            u = -limit
    return u, new


@njit(cache=True)
def current_pi_step(i_d_ref, i_q_ref, i_d, i_q, int_d, int_q, kp, ki, ts, u_max):
    """One sample of the d and q current PIs with a circular voltage limit |u_dq| <= u_max.

    Returns (u_d, u_q, int_d, int_q).  The voltage vector is scaled back onto the circle
    (the SVPWM linear range); each axis integrator is frozen when its error pushes out.
    """
    e_d = i_d_ref - i_d
    e_q = i_q_ref - i_q
    n_d = int_d + ki * ts * e_d
    n_q = int_q + ki * ts * e_q
    u_d = kp * e_d + n_d
    u_q = kp * e_q + n_q
    mag = math.sqrt(u_d * u_d + u_q * u_q)
    if mag > u_max:
        if e_d * u_d > 0.0:
            n_d = int_d
        if e_q * u_q > 0.0:
            n_q = int_q
        u_d = kp * e_d + n_d
        u_q = kp * e_q + n_q
        mag = math.sqrt(u_d * u_d + u_q * u_q)
        if mag > u_max:
            scale = u_max / mag
            u_d *= scale
            u_q *= scale
    return u_d, u_q, n_d, n_q
