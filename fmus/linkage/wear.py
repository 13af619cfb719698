"""Archard wear of the revolute clearance joints: worn profiles, the worn clearance, their files.

Each clearance joint keeps two worn profiles at `wear.nodes` equally spaced nodes (node i at the
angle 2 pi i / nodes): the bearing's depth w_b(phi) in the bearing body's frame and the journal's
w_j(phi') in the journal body's frame (model.py names the bodies).  Along the line of centres,
at the absolute direction a of journal - bearing, the local radial clearance is

    c = c0 + w_b(a - angle of the bearing body) + w_j(a - angle of the journal body),

each profile read by periodic Catmull-Rom interpolation (C1: the penetration e - c and the
force are continuous with a continuous slope, so the integrator's step control sees no kink).

A profile that is zero and does not evolve (a journal with `journal_share` 0 whose profile file,
if any, gives it no depth) is not read: it adds exactly nothing (G_WREAD, set by the model whenever
it sets the profiles).

Archard's law: the depth rate is k/H * p * v_slip, with p = Fn / (2 b L) the mean pressure
over the conformal contact of half-width b = R * beta, beta the half-angle of the overlap of the
contact model's geometry (the journal circle at eccentricity e against the clearance circle c:
cos beta = c / (c + delta)).  The depth is laid uniformly over that arc, so that the volume
removed over a step is exactly k/H * Fn * v_slip * dt, split between the journal (a share
`journal_share`) and the bearing.  It is integrated outside the error control by the
trapezoidal rule between each accepted step's two ends: a point shared by two steps is noted once
with both halves (integrator.advance), so a step costs one deposit, not two; the points are laid
on the profiles when the macro step is committed (note_point, lay_points).  With wear off nothing
here runs and the numbers are those of a linkage without this module, bit for bit.

Kernel data: the wear block of the packed parameter array G (its offsets below) and the profiles
themselves, packed after it (row 2j the bearing and 2j + 1 the journal of joint j + 1), so the
compiled entry points keep their signatures; the wear block of the aux array holds, per joint, the
data of the contact (angles in the two frames, normal force, slip speed, cosine of the overlap
half-angle).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .jit import njit

# --- the wear block of G (dynamics.py's own layout ends at 50) ---
G_WGEO = 50  # 50..53: 1 when joint j's contact works on its worn profile
G_WRATE = 54  # 54..57: k / H [1/Pa]; 0: the profile does not evolve
G_WSHARE = 58  # 58..61: the journal's share of the volume removed
G_WEVOLVE = 62  # 1 when any profile evolves
G_WSTART = 63  # wear accumulates in steps that start at or after this time [s]
G_WNODES = 64  # nodes per profile
G_WREAD = 65  # 65..72: 1 when profile row r must be read (it evolves or is not zero; set_read_flags)
G_PROF = 73  # the 8 profiles, nodes each
# --- the wear block of aux (dynamics.py's own ends at 26) ---
AUX_WEAR = 26
AUX_WEAR_PER = 5  # bearing-frame angle, journal-frame angle, Fn, |v_slip|, cos(overlap half-angle)
AUX_WEAR_END = AUX_WEAR + 4 * AUX_WEAR_PER

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")  # in every evaluation: no call, no array reference counts
def profile_at(G, row, phi):
    """Depth of profile `row` at angle phi [rad], periodic Catmull-Rom between the nodes."""
    n = int(G[G_WNODES])
    base = G_PROF + row * n
    u = phi * (n / TWO_PI)
    # into [0, n): one turn added or taken off in the usual case (exact, the same number as the
    # general formula's), no integer modulo below (this runs twice per joint in every evaluation)
    if u < 0.0:
        u += n
    elif u >= n:
        u -= n
    if u < 0.0 or u >= n:
        if not abs(u) < 1e12:  # a diverging trial stage (the step is rejected): NaN, never a read off the profile
            return math.nan
        u -= n * math.floor(u / n)
    i = int(u)
    if i >= n:  # u rounded up to n
        i = n - 1
    elif i < 0:
        i = 0
    s = u - i
    p0 = G[base + (i - 1 if i > 0 else n - 1)]
    p1 = G[base + i]
    p2 = G[base + (i + 1 if i + 1 < n else i + 1 - n)]
    p3 = G[base + (i + 2 if i + 2 < n else i + 2 - n)]
    return p1 + 0.5 * s * (p2 - p0 + s * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + s * (3.0 * (p1 - p2) + p3 - p0)))


@njit(cache=True, inline="always")  # in every evaluation: no call, no array reference counts
def worn_clearance(G, j, clr0, ex, ey, e, angle_b, angle_j, aux):
    """The local clearance of joint j along the line of centres (ex, ey); notes the angles in aux."""
    a = math.atan2(ey, ex) if e > 0.0 else 0.0
    pb = a - angle_b
    pj = a - angle_j
    w = AUX_WEAR + j * AUX_WEAR_PER
    aux[w] = pb
    aux[w + 1] = pj
    aux[w + 2] = 0.0
    aux[w + 3] = 0.0
    aux[w + 4] = 0.0
    c = clr0
    if G[G_WREAD + 2 * j] > 0.5:
        c += profile_at(G, 2 * j, pb)
    if G[G_WREAD + 2 * j + 1] > 0.5:  # a zero row adds +0.0: the same number without the read
        c += profile_at(G, 2 * j + 1, pj)
    return c


@njit(cache=True, inline="always")  # in every evaluation: no call, no array reference counts
def note_contact(j, fn, vt, clr, delta, aux):
    """Store the contact's normal force, slip speed and the cosine of its overlap half-angle for the
    wear update (the angle itself only where a deposit needs it: _wear_at)."""
    w = AUX_WEAR + j * AUX_WEAR_PER
    aux[w + 2] = fn
    aux[w + 3] = abs(vt)
    aux[w + 4] = clr / (clr + delta) if clr > 0.0 else 0.0


@njit(cache=True)
def _deposit(G, row, centre, half, area):
    """Add the volume area * R * L (given as `area` = volume / (R L) [rad m]) to profile `row`,
    uniformly over the arc [centre - half, centre + half]: each node gets its cell's share (the
    nodes inside the arc a whole cell's, the two at its ends the part of their cell it covers)."""
    n = int(G[G_WNODES])
    base = G_PROF + row * n
    dpsi = TWO_PI / n
    centre -= TWO_PI * math.floor(centre / TWO_PI)  # an accepted state's angle: finite
    lo_u = (centre - half) / dpsi
    hi_u = (centre + half) / dpsi
    span = hi_u - lo_u
    if span <= 1e-12:  # a point contact: the nearest node takes it all
        i = int(math.floor(centre / dpsi + 0.5)) % n
        G[base + i] += area / dpsi
        return
    depth = area / dpsi / span  # per node cell fully covered
    i0 = int(math.floor(lo_u + 0.5))
    i1 = int(math.floor(hi_u + 0.5))
    k = i0 % n
    if i0 == i1:
        G[base + k] += depth * span
        return
    if i0 + 0.5 > lo_u:
        G[base + k] += depth * (i0 + 0.5 - lo_u)
    for _ in range(i1 - i0 - 1):
        k += 1
        if k == n:
            k = 0
        G[base + k] += depth
    k += 1
    if k == n:
        k = 0
    if hi_u > i1 - 0.5:
        G[base + k] += depth * (hi_u - (i1 - 0.5))


