"""Compiled stepping kernel: discrete three-loop controller + inverter + RK4 substeps.

`advance` moves the EMA from t to t_end with the inputs held.  Controller samples fall on
the fixed grid t0 + k/f_current (k counts current samples; the speed and position loops
run every n-th of them), independent of the caller's communication steps.  Between
samples the continuous dynamics are integrated with classical RK4 substeps no longer than
`solver.max_substep` (and, for the switching inverter, a carrier period / substeps_per_carrier).

Everything that evolves lives in three arrays: x (continuous: power.py's layout, the dynamics,
the node temperatures and the energies), d (discrete floats), k (counters).
"""

import math

import numpy as np
from .jit import njit

from .control import current_pi_step, pi_step
from .dynamics import I_D, I_Q, OMEGA, THETA, V_N, X_H, X_N, prsm_force
from .inverter import leg_average, legs_to_alpha_beta, svpwm_duties
from .parameters import (P_CC, P_CH, P_CR, P_CS, P_CW, P_DTH0, P_DTR0, P_DTS0, P_DTW0, P_FI, P_FPWM, P_FV, P_FX,
                         P_HMAX, P_IMAX, P_KC, P_KII, P_KIV, P_KIX, P_KPI, P_KPV, P_KPX, P_LD, P_LEAD, P_LQ, P_NPWM,
                         P_PN, P_TAMB, P_VDC, P_WMAX, P_X0)
from .pmsm import electromagnetic_torque, inverse_park, park
from .power import E_EL, NX, T_H, T_R, T_S, T_W, full_derivatives, motor_constants, stored_energy

# discrete state d
D_INT_X, D_INT_V, D_INT_D, D_INT_Q, D_W_REF, D_IQ_REF, D_UD, D_UQ, D_DA, D_DB, D_DC, D_T0 = range(12)
# the coupling's memory: the last step's rod_position and its time, the last step's mean nut velocity
D_ROD_X, D_ROD_T, D_VMEAN, D_ROD_V = 12, 13, 14, 15
# the mean powers of the last step (its energies / step): electrical, mechanical, copper, iron, inverter,
# friction, damping (power.py's E_EL..E_DAMP in order)
D_POWER = 16
ND = 23
DISCRETE_NAMES = ("int_position", "int_speed", "int_d", "int_q", "speed_ref", "iq_ref", "u_d", "u_q",
                  "duty_a", "duty_b", "duty_c", "t0", "rod_position", "rod_time",
                  "nut_velocity_mean", "rod_velocity", "power_electrical", "power_mechanical", "loss_copper",
                  "loss_iron", "loss_inverter", "loss_friction", "loss_damping")
# counters k
K_SAMPLE = 0
K_SUBSTEPS = 1  # RK4 substeps taken (a counter for benchmarks; 4 evaluations each)
NK = 2
# outputs y
Y_NAMES = ("nut_velocity", "nut_position", "motor_speed", "motor_angle", "i_d", "i_q", "u_d", "u_q",
           "motor_torque", "prsm_force", "anchorage_deflection", "nut_velocity_mean",
           "power.electrical", "power.mechanical", "loss.copper", "loss.iron", "loss.inverter", "loss.friction",
           "loss.damping", "efficiency", "temperature.winding", "temperature.stator", "temperature.magnet",
           "temperature.housing", "energy.electrical", "energy.mechanical", "energy.copper", "energy.iron",
           "energy.inverter", "energy.friction", "energy.damping", "energy.ambient", "energy.stored",
           "energy.thermal")
NY = len(Y_NAMES)

TWO_PI = 2.0 * math.pi
SQRT3 = math.sqrt(3.0)


def initial_state(p, t0):
    """(x, d, k) at rest at the initial position, first controller sample due at t0."""
    x = np.zeros(NX)
    x[X_N] = p[P_X0]
    x[THETA] = p[P_X0] * TWO_PI / p[P_LEAD]
    x[T_W] = p[P_TAMB] + p[P_DTW0]
    x[T_S] = p[P_TAMB] + p[P_DTS0]
    x[T_R] = p[P_TAMB] + p[P_DTR0]
    x[T_H] = p[P_TAMB] + p[P_DTH0]
    d = np.zeros(ND)
    d[D_T0] = t0
    d[D_ROD_T] = math.nan  # no rod_position seen yet
    d[D_ROD_V] = math.nan
    k = np.zeros(NK, dtype=np.int64)
    return x, d, k


