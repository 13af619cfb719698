"""Equations of motion of the planar linkage (numba kernel): y' = f(t, y, u).

Coordinates q (n = 10 + k):
  0 psi    EMA housing angle about BH1 (absolute)     1 s    rod extension along the EMA axis
  2,3,4    auxiliary lever arm x3, y3 (its J3 hole), phi (absolute angle of the output arm)
  5..8     auxiliary rod end positions rA (eye at J2), rB (eye at J4)
  9..8+k   modal amplitudes of the flexible auxiliary rod (k = 0 when rigid)
  9+k      theta, absolute angle of the lever arm / shaft / disk
State y = [q, q', x_d] with x_d the integral of the nut velocity (the drive's set point).

Joint Jj joins a bearing and a journal: J1 rod eye / lever pin 1, J2 rod eye A / lever
pin 2, J3 ground (BH2) / lever hole, J4 rod eye B / lever-arm pin.  An ideal joint is the
constraint p_journal - p_bearing = 0 (multiplier = force on the journal) with Baumgarte
drift control; a clearance joint is the contact force element of contact_force.py.  The
housing pivot, the prismatic guide and the shaft bearings are built into the coordinates.

Gravity (optional, vector g in the mechanism plane): the weights of the EMA housing (pivoting
on BH1, CG on its axis), the actuating rod, the auxiliary lever (CG at J3) and the auxiliary rod
(half its mass at each end, on the rigid motion; its load on the bending modes is neglected).
The lever arm / shaft / disk CG is on the shaft axis, so gravity gives the shaft no torque.

The drive is compliant: F_d = k_d (x_d - s) + c_d (v_nut - s'), the rod_force output.
Rigid rod: distance constraint |rB - rA| = L.  Flexible rod: end positions + Craig-Bampton
modes in the chord frame (axial stretch spring EA/L, bending modes); the velocity terms
of the rotating chord frame are neglected (the coupler of the parallelogram barely rotates).

Solution: M a = Q + J^T lambda, J a = gamma_hat, by the Schur complement with the
block-diagonal M (dense only for the auxiliary rod block).
"""

from __future__ import annotations

import math

import numpy as np
from .jit import njit

from .contact_force import normal_force, tangential_force
from .wear import AUX_WEAR, AUX_WEAR_END, G_WREAD, note_contact, wear_figures, worn_clearance

# --- layout of the packed parameter array G ---
G_A, G_B, G_GAMMA, G_C, G_L, G_D0, G_P1X, G_P1Y, G_O4X, G_O4Y, G_ACT = range(11)
G_MROD, G_IROD, G_IH, G_M3, G_I3, G_ISH = range(11, 17)
G_KD, G_CD, G_TC, G_KH, G_TH0 = range(17, 22)
G_CL1 = 22  # 22..25 clearances J1..J4
G_RB, G_LB, G_ESTAR, G_CR, G_NEXP, G_FLOOR, G_CF, G_V0, G_V1, G_MODEL = range(26, 36)
G_FLEX, G_KAX, G_CAX, G_ZETA, G_BAUM, G_MAA, G_MAB, G_MBB, G_ONSET = range(36, 45)
G_GX, G_GY, G_MH, G_DH = range(45, 49)  # gravity vector in the mechanism frame; EMA housing mass, BH1->CG
G_STIFF = 49  # 1: the integrator may switch to its stiff method (integrator.py)
G_SIZE = 50  # the wear block and the worn profiles follow (wear.py)

# --- layout of the aux output array ---
AUX_PER_JOINT = 6  # delta, eccentricity, |F|, Fx, Fy (force on the journal), delta_dot
AUX_THDD = 24
AUX_FDRIVE = 25
assert AUX_WEAR == 26  # the wear block of aux follows (wear.py)
AUX_SIZE = AUX_WEAR_END

PSI, S, X3, Y3, PHI, XA, YA, XB, YB, ETA = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9


