"""Convergence acceleration of fixed-point iteration (`coupling_acceleration`).

A macro step's passes are a fixed-point iteration on x, the connected outputs at t_{n+1}: a pass
takes x (what the slaves' inputs are made from: the value at t_{n+1}, or (y_n + x) / 2 with
extrapolation), steps every slave and yields G(x).  Plain iteration sets x_{k+1} = G(x_k); it
converges only where the coupling's loop gain (the spectral radius of G's Jacobian) is below 1.
An accelerator chooses x_{k+1} from x_k and the residual r_k = G(x_k) - x_k instead:

- Aitken's dynamic relaxation (Irons & Tuck; Küttler & Wall 2008): x_{k+1} = x_k + w_k r_k with
  w_k = -w_{k-1} r_{k-1}·(r_k - r_{k-1}) / |r_k - r_{k-1}|², w_0 = W0: one scalar, the secant
  of the residual along its own direction.
- IQN-ILS, interface quasi-Newton with an inverse Jacobian from least squares (Degroote et al.
  2009; preCICE, MasterSim): V holds differences of residuals, W the matching differences of
  G(x); c minimises |V c + r_k|, x_{k+1} = G(x_k) + W c.  The columns of the previous macro
  step are kept (REUSE steps), so that a step whose Jacobian changed little starts with a good
  one; the first pass of a run without columns relaxes by W0.

Every vector is divided by the scale the convergence test uses (absolute_tolerance +
coupling_tolerance * peak), so that forces in kN and positions in mm weigh alike.  The slaves
only ever see values the accelerator chose as x; the step that is kept is the last pass, G(x_k),
consistent with the FMUs' states.
"""

from __future__ import annotations

import numpy as np

W0 = 0.5  # the first relaxation factor (Aitken's start, IQN-ILS without columns)
REUSE = 1  # IQN-ILS: macro steps whose columns start the next one
FILTER = 1e-2  # IQN-ILS: a column is dropped when less than this part of it is new (relative norm)


class Aitken:
    def __init__(self):
        self.w = W0
        self.r_old = None

    def start(self):
        """A new macro step (or a retried one): its first relaxation starts from W0."""
        self.w, self.r_old = W0, None

    def next(self, x: np.ndarray, gx: np.ndarray, scale: np.ndarray) -> np.ndarray:
        r = (gx - x) / scale
        if self.r_old is not None:
            dr = r - self.r_old
            den = float(dr @ dr)
            if den > 0.0:
                self.w = -self.w * float(self.r_old @ dr) / den
        self.r_old = r
        return x + self.w * (gx - x)


class IqnIls:
    def __init__(self):
        self.V: list[np.ndarray] = []  # this step's residual differences (scaled)
        self.W: list[np.ndarray] = []  # and those of G(x) (scaled)
        self.kept: list[tuple[list, list]] = []  # columns of the last REUSE steps
        self.last = None  # (r_k, G(x_k)) of the previous pass (scaled)

    def start(self):
        """A new macro step: this step's columns join those kept; a retried step (rollback) calls
        this too, and its columns still describe the same interface."""
        if self.V:
            self.kept = ([(self.V, self.W)] + self.kept)[:REUSE]
        self.V, self.W, self.last = [], [], None

    def next(self, x: np.ndarray, gx: np.ndarray, scale: np.ndarray) -> np.ndarray:
        r, g = (gx - x) / scale, gx / scale
        if self.last is not None:
            self.V.insert(0, r - self.last[0])  # newest first
            self.W.insert(0, g - self.last[1])
        self.last = (r, g)
        V, W = _independent(self.V + [v for vs, _ in self.kept for v in vs],
                            self.W + [w for _, ws in self.kept for w in ws])
        if not V:
            return x + W0 * (gx - x)
        c = np.linalg.lstsq(np.column_stack(V), -r, rcond=None)[0]
        return gx + scale * (np.column_stack(W) @ c)


def _independent(V: list, W: list) -> tuple[list, list]:
    """The columns, newest first, that are not nearly combinations of newer ones (a QR filter: a
    nearly dependent column makes c, and the step, huge), at most as many as the interface has."""
    keep_v, keep_w, basis = [], [], []
    for v, w in zip(V, W):
        q = v.copy()
        for b in basis:
            q -= (b @ q) * b
        n = float(np.linalg.norm(q))
        if n > FILTER * float(np.linalg.norm(v)):
            basis.append(q / n)
            keep_v.append(v)
            keep_w.append(w)
            if len(basis) == v.size:
                break
    return keep_v, keep_w


ACCELERATORS = {"aitken": Aitken, "iqn-ils": IqnIls}


def make(name: str):
    """The accelerator of experiment.coupling_acceleration, None for plain iteration ("none")."""
    return None if name == "none" else ACCELERATORS[name]()