@njit(cache=True)
def controller_sample(x, d, k, cmd, rod_pos, p, mode):
    """One current-loop sample (and the speed / position loops when their turn comes)."""
    ts = 1.0 / p[P_FI]
    n = k[K_SAMPLE]
    nv = int(round(p[P_FI] / p[P_FV]))
    nx = int(round(p[P_FI] / p[P_FX]))
    ratio = TWO_PI / p[P_LEAD]
    if n % nx == 0:
        v_max = p[P_WMAX] / ratio  # speed limit expressed at the nut
        v_ref, d[D_INT_X] = pi_step(cmd - rod_pos, d[D_INT_X], p[P_KPX], p[P_KIX], nx * ts, v_max)
        d[D_W_REF] = v_ref * ratio
    if n % nv == 0:
        d[D_IQ_REF], d[D_INT_V] = pi_step(d[D_W_REF] - x[OMEGA], d[D_INT_V], p[P_KPV], p[P_KIV], nv * ts,
                                          p[P_IMAX])
    u_max = p[P_VDC] / SQRT3
    d[D_UD], d[D_UQ], d[D_INT_D], d[D_INT_Q] = current_pi_step(
        0.0, d[D_IQ_REF], x[I_D], x[I_Q], d[D_INT_D], d[D_INT_Q], p[P_KPI], p[P_KII], ts, u_max)
    if mode == 1:
        # angle advanced by half a sample: the mean rotor angle while this command is held
        th = p[P_PN] * (x[THETA] + 0.5 * ts * x[OMEGA])
        ua, ub = inverse_park(d[D_UD], d[D_UQ], th)
        d[D_DA], d[D_DB], d[D_DC] = svpwm_duties(ua, ub, p[P_VDC])
    k[K_SAMPLE] = n + 1


@njit(cache=True)
def _deriv(x, mode, u1, u2, s, rod_force, p, dx, x0, v0, vr, tau):
    """Derivatives with the inverter's voltages: (u_d, u_q) held (mode 0), or the
    stator-frame (u_alpha, u_beta) of a switching interval turned into dq at the
    current rotor angle (mode 1; s = the legs' on-time over the interval and their duties, for the losses).

    With `coupling.stiffness` / `coupling.damping` (K, C) set, the rod force is not held
    over the step: it follows the nut's motion relative to the rod's, tau seconds into the step,
    from the step-start nut position x0 and velocity v0, the rod moving on at vr (advance):
    rod_force + K (x_n - x0 - vr tau) + C (v_n - v0).  The stiff element across the interface
    (the linkage's drive spring on the 8 kg nut: 1.8 kHz) then acts inside the EMA's substeps
    instead of once per communication step, which is what bounds the stable step otherwise;
    the correction is zero at the step's start, so the master's value is what acts there."""
    kc = p[P_KC]
    cc = p[P_CC]
    if kc != 0.0 or cc != 0.0:
        rod_force = rod_force + kc * (x[X_N] - x0 - vr * tau) + cc * (x[V_N] - v0)
    if mode == 1:
        ud, uq = park(u1, u2, p[P_PN] * x[THETA])
    else:
        ud, uq = u1, u2
    full_derivatives(x, ud, uq, s, rod_force, p, dx)


@njit(cache=True)
def _rk4(x, h, mode, u1, u2, s, rod_force, p, k1, k2, k3, k4, xt, x0, v0, vr, tau):
    _deriv(x, mode, u1, u2, s, rod_force, p, k1, x0, v0, vr, tau)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k1[i]
    _deriv(xt, mode, u1, u2, s, rod_force, p, k2, x0, v0, vr, tau + 0.5 * h)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k2[i]
    _deriv(xt, mode, u1, u2, s, rod_force, p, k3, x0, v0, vr, tau + 0.5 * h)
    for i in range(NX):
        xt[i] = x[i] + h * k3[i]
    _deriv(xt, mode, u1, u2, s, rod_force, p, k4, x0, v0, vr, tau + h)
    for i in range(NX):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def outputs(x, d, p, y):
    """Fill the output vector y from the state."""
    y[0] = x[V_N]
    y[1] = x[X_N]
    y[2] = x[OMEGA]
    y[3] = x[THETA]
    y[4] = x[I_D]
    y[5] = x[I_Q]
    y[6] = d[D_UD]
    y[7] = d[D_UQ]
    _, psi = motor_constants(x, p)
    y[8] = electromagnetic_torque(x[I_D], x[I_Q], p[P_LD], p[P_LQ], p[P_PN], psi)
    y[9] = prsm_force(x, p)
    y[10] = x[X_H]
    y[11] = d[D_VMEAN]
    for i in range(7):
        y[12 + i] = d[D_POWER + i]
    pe = d[D_POWER]
    pm = d[D_POWER + 1]
    # four-quadrant efficiency: output / input of whichever way the power flows, 0 while the DC bus
    # and the load both give or both take
    eff = 0.0
    if pe > 0.0 and pm > 0.0:
        eff = pm / pe
    elif pe < 0.0 and pm < 0.0:
        eff = pe / pm
    y[19] = eff
    for i in range(4):
        y[20 + i] = x[T_W + i]
    for i in range(8):
        y[24 + i] = x[E_EL + i]
    y[32] = stored_energy(x, p)
    y[33] = (p[P_CW] * (x[T_W] - p[P_TAMB]) + p[P_CS] * (x[T_S] - p[P_TAMB]) + p[P_CR] * (x[T_R] - p[P_TAMB])
             + p[P_CH] * (x[T_H] - p[P_TAMB]))