@njit(cache=True)
def _wear_at(G, j, data, w, dt, rb, rj, length):
    """Lay joint j's wear over dt at its contact data data[w:w + AUX_WEAR_PER] (aux's layout)."""
    fn = data[w + 2]
    v = data[w + 3]
    if fn <= 0.0 or v <= 0.0:
        return
    vol = G[G_WRATE + j] * fn * v * dt  # Archard: k/H * Fn * s
    share = G[G_WSHARE + j]
    half = min(math.acos(min(1.0, data[w + 4])), 0.5 * math.pi)
    if share < 1.0:
        _deposit(G, 2 * j, data[w], half, (1.0 - share) * vol / (rb * length))
    if share > 0.0:
        _deposit(G, 2 * j + 1, data[w + 1], half, share * vol / (rj * length))


@njit(cache=True)
def deposit(G, g_cl1, g_rb, g_lb, data, w0, dt):
    """Add each evolving joint's wear over dt at the contact data data[w0:w0 + 4 * AUX_WEAR_PER]
    (the layout of aux's wear block: aux itself with w0 = AUX_WEAR) to its profiles."""
    rb = G[g_rb]
    length = G[g_lb]
    for j in range(4):
        if G[G_WGEO + j] > 0.5 and G[G_WRATE + j] > 0.0:
            _wear_at(G, j, data, w0 + j * AUX_WEAR_PER, dt, rb, rb - G[g_cl1 + j], length)


# A macro step notes its contact points (their quadrature weight and aux's wear block) in a buffer
# and lays them on the profiles once it is committed (integrator.advance_or_keep): a step that
# fails leaves the profiles as they were, with no copy of them to keep.  The contact works on the
# profiles of the macro step's start (a communication step's wear, far below the clearance).
WEAR_POINT = 1 + AUX_WEAR_END - AUX_WEAR  # weight [s], then the 4 joints' contact data


@njit(cache=True)
def note_point(buf, k, aux, dt):
    """Note point k (weight dt, aux's wear data) in buf; returns buf, grown when it is full."""
    o = k * WEAR_POINT
    if o + WEAR_POINT > buf.shape[0]:
        grown = np.empty(2 * buf.shape[0] + WEAR_POINT)
        grown[:o] = buf[:o]
        buf = grown
    buf[o] = dt
    for i in range(WEAR_POINT - 1):
        buf[o + 1 + i] = aux[AUX_WEAR + i]
    return buf


