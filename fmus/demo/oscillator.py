"""Linear two-mass oscillator: subsystem equations and exact solutions.

Mass 1:  m1 x1'' = -k1 x1 - d1 x1' + F
Mass 2:  m2 x2'' = -k2 x2 - d2 x2' - F
Coupling force on mass 1:  F = kc (x2 - x1) + dc (x2' - x1')

Split for co-simulation: OscillatorMass integrates mass 1 with F held over a step;
OscillatorCoupling integrates mass 2 with (x1, v1) held and outputs F.  Both
steps are exact for held inputs (matrix exponential), so any error left in a
co-simulation is the coupling's own.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm


class HeldInputStep:
    """Exact step of x' = A x + B u for u constant over the step."""

    def __init__(self, A, B):
        self.A = np.asarray(A, float)
        self.B = np.asarray(B, float).reshape(len(self.A), -1)
        self._h = None

    def __call__(self, x, u, h):
        if h != self._h:
            n, m = self.B.shape
            aug = np.zeros((n + m, n + m))
            aug[:n, :n] = self.A
            aug[:n, n:] = self.B
            e = expm(aug * h)
            self._phi, self._gamma, self._h = e[:n, :n], e[:n, n:], h
        return self._phi @ x + self._gamma @ np.atleast_1d(u)


def mass_matrices(m1, k1, d1):
    """State (x1, v1), input F."""
    return [[0.0, 1.0], [-k1 / m1, -d1 / m1]], [[0.0], [1.0 / m1]]


def coupling_matrices(m2, k2, d2, kc, dc):
    """State (x2, v2), inputs (x1, v1)."""
    A = [[0.0, 1.0], [-(k2 + kc) / m2, -(d2 + dc) / m2]]
    B = [[0.0, 0.0], [kc / m2, dc / m2]]
    return A, B


def coupling_force(x1, v1, x2, v2, kc, dc):
    return kc * (x2 - x1) + dc * (v2 - v1)


def monolithic(t, x0, m1, k1, d1, m2, k2, d2, kc, dc):
    """Exact solution (x1, v1, x2, v2) at the times t of the coupled system."""
    A = np.array(
        [
            [0, 1, 0, 0],
            [-(k1 + kc) / m1, -(d1 + dc) / m1, kc / m1, dc / m1],
            [0, 0, 0, 1],
            [kc / m2, dc / m2, -(k2 + kc) / m2, -(d2 + dc) / m2],
        ],
        float,
    )
    t = np.asarray(t, float)
    return np.array([expm(A * (ti - t[0])) @ np.asarray(x0, float) for ti in t])
