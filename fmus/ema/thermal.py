"""Lumped thermal network of the EMA: winding, stator iron, rotor (magnets + integrated screw), housing.

    C_w T_w' = P_w - (T_w - T_s)/R_ws
    C_s T_s' = P_s + (T_w - T_s)/R_ws + (T_r - T_s)/R_rs - (T_s - T_h)/R_sh
    C_r T_r' = P_r - (T_r - T_s)/R_rs - (T_r - T_h)/R_rh
    C_h T_h' = P_h + (T_s - T_h)/R_sh + (T_r - T_h)/R_rh - (T_h - T_a)/R_ha

P_w = copper loss, P_s = iron loss, P_r = the PRSM's friction (its screw is the rotor), P_h = the
structural damping of the PRSM contact and the anchorage; the inverter's loss heats the drive
electronics, not this network.  Linear: the RK4 of the kernel conserves sum C_i T_i to rounding.
`matrices`, `steady_state` and `solve` are the same network in matrix form, exactly solved, for
tests and for the duty-cycle study's extrapolation over many cycles.
"""

import numpy as np

from .jit import njit
from .parameters import (P_CH, P_CR, P_CS, P_CW, P_RHA, P_RRH, P_RRS, P_RSH, P_RWS, P_TAMB)

NODES = ("winding", "stator", "rotor", "housing")
NT = 4


@njit(cache=True)
def network_derivatives(tw, ts, tr, th, pw, ps, pr, ph, p, out, i0):
    """out[i0:i0+4] = (T_w', T_s', T_r', T_h'); returns the heat flow to ambient [W]."""
    q_ws = (tw - ts) / p[P_RWS]
    q_rs = (tr - ts) / p[P_RRS]
    q_sh = (ts - th) / p[P_RSH]
    q_rh = (tr - th) / p[P_RRH]
    q_ha = (th - p[P_TAMB]) / p[P_RHA]
    out[i0] = (pw - q_ws) / p[P_CW]
    out[i0 + 1] = (ps + q_ws + q_rs - q_sh) / p[P_CS]
    out[i0 + 2] = (pr - q_rs - q_rh) / p[P_CR]
    out[i0 + 3] = (ph + q_sh + q_rh - q_ha) / p[P_CH]
    return q_ha


def matrices(p):
    """(C, G, g_amb): C T' = P - G T + g_amb T_a for the packed parameters p (node order NODES)."""
    g_ws, g_rs, g_sh, g_rh, g_ha = (1.0 / p[i] for i in (P_RWS, P_RRS, P_RSH, P_RRH, P_RHA))
    G = np.array([[g_ws, -g_ws, 0.0, 0.0],
                  [-g_ws, g_ws + g_rs + g_sh, -g_rs, -g_sh],
                  [0.0, -g_rs, g_rs + g_rh, -g_rh],
                  [0.0, -g_sh, -g_rh, g_sh + g_rh + g_ha]])
    C = np.array([p[P_CW], p[P_CS], p[P_CR], p[P_CH]])
    g_amb = np.array([0.0, 0.0, 0.0, g_ha])
    return C, G, g_amb


def steady_state(p, losses):
    """Node temperatures [K] for constant node losses (P_w, P_s, P_r, P_h) [W]."""
    C, G, g_amb = matrices(p)
    return np.linalg.solve(G, np.asarray(losses, dtype=float) + g_amb * p[P_TAMB])


def time_constants(p):
    """The network's time constants [s], longest first: 1 / eigenvalues of C^-1 G."""
    C, G, _ = matrices(p)
    s = 1.0 / np.sqrt(C)
    lam = np.linalg.eigvalsh(s[:, None] * G * s[None, :])  # symmetric similar of C^-1 G
    return np.sort(1.0 / lam)[::-1]


def solve(p, t0_nodes, losses, t):
    """Exact node temperatures after t seconds of constant losses from t0_nodes (modal solution)."""
    C, G, _ = matrices(p)
    t_inf = steady_state(p, losses)
    s = 1.0 / np.sqrt(C)
    lam, v = np.linalg.eigh(s[:, None] * G * s[None, :])
    z0 = v.T @ ((np.asarray(t0_nodes, dtype=float) - t_inf) / s)
    return t_inf + s * (v @ (z0 * np.exp(-lam * t)))