@njit(cache=True)
def advance(x, d, k, t, t_end, cmd, rod_pos, rod_force, p, mode, y):
    """Advance the EMA from t to t_end (inputs held). Returns 0, or 1 on a non-finite state."""
    ts = 1.0 / p[P_FI]
    t0 = d[D_T0]
    tol = 1e-9 * ts
    h_max = p[P_HMAX]
    period = 1.0 / p[P_FPWM]
    if mode == 1:
        h_max = min(h_max, period / p[P_NPWM])
    k1 = np.empty(NX)
    k2 = np.empty(NX)
    k3 = np.empty(NX)
    k4 = np.empty(NX)
    xt = np.empty(NX)
    s = np.empty(6)  # power.inverter_power's: the legs' on-time over a substep and duties (switching model)
    s[3] = -1.0
    e0 = np.empty(7)
    for i in range(7):
        e0[i] = x[E_EL + i]
    t_in = t  # the step's start: the rod-force correction's origin (_deriv)
    x0 = x[X_N]
    v0 = x[V_N]
    # the coupling's rod velocity at the step's start (_deriv): from the rod positions of the last
    # steps, the last step's mean velocity shifted by half a step at the rate it changed; the nut's
    # velocity before there is a rod position to difference
    vr = v0
    if t > d[D_ROD_T]:  # False while D_ROD_T is NaN (no step yet)
        h_last = t - d[D_ROD_T]
        vb = (rod_pos - d[D_ROD_X]) / h_last  # the rod's mean velocity over the last step
        vr = vb
        if math.isfinite(d[D_ROD_V]):  # and the one before: the mean was half a step ago
            vr = vb + 0.5 * (vb - d[D_ROD_V])
        d[D_ROD_V] = vb
    d[D_ROD_X] = rod_pos
    d[D_ROD_T] = t
    while True:
        t_sample = t0 + k[K_SAMPLE] * ts
        if t_sample <= t + tol:
            controller_sample(x, d, k, cmd, rod_pos, p, mode)
            continue
        # a sample within tol of the step's end belongs to the next step, which
        # brings the inputs of that instant: the rule must not depend on how the
        # host rounds its communication times
        t_stop = t_end if t_sample >= t_end - tol else t_sample
        span = t_stop - t
        if span > 0.0:
            n = int(math.ceil(span / h_max - 1e-9))
            if n < 1:
                n = 1
            h = span / n
            k[K_SUBSTEPS] += n
            for i in range(n):
                if mode == 1:
                    ta = t + i * h - t0
                    tb = ta + h
                    sa = leg_average(ta, tb, d[D_DA], period)
                    sb = leg_average(ta, tb, d[D_DB], period)
                    sc = leg_average(ta, tb, d[D_DC], period)
                    s[0] = sa
                    s[1] = sb
                    s[2] = sc
                    s[3] = d[D_DA]
                    s[4] = d[D_DB]
                    s[5] = d[D_DC]
                    ua, ub = legs_to_alpha_beta(sa, sb, sc, p[P_VDC])
                    _rk4(x, h, 1, ua, ub, s, rod_force, p, k1, k2, k3, k4, xt, x0, v0, vr, t + i * h - t_in)
                else:
                    _rk4(x, h, 0, d[D_UD], d[D_UQ], s, rod_force, p, k1, k2, k3, k4, xt, x0, v0, vr,
                         t + i * h - t_in)
        t = t_stop
        if t_stop >= t_end:
            break
    # the nut's exact displacement over the step as a velocity: a velocity-driven linkage that
    # integrates it moves its drive by what the nut moved (nut_velocity_mean)
    if t_end > t_in:
        d[D_VMEAN] = (x[X_N] - x0) / (t_end - t_in)
        for i in range(7):
            d[D_POWER + i] = (x[E_EL + i] - e0[i]) / (t_end - t_in)
    outputs(x, d, p, y)
    for i in range(NX):
        if not math.isfinite(x[i]):
            return 1
    return 0
