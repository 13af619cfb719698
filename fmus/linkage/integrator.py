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

Stiffness.  A loaded joint in persistent contact is stiff: the hysteresis damping of the contact
laws grows with the force over the latched onset speed, and an explicit method is then held to
steps of about 1e-6 s by stability alone, whatever the tolerance.  The integrator therefore
switches, like LSODA, between Dormand-Prince and the L-stable, stiffly accurate Rosenbrock
method ROS34PW2 (Rang & Angermann 2005; order 3, embedded 2) with a finite-difference Jacobian:
 * DP5 -> Rosenbrock when Hairer's stiffness test (h |lambda| > 3.25, estimated from the last
   two stages of each accepted step) holds, at steps below STIFF_FRACTION of the largest step,
   on STIFF_STEPS accepted steps in a row;
 * Rosenbrock -> DP5 when a contact starts or ends (an impact is what DP5 resolves best), or
   when DP5's stable step (3.3 over the Jacobian's spectral radius, by power iteration) is
   twice that fraction again.
ROS34PW2 is a W-method (its order holds with an inexact Jacobian): one Jacobian serves JAC_REUSE
accepted steps, or until a step is rejected.  The same onset location and latches serve both
methods.  A run that never turns stiff is integrated exactly as by DP5 alone.  The method, the
stiffness counters and the Jacobian are discrete states (`mode`, `Jm`), saved with the rest.
"""

from __future__ import annotations

import math

import numpy as np
from .jit import njit

from .dynamics import AUX_PER_JOINT, AUX_SIZE, G_CL1, G_FLOOR, G_LB, G_ONSET, G_RB, G_STIFF, evaluate
from .wear import G_WEVOLVE, G_WSTART, WEAR_POINT, lay_points, note_point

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

ST_STEPS, ST_REJECTS, ST_ONSETS, ST_EVALS, ST_RETRIES, ST_STIFF_STEPS, ST_JACOBIANS = 0, 1, 2, 3, 4, 5, 6
STATS_SIZE = 7

# ROS34PW2: stage increments k_i solve (I - h g J) k_i = h f(y + sum_j a_ij k_j) + h J sum_j g_ij k_j
RG = 0.435866521508459
RA21 = 0.87173304301691801
RA31, RA32 = 0.84457060015369423, -0.11299064236484185
RA43 = 1.0  # RA41 = RA42 = 0
RG21 = -0.87173304301691801
RG31, RG32 = -0.90338057013044082, 0.054180672388095326
RG41, RG42, RG43 = 0.24212380706095346, -1.2232505839045147, 0.54526025533510214
RB1, RB2, RB3, RB4 = 0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459
# b - b_hat: the embedded second-order solution's difference
RE1, RE2, RE3, RE4 = (0.24212380706095346 - 0.37810903145819369, -1.2232505839045147 + 0.096042292212423178,
                      1.5452602553351020 - 0.5, 0.435866521508459 - 0.2179332607542295)

# mode: the method (0 DP5, 1 Rosenbrock), stiff and non-stiff DP5 steps in a row, and the accepted
# steps since the Jacobian was formed (-1: none)
M_METHOD, M_STIFF, M_NONSTIFF, M_JAC_AGE = 0, 1, 2, 3
MODE_SIZE = 4
# ROS34PW2 is a W-method: it keeps its order with an inexact Jacobian, so one serves several steps
JAC_REUSE = 8
STIFF_STEPS = 15  # Hairer's DOPRI5: 15 stiff steps in a row make a problem stiff ...
NONSTIFF_STEPS = 6  # ... and 6 non-stiff ones clear the count
# A Rosenbrock step costs 4 evaluations and a share of a Jacobian (N evaluations every JAC_REUSE
# steps), a DP5 step 6: DP5 held by stability to steps below this fraction of max_step is the
# dearer one
STIFF_FRACTION = 0.2


# --- step control shared with the monolithic reference (flapcosim.paper.monolithic), which runs the
# DP5 loop on a larger state.  The RK stages stay in each loop: they call the right-hand side, and a
# jitted loop taking it as an argument misses numba's cache in every new process (numba 0.68 keys
# the cache on the function object), while the FMU's start-up needs that cache ---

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
def _rms_norm(e, y, ynew, atol, rtol):
    """RMS of e over the tolerances (1e10 when not finite)."""
    N = y.shape[0]
    err = 0.0
    for i in range(N):
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        r = e[i] / sc
        err += r * r
    err = math.sqrt(err / N)
    if not math.isfinite(err):
        err = 1e10
    return err


@njit(cache=True)
def _lu_factor(A, piv):
    """LU with partial pivoting in place (piv: row order)."""
    n = A.shape[0]
    for i in range(n):
        piv[i] = i
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for k in range(n):
                A[c, k], A[p, k] = A[p, k], A[c, k]
            piv[c], piv[p] = piv[p], piv[c]
        if A[c, c] != 0.0:
            for r in range(c + 1, n):
                f = A[r, c] / A[c, c]
                A[r, c] = f
                if f != 0.0:
                    for k in range(c + 1, n):
                        A[r, k] -= f * A[c, k]


@njit(cache=True)
def _lu_solve(LU, piv, b, x):
    n = LU.shape[0]
    for i in range(n):
        s = b[piv[i]]
        for k in range(i):
            s -= LU[i, k] * x[k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= LU[i, k] * x[k]
        x[i] = s / LU[i, i]


@njit(cache=True)
def next_step_order3(h, h_prop, err, clipped):
    """next_step for the Rosenbrock method, whose embedded solution is of order 2."""
    fac = 5.0 if err < 1e-10 else min(5.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
    if clipped:
        return max(h_prop, h * fac) if fac >= 1.0 else min(h_prop, h * fac)
    return h * fac


@njit(cache=True)
def _jacobian(y, f0, u_nut, u_load, G, cb, om, sl, flags, vd0, Jm, aux_tmp):
    """Forward-difference Jacobian of evaluate at y (f0 = f(y)) into Jm; contact latches held."""
    N = y.shape[0]
    yp = y.copy()
    for j in range(N):
        # sqrt(eps) relative, at least 1.5e-10 (m, rad, m/s): far below the clearances' micrometres
        d = 1.5e-8 * max(abs(y[j]), 1e-2)
        yp[j] = y[j] + d
        fp = evaluate(yp, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp)
        yp[j] = y[j]
        for i in range(N):
            Jm[i, j] = (fp[i] - f0[i]) / d


@njit(cache=True)
def _spectral_radius(Jm):
    """|lambda|max of Jm by power iteration (geometric mean of the growth over the iterations)."""
    N = Jm.shape[0]
    v = np.ones(N) / math.sqrt(N)
    w = np.empty(N)
    logsum = 0.0
    iters = 12
    for _ in range(iters):
        nrm = 0.0
        for i in range(N):
            s = 0.0
            for j in range(N):
                s += Jm[i, j] * v[j]
            w[i] = s
            nrm += s * s
        nrm = math.sqrt(nrm)
        if nrm == 0.0 or not math.isfinite(nrm):
            return 0.0 if nrm == 0.0 else 1e300
        logsum += math.log(nrm)
        for i in range(N):
            v[i] = w[i] / nrm
    return math.exp(logsum / iters)


@njit(cache=True)
def _ros_stage(yt, gk, h, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, rhs, k):
    """One Rosenbrock stage: k solves (I - h g J) k = h (f(yt) + J gk), W holding the LU of I - h g J."""
    N = yt.shape[0]
    f = evaluate(yt, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp)
    for i in range(N):
        s = 0.0
        for j in range(N):
            s += Jm[i, j] * gk[j]
        rhs[i] = h * (f[i] + s)
    _lu_solve(W, piv, rhs, k)


@njit(cache=True)
def _ros_step(y, h, f0, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, ynew, err_vec):
    """One ROS34PW2 step from y (f0 = f(y), Jm = its Jacobian) into ynew; err_vec = the error estimate.

    Returns False when the iteration matrix is singular."""
    N = y.shape[0]
    hg = h * RG
    for i in range(N):
        for j in range(N):
            W[i, j] = -hg * Jm[i, j]
        W[i, i] += 1.0
    _lu_factor(W, piv)
    for i in range(N):
        if W[i, i] == 0.0:
            return False
    k1 = np.empty(N)
    k2 = np.empty(N)
    k3 = np.empty(N)
    k4 = np.empty(N)
    rhs = np.empty(N)
    yt = np.empty(N)
    gk = np.empty(N)
    # stage 1
    for i in range(N):
        rhs[i] = h * f0[i]
    _lu_solve(W, piv, rhs, k1)
    # stages 2-4: the argument yt and the Jacobian's correction gk from the stages before
    for i in range(N):
        yt[i] = y[i] + RA21 * k1[i]
        gk[i] = RG21 * k1[i]
    _ros_stage(yt, gk, h, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, rhs, k2)
    for i in range(N):
        yt[i] = y[i] + RA31 * k1[i] + RA32 * k2[i]
        gk[i] = RG31 * k1[i] + RG32 * k2[i]
    _ros_stage(yt, gk, h, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, rhs, k3)
    for i in range(N):
        yt[i] = y[i] + RA43 * k3[i]
        gk[i] = RG41 * k1[i] + RG42 * k2[i] + RG43 * k3[i]
    _ros_stage(yt, gk, h, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, rhs, k4)
    for i in range(N):
        ynew[i] = y[i] + RB1 * k1[i] + RB2 * k2[i] + RB3 * k3[i] + RB4 * k4[i]
        err_vec[i] = RE1 * k1[i] + RE2 * k2[i] + RE3 * k3[i] + RE4 * k4[i]
    return True


@njit(cache=True)
def advance(t, t_end, y, h, flags, vd0, mode, Jm, u_nut, u_load, G, cb, om, sl, atol, rtol, hmax, stats, aux):
    """Integrate y from t to t_end in place (Jm: the Rosenbrock method's Jacobian, kept between
    calls while mode[M_JAC_AGE] >= 0). Returns (t, next h, ok, the wear's contact points: the
    buffer of wear.note_point and their count)."""
    N = y.shape[0]
    aux_new = np.zeros(AUX_SIZE)
    aux_tmp = np.zeros(AUX_SIZE)
    k1 = evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux)
    stats[ST_EVALS] += 1
    retries = 0
    hmin = 1e-14 * max(1.0, abs(t_end))
    yt = np.empty(N)
    ynew = np.empty(N)
    W = np.empty((N, N))
    piv = np.empty(N, dtype=np.int64)
    err_vec = np.empty(N)
    wearing = G[G_WEVOLVE] > 0.5
    owed = 0.0  # the trapezoid's weight [s] owed to the point aux holds (the last accepted step's end)
    wbuf = np.empty(8 * WEAR_POINT if wearing else 0)  # the contact points wear is laid at (wear.py)
    npts = 0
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
        if mode[M_METHOD] == 1 and (mode[M_JAC_AGE] < 0 or mode[M_JAC_AGE] >= JAC_REUSE):
            _jacobian(y, k1, u_nut, u_load, G, cb, om, sl, flags, vd0, Jm, aux_tmp)
            stats[ST_JACOBIANS] += 1
            stats[ST_EVALS] += N
            mode[M_JAC_AGE] = 0
            if 3.3 / _spectral_radius(Jm) > 2.0 * STIFF_FRACTION * hmax:  # DP5's stable step is long again
                mode[:] = 0
                mode[M_JAC_AGE] = -1
        stiff_method = mode[M_METHOD] == 1
        hlamb = 0.0
        if stiff_method:
            if not _ros_step(y, h, k1, Jm, W, piv, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_tmp, ynew,
                             err_vec):
                return t, h, False, wbuf, npts
            k7 = evaluate(ynew, u_nut, u_load, G, cb, om, sl, flags, vd0, aux_new)
            stats[ST_EVALS] += 4
            err = _rms_norm(err_vec, y, ynew, atol, rtol)
            expo = -1.0 / 3.0  # the embedded solution is of order 2
        else:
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
            expo = -0.2
            # Hairer's stiffness test: |lambda| ~ |k7 - k6| / |ynew - yt| (the last two stage points)
            num = 0.0
            den = 0.0
            for i in range(N):
                num += (k7[i] - k6[i]) ** 2
                den += (ynew[i] - yt[i]) ** 2
            if den > 0.0:
                hlamb = h * math.sqrt(num / den)
        if err > 1.0:
            stats[ST_REJECTS] += 1
            if stiff_method and mode[M_JAC_AGE] > 0:
                mode[M_JAC_AGE] = JAC_REUSE  # an old Jacobian may be why: a fresh one for the retry
            h = h * max(0.2, 0.9 * err ** expo)
            if h < hmin:
                return t, h, False, wbuf, npts
            continue
        hon = onset_step(h, G, flags, aux, aux_new)  # a contact onset inside the step: land on it
        if hon < h and retries < 30:
            retries += 1
            stats[ST_RETRIES] += 1
            h = hon
            continue
        # accept
        retries = 0
        if wearing:  # Archard wear over the step (trapezoidal), into the profiles packed in G (wear.py):
            # its start point with its own half and the half of the step that ended there
            half = 0.5 * h if t >= G[G_WSTART] else 0.0
            if owed + half > 0.0:
                wbuf = note_point(wbuf, npts, aux, owed + half)
                npts += 1
            owed = half  # the end point's: noted with the next step's half, or below
        t = t_end if last else t + h
        for i in range(N):
            y[i] = ynew[i]
        changed, onsets = latch_contacts(G, flags, vd0, aux_new)
        stats[ST_ONSETS] += onsets
        for i in range(AUX_SIZE):
            aux[i] = aux_new[i]
        if changed:
            if owed > 0.0:  # the next step starts from this state re-evaluated under the new latches
                wbuf = note_point(wbuf, npts, aux, owed)
                npts += 1
                owed = 0.0
            k1 = evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux)
            stats[ST_EVALS] += 1
        else:
            k1 = k7
        stats[ST_STEPS] += 1
        if stiff_method:
            stats[ST_STIFF_STEPS] += 1
            h = next_step_order3(h, h_prop, err, clipped)
            mode[M_JAC_AGE] += 1
            if changed:  # an impact or a separation: back to DP5
                mode[:] = 0
                mode[M_JAC_AGE] = -1
        else:
            h = next_step(h, h_prop, err, clipped)
            if hlamb > 3.25 and h < STIFF_FRACTION * hmax and G[G_STIFF] > 0.5:
                mode[M_NONSTIFF] = 0
                mode[M_STIFF] += 1
                if mode[M_STIFF] >= STIFF_STEPS:
                    mode[M_METHOD], mode[M_STIFF], mode[M_JAC_AGE] = 1, 0, -1
            else:
                mode[M_NONSTIFF] += 1
                if mode[M_NONSTIFF] >= NONSTIFF_STEPS:
                    mode[M_STIFF] = 0
    if owed > 0.0:
        wbuf = note_point(wbuf, npts, aux, owed)
        npts += 1
    return t, h, True, wbuf, npts


@njit(cache=True)
def advance_or_keep(t, t_end, y, h, flags, vd0, mode, Jm, u_nut, u_load, G, cb, om, sl, atol, rtol, hmax, stats,
                    aux):
    """advance on copies of the state, committed only if the step succeeds with a finite state
    (the state is then unchanged by a failure).  Returns (next h, ok).  The worn profiles (in G,
    wear.py) are state too: the wear of the step is laid on them only when it is committed."""
    yw, fw, vw, mw, jw, aw = y.copy(), flags.copy(), vd0.copy(), mode.copy(), Jm.copy(), aux.copy()
    _, hn, ok, wbuf, npts = advance(t, t_end, yw, h, fw, vw, mw, jw, u_nut, u_load, G, cb, om, sl, atol, rtol,
                                    hmax, stats, aw)
    if ok:
        for i in range(yw.shape[0]):
            if not math.isfinite(yw[i]):
                ok = False
    if ok:
        y[:] = yw
        flags[:] = fw
        vd0[:] = vw
        mode[:] = mw
        Jm[:, :] = jw
        aux[:] = aw
        if npts:
            lay_points(G, G_CL1, G_RB, G_LB, wbuf, npts)
    return hn, ok