@njit(cache=True)
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True)
def _chol_factor(A, nb):
    """Lower Cholesky factor of the small SPD matrix A (size nb)."""
    L = np.zeros((nb, nb))
    for i in range(nb):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    return L


@njit(cache=True)
def _chol_apply(L, x, nb):
    """Solve L L^T x = b in place (x holds b on entry)."""
    for i in range(nb):
        s = x[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(nb - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, nb):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@njit(cache=True)
def _gauss_solve(A, x, m):
    """Dense solve with partial pivoting (the m x m Schur complement) in place: x holds b on entry, A
    is overwritten."""
    for c in range(m):
        p = c
        for r in range(c + 1, m):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for k in range(m):
                A[c, k], A[p, k] = A[p, k], A[c, k]
            x[c], x[p] = x[p], x[c]
        for r in range(c + 1, m):
            f = A[r, c] / A[c, c]
            if f != 0.0:
                for k in range(c, m):
                    A[r, k] -= f * A[c, k]
                x[r] -= f * x[c]
    for r in range(m - 1, -1, -1):
        s = x[r]
        for k in range(r + 1, m):
            s -= A[r, k] * x[k]
        x[r] = s / A[r, r]
    return x


@njit(cache=True)
def _mass_solve(diag, Lr, nr, rhs, n, out):
    """out = M^-1 rhs: diagonal entries (NaN inside the rod block) and the rod block's Cholesky factor Lr."""
    for i in range(n):
        if i < XA or i >= XA + nr:
            out[i] = rhs[i] / diag[i]
        else:
            out[i] = rhs[i]
    xr = out[XA:XA + nr]
    _chol_apply(Lr, xr, nr)


@njit(cache=True)
def _mass_solve_row(diag, Lr, nr, J, X, r, n):
    """X[r] = M^-1 J[r] (as _mass_solve, without the row views: its zeros stay zero)."""
    for i in range(n):
        if i < XA or i >= XA + nr:
            if J[r, i] != 0.0:
                X[r, i] = J[r, i] / diag[i]
        else:
            X[r, i] = J[r, i]
    for i in range(nr):
        s = X[r, XA + i]
        for k in range(i):
            s -= Lr[i, k] * X[r, XA + k]
        X[r, XA + i] = s / Lr[i, i]
    for i in range(nr - 1, -1, -1):
        s = X[r, XA + i]
        for k in range(i + 1, nr):
            s -= Lr[k, i] * X[r, XA + k]
        X[r, XA + i] = s / Lr[i, i]


@njit(cache=True)
def _bearing_moment_on_rod(Q, mb, nx, ny, ell, slopes, k):
    """The friction moment mb at a rod eye, carried by the rod: a force couple across its two ends
    (rigid motion) plus its work on the bending modes through the end slopes."""
    Q[XA] -= mb * nx / ell
    Q[YA] -= mb * ny / ell
    Q[XB] += mb * nx / ell
    Q[YB] += mb * ny / ell
    for i in range(k):
        Q[ETA + i] += mb * slopes[i]


@njit(cache=True)
def _contact(G, j, pbx, pby, vbx, vby, wb, ab, pjx, pjy, vjx, vjy, wj, aj, flag, vd0, aux):
    """Force on the journal (Fx, Fy) at the contact point, moments on journal and bearing
    (ab, aj: the angles of the bearing's and the journal's body, for their worn profiles)."""
    clr = G[G_CL1 + j]
    rb = G[G_RB]
    rj = rb - clr
    ex = pjx - pbx
    ey = pjy - pby
    e = math.sqrt(ex * ex + ey * ey)
    worn = G[G_WREAD + 2 * j] > 0.5 or G[G_WREAD + 2 * j + 1] > 0.5  # a profile to read or wear (wear.py)
    if worn:
        clr = worn_clearance(G, j, clr, ex, ey, e, ab, aj, aux)
    delta = e - clr
    base = j * AUX_PER_JOINT
    aux[base + 0] = delta
    aux[base + 1] = e
    if delta <= 0.0 or e == 0.0:
        aux[base + 2] = 0.0
        aux[base + 3] = 0.0
        aux[base + 4] = 0.0
        aux[base + 5] = 0.0
        return 0.0, 0.0, 0.0, 0.0
    nx = ex / e
    ny = ey / e
    tx = -ny
    ty = nx
    dd = (vjx - vbx) * nx + (vjy - vby) * ny
    aux[base + 5] = dd
    if flag:
        d0 = vd0
    else:  # provisional inside a step that is about to be shortened to the onset
        d0 = max(abs(dd), G[G_FLOOR])
    fn = normal_force(int(G[G_MODEL]), delta, dd, d0, clr, rb, rj, G[G_LB], G[G_ESTAR], G[G_CR], G[G_NEXP])
    vrel_x = (vjx - wj * rj * ny) - (vbx - wb * rb * ny)
    vrel_y = (vjy + wj * rj * nx) - (vby + wb * rb * nx)
    vt = vrel_x * tx + vrel_y * ty
    ft = tangential_force(fn, vt, G[G_CF], G[G_V0], G[G_V1])
    fx = -fn * nx + ft * tx
    fy = -fn * ny + ft * ty
    aux[base + 2] = math.sqrt(fx * fx + fy * fy)
    aux[base + 3] = fx
    aux[base + 4] = fy
    if worn:
        note_contact(j, fn, vt, clr, delta, aux)
    return fx, fy, rj * ft, -rb * ft


@njit(cache=True)
def evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux):
    """dy/dt for state y; fills aux (joint data, shaft acceleration, drive force)."""
    k = om.shape[0]
    n = 10 + k
    TH = 9 + k
    q = y[:n]
    v = y[n:2 * n]
    dy = np.empty(2 * n + 1)
    Q = np.zeros(n)
    diag = np.ones(n)

    a, b, gam, c = G[G_A], G[G_B], G[G_GAMMA], G[G_C]
    d0 = G[G_D0]
    psi, s = q[PSI], q[S]
    dpsi, ds = v[PSI], v[S]
    ux, uy = math.cos(psi), math.sin(psi)
    upx, upy = -uy, ux
    ext = d0 + s
    pEx, pEy = G[G_P1X] + ext * ux, G[G_P1Y] + ext * uy
    vEx, vEy = ext * dpsi * upx + ds * ux, ext * dpsi * upy + ds * uy
    # housing + rod (Lagrangian of the slider in the rotating guide)
    mr = G[G_MROD]
    dc = ext - 0.5 * G[G_ACT]
    diag[PSI] = G[G_IH] + G[G_IROD] + mr * dc * dc
    diag[S] = mr
    Q[PSI] += -2.0 * mr * dc * ds * dpsi
    Q[S] += mr * dc * dpsi * dpsi
    fdrive = G[G_KD] * (y[2 * n] - s) + G[G_CD] * (u_nut - ds)
    Q[S] += fdrive
    gx, gy = G[G_GX], G[G_GY]
    g_ax, g_tr = gx * ux + gy * uy, gx * upx + gy * upy  # along / across the EMA axis
    Q[PSI] += (G[G_MH] * G[G_DH] + mr * dc) * g_tr
    Q[S] += mr * g_ax
    # auxiliary lever
    x3, y3, phi = q[X3], q[Y3], q[PHI]
    dx3, dy3, dphi = v[X3], v[Y3], v[PHI]
    diag[X3] = G[G_M3]
    diag[Y3] = G[G_M3]
    diag[PHI] = G[G_I3]
    Q[X3] += G[G_M3] * gx
    Q[Y3] += G[G_M3] * gy
    r1x, r1y = a * math.cos(phi - gam), a * math.sin(phi - gam)
    r2x, r2y = b * math.cos(phi), b * math.sin(phi)
    p1Lx, p1Ly = x3 + r1x, y3 + r1y
    p2Lx, p2Ly = x3 + r2x, y3 + r2y
    v1Lx, v1Ly = dx3 - dphi * r1y, dy3 + dphi * r1x
    v2Lx, v2Ly = dx3 - dphi * r2y, dy3 + dphi * r2x
    # auxiliary rod
    xA, yA, xB, yB = q[XA], q[YA], q[XB], q[YB]
    dxA, dyA, dxB, dyB = v[XA], v[YA], v[XB], v[YB]
    ddx, ddy = xB - xA, yB - yA
    ell = math.sqrt(ddx * ddx + ddy * ddy)
    tx, ty = ddx / ell, ddy / ell
    nx, ny = -ty, tx
    dvx, dvy = dxB - dxA, dyB - dyA
    dbeta = (nx * dvx + ny * dvy) / ell
    beta = math.atan2(ddy, ddx)  # the chord's angle: the frame of the rod eyes' worn profiles
    wA = dbeta
    wB = dbeta
    # rod weight on its ends: rows of the rigid-motion mass matrix times g
    Q[XA] += (G[G_MAA] + G[G_MAB]) * gx
    Q[YA] += (G[G_MAA] + G[G_MAB]) * gy
    Q[XB] += (G[G_MBB] + G[G_MAB]) * gx
    Q[YB] += (G[G_MBB] + G[G_MAB]) * gy
    nr = 4 + k
    Mr = np.zeros((nr, nr))
    Mr[0, 0] = Mr[1, 1] = G[G_MAA]
    Mr[2, 2] = Mr[3, 3] = G[G_MBB]
    Mr[0, 2] = Mr[2, 0] = Mr[1, 3] = Mr[3, 1] = G[G_MAB]
    for i in range(k):
        cAx = cb[0, i] * tx + cb[1, i] * nx
        cAy = cb[0, i] * ty + cb[1, i] * ny
        cBx = cb[2, i] * tx + cb[3, i] * nx
        cBy = cb[2, i] * ty + cb[3, i] * ny
        Mr[0, 4 + i] = Mr[4 + i, 0] = cAx
        Mr[1, 4 + i] = Mr[4 + i, 1] = cAy
        Mr[2, 4 + i] = Mr[4 + i, 2] = cBx
        Mr[3, 4 + i] = Mr[4 + i, 3] = cBy
        Mr[4 + i, 4 + i] = 1.0
        wA += sl[0, i] * v[ETA + i]
        wB += sl[1, i] * v[ETA + i]
        Q[ETA + i] -= om[i] * om[i] * q[ETA + i] + 2.0 * G[G_ZETA] * om[i] * v[ETA + i]
    if G[G_FLEX] > 0.5:
        dell = tx * dvx + ty * dvy
        fax = G[G_KAX] * (ell - G[G_L]) + G[G_CAX] * dell  # tension
        Q[XA] += fax * tx
        Q[YA] += fax * ty
        Q[XB] -= fax * tx
        Q[YB] -= fax * ty
    # shaft
    th, dth = q[TH], v[TH]
    diag[TH] = G[G_ISH]
    r4x, r4y = c * math.cos(th), c * math.sin(th)
    p4x, p4y = G[G_O4X] + r4x, G[G_O4Y] + r4y
    v4x, v4y = -dth * r4y, dth * r4x
    Q[TH] += u_load + G[G_TC] - G[G_KH] * (th - G[G_TH0])

    # --- clearance joints: contact forces; ideal joints: constraint rows ---
    mmax = 9
    J = np.zeros((mmax, n))
    gam_v = np.zeros(mmax)
    phi_v = np.zeros(mmax)
    m = 0
    # J1: bearing = rod eye, journal = lever pin 1
    if G[G_CL1 + 0] > 0.0:
        fx, fy, mj, mb = _contact(G, 0, pEx, pEy, vEx, vEy, dpsi, psi, p1Lx, p1Ly, v1Lx, v1Ly, dphi, phi, flags[0], vd0[0], aux)
        Q[X3] += fx
        Q[Y3] += fy
        Q[PHI] += _cross(r1x, r1y, fx, fy) + mj
        Q[PSI] += _cross(pEx - G[G_P1X], pEy - G[G_P1Y], -fx, -fy) + mb
        Q[S] += -(ux * fx + uy * fy)
    else:
        for r in range(2):
            J[m + r, X3 + r] = 1.0
            J[m + r, PHI] = -r1y if r == 0 else r1x
            J[m + r, PSI] = -(ext * (upx if r == 0 else upy))
            J[m + r, S] = -(ux if r == 0 else uy)
        # gamma = -(a_vel(journal) - a_vel(bearing))
        avJx, avJy = -dphi * dphi * r1x, -dphi * dphi * r1y
        avBx = 2.0 * ds * dpsi * upx - ext * dpsi * dpsi * ux
        avBy = 2.0 * ds * dpsi * upy - ext * dpsi * dpsi * uy
        gam_v[m] = -(avJx - avBx)
        gam_v[m + 1] = -(avJy - avBy)
        phi_v[m] = p1Lx - pEx
        phi_v[m + 1] = p1Ly - pEy
        m += 2
    # J2: bearing = rod end A, journal = lever pin 2
    if G[G_CL1 + 1] > 0.0:
        fx, fy, mj, mb = _contact(G, 1, xA, yA, dxA, dyA, wA, beta, p2Lx, p2Ly, v2Lx, v2Ly, dphi, phi, flags[1], vd0[1], aux)
        Q[X3] += fx
        Q[Y3] += fy
        Q[PHI] += _cross(r2x, r2y, fx, fy) + mj
        Q[XA] -= fx
        Q[YA] -= fy
        _bearing_moment_on_rod(Q, mb, nx, ny, ell, sl[0], k)
    else:
        for r in range(2):
            J[m + r, X3 + r] = 1.0
            J[m + r, PHI] = -r2y if r == 0 else r2x
            J[m + r, XA + r] = -1.0
        gam_v[m] = dphi * dphi * r2x
        gam_v[m + 1] = dphi * dphi * r2y
        phi_v[m] = p2Lx - xA
        phi_v[m + 1] = p2Ly - yA
        m += 2
    # J3: bearing = ground BH2 at the origin, journal = lever hole
    if G[G_CL1 + 2] > 0.0:
        fx, fy, mj, mb = _contact(G, 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, x3, y3, dx3, dy3, dphi, phi, flags[2], vd0[2], aux)
        Q[X3] += fx
        Q[Y3] += fy
        Q[PHI] += mj
    else:
        J[m, X3] = 1.0
        J[m + 1, Y3] = 1.0
        phi_v[m] = x3
        phi_v[m + 1] = y3
        m += 2
    # J4: bearing = rod end B, journal = lever-arm pin
    if G[G_CL1 + 3] > 0.0:
        fx, fy, mj, mb = _contact(G, 3, xB, yB, dxB, dyB, wB, beta, p4x, p4y, v4x, v4y, dth, th, flags[3], vd0[3], aux)
        Q[TH] += _cross(r4x, r4y, fx, fy) + mj
        Q[XB] -= fx
        Q[YB] -= fy
        _bearing_moment_on_rod(Q, mb, nx, ny, ell, sl[1], k)
    else:
        for r in range(2):
            J[m + r, TH] = -r4y if r == 0 else r4x
            J[m + r, XB + r] = -1.0
        gam_v[m] = -(-dth * dth * r4x)
        gam_v[m + 1] = -(-dth * dth * r4y)
        phi_v[m] = p4x - xB
        phi_v[m + 1] = p4y - yB
        m += 2
    # rigid auxiliary rod: 1/2 (|d|^2 - L^2) = 0
    if G[G_FLEX] < 0.5:
        J[m, XA] = -ddx
        J[m, YA] = -ddy
        J[m, XB] = ddx
        J[m, YB] = ddy
        gam_v[m] = -(dvx * dvx + dvy * dvy)
        phi_v[m] = 0.5 * (ell * ell - G[G_L] * G[G_L])
        m += 1

    Lr = _chol_factor(Mr, nr)  # once per evaluation: M is solved for Q and every constraint row
    a0 = np.empty(n)
    _mass_solve(diag, Lr, nr, Q, n, a0)
    acc = a0
    if m > 0:
        wb = G[G_BAUM]
        # J is sparse (2-5 entries a row): its products skip the exact zeros, which add nothing (the
        # sums are the dense loops' with their zero terms left out, the same numbers)
        nz = np.empty((m, n), dtype=np.int64)
        nnz = np.zeros(m, dtype=np.int64)
        MinvJt = np.zeros((m, n))  # row r: M^-1 J_r^T
        for r in range(m):
            for i in range(n):
                if J[r, i] != 0.0:
                    nz[r, nnz[r]] = i
                    nnz[r] += 1
            _mass_solve_row(diag, Lr, nr, J, MinvJt, r, n)
        A = np.empty((m, m))
        rhs = np.empty(m)
        for r in range(m):
            dphi_r = 0.0
            ja0 = 0.0
            for p in range(nnz[r]):
                i = nz[r, p]
                dphi_r += J[r, i] * v[i]
                ja0 += J[r, i] * a0[i]
            rhs[r] = gam_v[r] - 2.0 * wb * dphi_r - wb * wb * phi_v[r] - ja0
            for cidx in range(m):
                sacc = 0.0
                for p in range(nnz[r]):
                    i = nz[r, p]
                    sacc += J[r, i] * MinvJt[cidx, i]
                A[r, cidx] = sacc
        lam = _gauss_solve(A, rhs, m)  # A and rhs are scratch: solved in place
        for i in range(n):  # acc is a0: corrected in place
            sacc = 0.0
            for r in range(m):
                sacc += MinvJt[r, i] * lam[r]
            acc[i] += sacc
        # joint reactions (force on the journal) for the aux output
        r = 0
        for j in range(4):
            if G[G_CL1 + j] <= 0.0:
                base = j * AUX_PER_JOINT
                aux[base + 0] = 0.0
                aux[base + 1] = 0.0
                aux[base + 2] = math.sqrt(lam[r] ** 2 + lam[r + 1] ** 2)
                aux[base + 3] = lam[r]
                aux[base + 4] = lam[r + 1]
                aux[base + 5] = 0.0
                r += 2
    for i in range(n):
        dy[i] = v[i]
        dy[n + i] = acc[i]
    dy[2 * n] = u_nut
    aux[AUX_THDD] = acc[TH]
    aux[AUX_FDRIVE] = fdrive
    return dy


