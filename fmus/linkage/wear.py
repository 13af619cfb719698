"""Archard wear of the revolute clearance joints: worn profiles, the worn clearance, their files.

Each clearance joint keeps two worn profiles at `wear.nodes` equally spaced nodes (node i at the
angle 2 pi i / nodes): the bearing's depth w_b(phi) in the bearing body's frame and the journal's
w_j(phi') in the journal body's frame (model.py names the bodies).  Along the line of centres,
at the absolute direction a of journal - bearing, the local radial clearance is

    c = c0 + w_b(a - angle of the bearing body) + w_j(a - angle of the journal body),

each profile read by periodic Catmull-Rom interpolation (C1: the penetration e - c and the
force are continuous with a continuous slope, so the integrator's step control sees no kink).

Archard's law: the depth rate is k/H * p * v_slip, with p = Fn / (2 b L) the mean pressure
over the conformal contact of half-width b = R * beta, beta the half-angle of the overlap of the
contact model's geometry (the journal circle at eccentricity e against the clearance circle c:
cos beta = c / (c + delta)).  The depth is laid uniformly over that arc, so that the volume
removed over a step is exactly k/H * Fn * v_slip * dt, split between the journal (a share
`journal_share`) and the bearing.  The integrator adds it after each accepted step (trapezoidal
rule between the step's two ends), outside its error control: with wear off nothing here runs and
the numbers are those of a linkage without this module, bit for bit.

Kernel data: the wear block of the packed parameter array G (its offsets below) and the profiles
themselves, packed after it (row 2j the bearing and 2j + 1 the journal of joint j + 1), and room
for a copy of them, so the compiled entry points keep their signatures; the wear block of the aux array holds, per joint, the
data of the contact (angles in the two frames, normal force, slip speed, overlap half-angle).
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
G_PROF = 65  # the 8 profiles, nodes each; then room for a copy of them (save_profiles)
# --- the wear block of aux (dynamics.py's own ends at 26) ---
AUX_WEAR = 26
AUX_WEAR_PER = 5  # bearing-frame angle, journal-frame angle, Fn, |v_slip|, overlap half-angle
AUX_WEAR_END = AUX_WEAR + 4 * AUX_WEAR_PER

TWO_PI = 2.0 * math.pi


@njit(cache=True)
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


@njit(cache=True)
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
    return clr0 + profile_at(G, 2 * j, pb) + profile_at(G, 2 * j + 1, pj)


@njit(cache=True)
def note_contact(j, fn, vt, clr, delta, aux):
    """Store the contact's normal force, slip speed and overlap half-angle for the wear update."""
    w = AUX_WEAR + j * AUX_WEAR_PER
    aux[w + 2] = fn
    aux[w + 3] = abs(vt)
    aux[w + 4] = math.acos(min(1.0, clr / (clr + delta))) if clr > 0.0 else 0.5 * math.pi


@njit(cache=True)
def _deposit(G, row, centre, half, area):
    """Add the volume area * R * L (given as `area` = volume / (R L) [rad m]) to profile `row`,
    uniformly over the arc [centre - half, centre + half]: each node gets its cell's share."""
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
    k = i0 % n  # node i's index, wrapped as the loop goes
    for i in range(i0, i1 + 1):
        lo = max(lo_u, i - 0.5)
        hi = min(hi_u, i + 0.5)
        if hi > lo:
            G[base + k] += depth * (hi - lo)
        k += 1
        if k == n:
            k = 0


@njit(cache=True)
def _wear_at(G, j, aux, dt, rb, rj, length):
    w = AUX_WEAR + j * AUX_WEAR_PER
    fn = aux[w + 2]
    v = aux[w + 3]
    if fn <= 0.0 or v <= 0.0:
        return
    vol = G[G_WRATE + j] * fn * v * dt  # Archard: k/H * Fn * s
    share = G[G_WSHARE + j]
    half = min(aux[w + 4], 0.5 * math.pi)
    if share < 1.0:
        _deposit(G, 2 * j, aux[w], half, (1.0 - share) * vol / (rb * length))
    if share > 0.0:
        _deposit(G, 2 * j + 1, aux[w + 1], half, share * vol / (rj * length))


@njit(cache=True)
def accumulate(G, g_cl1, g_rb, g_lb, t0, h, aux0, aux1):
    """After an accepted step [t0, t0 + h] with the contact data aux0 at its start and aux1 at its
    end: add each evolving joint's wear to its profiles (trapezoidal rule)."""
    if t0 < G[G_WSTART]:
        return
    rb = G[g_rb]
    length = G[g_lb]
    for j in range(4):
        if G[G_WGEO + j] > 0.5 and G[G_WRATE + j] > 0.0:
            rj = rb - G[g_cl1 + j]
            _wear_at(G, j, aux0, 0.5 * h, rb, rj, length)
            _wear_at(G, j, aux1, 0.5 * h, rb, rj, length)


@njit(cache=True)
def _evolving_row(G, row):
    j = row // 2
    if G[G_WGEO + j] < 0.5 or G[G_WRATE + j] <= 0.0:
        return False
    return G[G_WSHARE + j] > 0.0 if row % 2 else G[G_WSHARE + j] < 1.0


@njit(cache=True)
def save_profiles(G):
    """Copy the profiles that evolve into the room after them: a macro step wears them in place, and
    a step that fails puts them back (restore_profiles), without a copy of G per macro step."""
    n = int(G[G_WNODES])
    for row in range(8):
        if _evolving_row(G, row):
            a = G_PROF + row * n
            G[a + 8 * n:a + 9 * n] = G[a:a + n]


@njit(cache=True)
def restore_profiles(G):
    n = int(G[G_WNODES])
    for row in range(8):
        if _evolving_row(G, row):
            a = G_PROF + row * n
            G[a:a + n] = G[a + 8 * n:a + 9 * n]


# --- the Python side: the block's values, the outputs, the profile files ---

def profiles_view(G: np.ndarray) -> np.ndarray:
    """The 8 profiles as a (8, nodes) view into G (rows 2j bearing, 2j + 1 journal)."""
    n = int(G[G_WNODES])
    return G[G_PROF:G_PROF + 8 * n].reshape(8, n)


def block_size(nodes: int) -> int:
    return G_PROF + 16 * nodes  # the profiles and their copy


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
