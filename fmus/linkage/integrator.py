"""Adaptive Dormand-Prince 5(4) integration with contact-onset location (numba).

Per clearance joint the integrator keeps two discrete states: `flags` (in contact)
and `vd0` (the penetration rate latched at contact onset, floored; it scales the
hysteresis damping of the contact laws).  They change only between accepted steps:
 * onset: a step that would end with an unflagged joint penetrating deeper than the
   onset tolerance is retried with a shorter step, placed by secant interpolation of
   the penetration, until it ends in (0, tol]; then the joint is flagged and vd0
   latched.  The force law therefore never switches inside a step, and the error
   control never fights a kink (no chatter at onset).
 * separation: a flagged joint whose penetration is <= 0 at the end of a step is
   unflagged (the force is continuous there: it goes to zero with delta^n).
Inputs are held constant over a call (zero-order hold over the communication step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dynamics import AUX_PER_JOINT, AUX_SIZE, G_CL1, G_FLOOR, G_ONSET, evaluate

# Dormand-Prince 5(4) tableau
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = (
    71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40,
)

ST_STEPS, ST_REJECTS, ST_ONSETS, ST_EVALS, ST_RETRIES = 0, 1, 2, 3, 4
STATS_SIZE = 5


# --- step control shared with the monolithic reference (flapcosim.monolithic), which runs the
# same loop on a larger state: the RK stages need the right-hand side, these parts do not ---

@njit(cache=True)
def error_norm(h, k1, k3, k4, k5, k6, k7, y, ynew, atol, rtol):
    """RMS of the embedded error estimate over the tolerances (1e10 when not finite)."""
    N = y.shape[0]
    err = 0.0
    finite = True
    for i in range(N):
        ei = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        r = ei / sc
        err += r * r
        if not math.isfinite(ynew[i]):
            finite = False
    err = math.sqrt(err / N)
    if not finite or not math.isfinite(err):
        err = 1e10
    return err


@njit(cache=True)
def onset_step(h, G, flags, aux, aux_new):
    """The step that lands a contact onset inside (0, tol] (h itself when no joint starts contact)."""
    tol_on = G[G_ONSET]
    hon = h
    for j in range(4):
        if G[G_CL1 + j] > 0.0 and flags[j] == 0:
            dn = aux_new[j * AUX_PER_JOINT]
            if dn > tol_on:
                do = aux[j * AUX_PER_JOINT]
                if do > 0.5 * tol_on:
                    do = 0.0
                frac = (0.5 * tol_on - do) / (dn - do)
                frac = min(max(frac, 0.05), 0.95)
                if h * frac < hon:
                    hon = h * frac
    return hon


@njit(cache=True)
def latch_contacts(G, flags, vd0, aux_new):
    """After an accepted step: flag onsets (latching vd0) and separations; returns (changed, onsets)."""
    changed = False
    onsets = 0
    for j in range(4):
        if G[G_CL1 + j] > 0.0:
            dn = aux_new[j * AUX_PER_JOINT]
            if flags[j] == 0 and dn > 0.0:
                flags[j] = 1
                vd0[j] = max(aux_new[j * AUX_PER_JOINT + 5], G[G_FLOOR])
                onsets += 1
                changed = True
            elif flags[j] == 1 and dn <= 0.0:
                flags[j] = 0
                changed = True
    return changed, onsets


@njit(cache=True)
def next_step(h, h_prop, err, clipped):
    """The step proposed after an accepted one (a step clipped to the interval's end keeps its proposal)."""
    fac = 5.0 if err < 1e-10 else min(5.0, max(0.2, 0.9 * err ** -0.2))
    if clipped:
        return max(h_prop, h * fac) if fac >= 1.0 else min(h_prop, h * fac)
    return h * fac


@njit(cache=True)
def advance(t, t_end, y, h, flags, vd0, u_nut, u_load, G, cb, om, sl, atol, rtol, hmax, stats, aux):
    """Integrate y from t to t_end in place. Returns (t, next h, ok)."""
    N = y.shape[0]
    aux_new = np.zeros(AUX_SIZE)
    k1 = evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux)
    stats[ST_EVALS] += 1
    retries = 0
    hmin = 1e-14 * max(1.0, abs(t_end))
    yt = np.empty(N)
    ynew = np.empty(N)
    while t < t_end:
        # h is the proposed step; hs the one taken (clipped to hmax and to t_end)
        hs = min(h, hmax)
        last = False
        if hs >= t_end - t:
            hs = t_end - t
            last = True
        clipped = hs < min(h, hmax)
        h_prop = h
        h = hs
        for i in range(N):
            yt[i] = y[i] + h * A21 * k1[i]
        k2 = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        k3 = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        k4 = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        k5 = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            yt[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        k6 = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        for i in range(N):
            ynew[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        k7 = evaluate(ynew, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
        stats[ST_EVALS] += 6
        err = error_norm(h, k1, k3, k4, k5, k6, k7, y, ynew, atol, rtol)
        if err > 1.0:
            stats[ST_REJECTS] += 1
            h = h * max(0.2, 0.9 * err ** -0.2)
            if h < hmin:
                return t, h, False
            continue
        hon = onset_step(h, G, flags, aux, aux_new)  # a contact onset inside the step: land on it
        if hon < h and retries < 30:
            retries += 1
            stats[ST_RETRIES] += 1
            h = hon
            continue
        # accept
        retries = 0
        t = t_end if last else t + h
        for i in range(N):
            y[i] = ynew[i]
        changed, onsets = latch_contacts(G, flags, vd0, aux_new)
        stats[ST_ONSETS] += onsets
        for i in range(AUX_SIZE):
            aux[i] = aux_new[i]
        if changed:
            k1 = evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux)
            stats[ST_EVALS] += 1
        else:
            k1 = k7
        stats[ST_STEPS] += 1
        h = next_step(h, h_prop, err, clipped)
    return t, h, True