N_OUTPUTS = 17  # model.OUTPUT_NAMES, in that order, up to the wear outputs (wear_outputs)


@njit(cache=True)
def output_vector(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux, out):
    """The FMU outputs at state y and inputs u (model.OUTPUT_NAMES order) into out; fills aux."""
    k = om.shape[0]
    n = 10 + k
    evaluate(y, u_nut, u_load, G, cb, om, sl, flags, vd0, aux)
    out[0] = y[S]
    out[1] = aux[AUX_FDRIVE]
    out[2] = y[9 + k] - G[G_TH0]
    out[3] = y[n + 9 + k]
    out[4] = aux[AUX_THDD]
    for j in range(4):
        b = j * AUX_PER_JOINT
        out[5 + 3 * j] = max(aux[b], 0.0)
        out[6 + 3 * j] = aux[b + 2]
        out[7 + 3 * j] = aux[b + 1]


@njit(cache=True)
def wear_outputs(G, out):
    """The wear outputs (model.OUTPUT_NAMES order, after output_vector's): per joint the volume worn
    off and the deepest points aligned (wear.py); computed only when a master reads one."""
    for j in range(4):
        if G[G_WREAD + 2 * j] > 0.5 or G[G_WREAD + 2 * j + 1] > 0.5:
            out[2 * j], out[2 * j + 1] = wear_figures(G, j, G[G_RB], G[G_RB] - G[G_CL1 + j], G[G_LB])
        else:
            out[2 * j] = 0.0
            out[2 * j + 1] = 0.0
