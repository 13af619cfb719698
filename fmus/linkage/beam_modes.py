"""Finite-element beam of the auxiliary rod, reduced by Craig-Bampton (the MNF analogue).

Planar Euler-Bernoulli frame elements (axial u, transverse w, rotation r per node).
The interface DOFs are the translations of the two pin-hole nodes (u, w at both
ends); the end rotations stay interior because the pins carry no moment.  The
constraint modes of those four DOFs are the rigid in-plane motions plus a linear
axial stretch (stiffness EA/L); the fixed-interface normal modes are the
pinned-pinned bending modes (and, far above, the fixed-fixed axial ones).

The multibody model uses the two end positions as coordinates (so the rigid-body
part is exact) plus the modal amplitudes; it needs from here:
  m_bb   4x4 reduced mass of (u0, w0, uN, wN) (isotropic: m/6 [[2,1],[1,2]] in u and in w)
  c_b    4 x k coupling mass between those DOFs and the modes (local axes)
  omega  k modal circular frequencies (modes mass-normalised)
  slope  2 x k end rotations per unit modal amplitude (for moments at the pins)
  k_axial  EA/L of the stretch constraint mode
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ReducedBeam:
    length: float
    mass: float
    m_bb: np.ndarray
    c_b: np.ndarray
    omega: np.ndarray
    slope: np.ndarray
    k_axial: float
    shapes: np.ndarray  # (nodes, 2, k): local (u, w) of each node per mode, for plots/tests


def _element(ea, ei, rho_a, le):
    k = np.zeros((6, 6))
    m = np.zeros((6, 6))
    a = ea / le
    k[np.ix_([0, 3], [0, 3])] = a * np.array([[1, -1], [-1, 1]])
    b = ei / le**3
    kb = b * np.array(
        [[12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2],
         [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]]
    )
    idx = [1, 2, 4, 5]
    k[np.ix_(idx, idx)] = kb
    m[np.ix_([0, 3], [0, 3])] = rho_a * le / 6 * np.array([[2, 1], [1, 2]])
    mb = rho_a * le / 420 * np.array(
        [[156, 22 * le, 54, -13 * le], [22 * le, 4 * le**2, 13 * le, -3 * le**2],
         [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le**2, -22 * le, 4 * le**2]]
    )
    m[np.ix_(idx, idx)] = mb
    return k, m


def reduce_beam(length, mass, modulus, diameter, n_elements, n_modes) -> ReducedBeam:
    """Build the FE model of a solid round beam and reduce it (Craig-Bampton)."""
    area = np.pi * diameter**2 / 4
    inertia = np.pi * diameter**4 / 64
    rho_a = mass / length
    ne = int(n_elements)
    le = length / ne
    ndof = 3 * (ne + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    ke, me = _element(modulus * area, modulus * inertia, rho_a, le)
    for e in range(ne):
        s = slice(3 * e, 3 * e + 6)
        K[s, s] += ke
        M[s, s] += me
    last = 3 * ne
    b = [0, 1, last, last + 1]
    i = [d for d in range(ndof) if d not in b]
    Kii, Kib = K[np.ix_(i, i)], K[np.ix_(i, b)]
    Mii = M[np.ix_(i, i)]
    psi = -np.linalg.solve(Kii, Kib)  # constraint modes, interior part
    k = int(n_modes)
    if k > 0:
        from scipy.linalg import eigh  # only a flexible rod needs modes (and scipy's 0.1 s import)

        w2, phi = eigh(Kii, Mii, subset_by_index=[0, k - 1])
    else:
        # no mode: one zero column keeps the products below, and so the rounding of the
        # constraint-mode block, exactly as they are with one mode
        w2, phi = np.zeros(0), np.zeros((len(i), 1))
    T = np.zeros((ndof, 4 + phi.shape[1]))
    T[b, np.arange(4)] = 1.0
    T[np.ix_(i, range(4))] = psi
    T[np.ix_(i, range(4, 4 + phi.shape[1]))] = phi
    Mr = T.T @ M @ T
    Kr = T.T @ K @ T
    # each mode's sign: positive mid-span transverse deflection (reproducible output)
    full = T[:, 4:4 + k]
    for j in range(k):
        mid = 3 * (ne // 2) + 1
        if full[mid, j] < 0 or (abs(full[mid, j]) < 1e-12 and full[1 + 3, j] < 0):
            full[:, j] *= -1
            Mr[:, 4 + j] *= -1
            Mr[4 + j, :] *= -1
    shapes = np.stack([full[0::3, :], full[1::3, :]], axis=1)
    slope = np.vstack([full[2, :], full[last + 2, :]])
    return ReducedBeam(
        length=length,
        mass=mass,
        m_bb=Mr[:4, :4].copy(),
        c_b=Mr[:4, 4:4 + k].copy(),
        omega=np.sqrt(np.maximum(w2, 0.0)),
        slope=slope,
        k_axial=float(Kr[0, 0]),
        shapes=shapes,
    )