@njit(cache=True)
def lay_points(G, g_cl1, g_rb, g_lb, buf, k):
    """Lay the wear of the k points noted in buf on the profiles (after a committed step)."""
    for p in range(k):
        o = p * WEAR_POINT
        deposit(G, g_cl1, g_rb, g_lb, buf, o + 1, buf[o])


@njit(cache=True)
def wear_figures(G, j, rb, rj, length):
    """Joint j's worn volume [m3] (the profiles' nodal integral: exact for the periodic Catmull-Rom
    profile) and the deepest points of its two profiles aligned [m]; the rows not read are zero."""
    n = int(G[G_WNODES])
    vol = 0.0
    deepest = 0.0
    for side in range(2):
        row = 2 * j + side
        if G[G_WREAD + row] > 0.5:
            base = G_PROF + row * n
            total = 0.0
            top = G[base]
            for i in range(n):
                total += G[base + i]
                top = max(top, G[base + i])
            vol += (rb if side == 0 else rj) * total
            deepest += top
    return length * (TWO_PI / n) * vol, deepest


# --- the Python side: the block's values, the outputs, the profile files ---

def _evolving_row(G, row) -> bool:
    j = row // 2
    if G[G_WGEO + j] < 0.5 or G[G_WRATE + j] <= 0.0:
        return False
    return G[G_WSHARE + j] > 0.0 if row % 2 else G[G_WSHARE + j] < 1.0


def set_read_flags(G: np.ndarray) -> None:
    """Mark the profile rows the contact reads: those of worn joints that evolve or are not zero
    (the model calls this whenever it sets the profiles)."""
    prof = profiles_view(G)
    for row in range(8):
        G[G_WREAD + row] = 1.0 if G[G_WGEO + row // 2] > 0.5 and (_evolving_row(G, row) or prof[row].any()) else 0.0


def profiles_view(G: np.ndarray) -> np.ndarray:
    """The 8 profiles as a (8, nodes) view into G (rows 2j bearing, 2j + 1 journal)."""
    n = int(G[G_WNODES])
    return G[G_PROF:G_PROF + 8 * n].reshape(8, n)


def block_size(nodes: int) -> int:
    return G_PROF + 8 * nodes  # the 8 profiles


def volume(prof_b: np.ndarray, prof_j: np.ndarray, rb: float, rj: float, length: float) -> float:
    """Volume removed from bearing and journal [m3] (the nodal sum is the exact integral of the
    periodic Catmull-Rom profile)."""
    dpsi = TWO_PI / prof_b.shape[0]
    return float(length * dpsi * (rb * prof_b.sum() + rj * prof_j.sum()))


def depth_max(prof_b: np.ndarray, prof_j: np.ndarray) -> float:
    """The largest radial clearance increase: the two profiles' deepest points aligned [m]."""
    return float(prof_b.max() + prof_j.max())


HEADER = "angle,bearing_depth,journal_depth"


def write_profile(path: Path | str, prof_b: np.ndarray, prof_j: np.ndarray, comment: str = "") -> None:
    """The profile file: CSV with angle [rad] in each body's frame, bearing and journal depth [m].
    repr() of each float: the file reads back bit for bit."""
    n = prof_b.shape[0]
    lines = [f"# {comment}"] if comment else []
    lines.append(HEADER)
    for i in range(n):
        lines.append(f"{TWO_PI * i / n!r},{float(prof_b[i])!r},{float(prof_j[i])!r}")
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def read_profile(path: Path | str, nodes: int, name: str = "profile_file") -> tuple[np.ndarray, np.ndarray]:
    """(bearing, journal) depths at `nodes` nodes from a profile file (periodic linear resampling
    when the file has other angles).  ValueError naming the parameter and the file when it is bad."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"{name}: cannot read {path}: {exc.strerror or exc}") from None
    rows = []
    header = False
    for k, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if not header:
            if line.replace(" ", "") != HEADER:
                raise ValueError(f"{name}: {path} line {k}: expected the header '{HEADER}'")
            header = True
            continue
        try:
            vals = [float(x) for x in line.split(",")]
        except ValueError:
            raise ValueError(f"{name}: {path} line {k}: not three numbers") from None
        if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
            raise ValueError(f"{name}: {path} line {k}: not three finite numbers")
        if vals[1] < 0.0 or vals[2] < 0.0:
            raise ValueError(f"{name}: {path} line {k}: a wear depth is negative")
        rows.append(vals)
    if len(rows) < 4:
        raise ValueError(f"{name}: {path}: fewer than 4 nodes")
    a = np.array(rows)
    grid = TWO_PI * np.arange(nodes) / nodes
    if a.shape[0] == nodes and np.array_equal(a[:, 0], grid):
        return a[:, 1].copy(), a[:, 2].copy()
    ang = np.mod(a[:, 0], TWO_PI)
    order = np.argsort(ang)
    ang, b, j = ang[order], a[order, 1], a[order, 2]
    if np.any(np.diff(ang) <= 0.0):
        raise ValueError(f"{name}: {path}: repeated angles")
    return (np.interp(grid, ang, b, period=TWO_PI), np.interp(grid, ang, j, period=TWO_PI))
