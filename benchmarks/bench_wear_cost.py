"""The cost of wear tracking in the linkage model alone (no FMI, no master): the Table 4 clearances,
a 10 mm 2 Hz sine velocity drive, 1.5 s at communication steps of 1e-4 s, run three ways in turn
(best of --repeat each):

    off       no wear
    geometry  no wear, but each joint's contact on a bearing profile of 1e-24 m (a profile file):
              read in every evaluation, and too small to change a number (c0 + 1e-24 rounds to
              c0), so the run is off's, bit for bit: the cost of reading the profiles
    wear      wear on in all four joints, k = 6e-6, H = 0.93 GPa (scenarios/life/paper_2hz.toml)

    python benchmarks/bench_wear_cost.py [--repeat N]

Prints the reference loop first, then per way the wall time, the integrator's counters and the
ratio to off; then the wear kernels one call at a time (in a compiled loop of 200,000 calls): a
profile read, the worn clearance of four joints (an evaluation's), a step's Archard deposit of
four joints in contact.  The whole co-simulation's figure is bench_paper.py's (`--new-set`, docs/life.md).
"""

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flapcosim.linkage.model import LinkageModel

V = 2 * math.pi * 2 * 0.005
W = 2 * math.pi * 2
CLEARANCES = {1: 3.95e-5, 2: 3.85e-5, 3: 3.75e-5, 4: 3.85e-5}
OFF = {**{f"joint{j}.clearance": c for j, c in CLEARANCES.items()}, "initial.rod_velocity": V}
WEAR = {**OFF, **{f"joint{j}.wear.{q}": v for j in CLEARANCES
                  for q, v in (("enabled", True), ("coefficient", 6e-6), ("hardness", 0.93e9))}}


def geometry(folder):
    """off's parameters with each joint's contact on a bearing profile of 1e-24 m (see above)."""
    from flapcosim.linkage import wear as Wr

    path = Path(folder) / "tiny.csv"
    Wr.write_profile(path, np.full(360, 1e-24), np.zeros(360))
    return {**OFF, **{f"joint{j}.wear.profile_file": str(path) for j in CLEARANCES}}


def run(params, t_end=1.5, h=1e-4):
    m = LinkageModel(params)
    t0 = time.perf_counter()
    for i in range(int(round(t_end / h))):
        t = i * h
        if not m.step(h, V * math.cos(W * t), 0.0, t_start=t):
            raise SystemExit(f"bench_wear_cost: the step at t = {t:g} s failed")
    return time.perf_counter() - t0, [int(x) for x in m.stats[:4]]


def kernels():
    """Per call [us]: profile_at, worn_clearance of 4 joints, a step's deposit of 4 joints in contact."""
    from numba import njit

    from flapcosim.linkage import dynamics as D
    from flapcosim.linkage import wear as Wr

    G = LinkageModel(WEAR).G.copy()
    aux = np.zeros(D.AUX_SIZE)
    for j in range(4):  # a contact of 100 N slipping at 10 mm/s over the arc of a 1 um penetration
        w = Wr.AUX_WEAR + j * Wr.AUX_WEAR_PER
        aux[w:w + 5] = [1.0 + j, 2.0 + j, 100.0, 0.01, 3.9e-5 / (3.9e-5 + 1e-6)]

    @njit
    def reads(G, n):
        s = 0.0
        for i in range(n):
            s += Wr.profile_at(G, 0, (0.001 * i) % 9.0 - 3.0)  # angles as a contact sees them
        return s

    @njit
    def clearances(G, aux, n):
        s = 0.0
        for i in range(n):
            for j in range(4):
                s += Wr.worn_clearance(G, j, 3.9e-5, math.cos(0.001 * i), math.sin(0.001 * i), 1e-5, 0.1, 0.2, aux)
        return s

    @njit
    def updates(G, aux, n):
        for i in range(n):
            Wr.deposit(G, D.G_CL1, D.G_RB, D.G_LB, aux, Wr.AUX_WEAR, 1e-5)

    out = {}
    for name, f, args in (("profile read", reads, (G,)), ("worn clearance, 4 joints", clearances, (G, aux.copy())),
                          ("Archard deposit, 4 joints", updates, (G, aux))):
        f(*args, 10)
        n = 200_000
        t0 = time.perf_counter()
        f(*args, n)
        out[name] = 1e6 * (time.perf_counter() - t0) / n
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from reference_loop import print_reference_loop

    print_reference_loop()
    best: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        ways = (("off", OFF), ("geometry", geometry(tmp)), ("wear", WEAR))
        for _, p in ways:
            run(p, 0.01)  # numba's compile or cache load
        for _ in range(max(1, a.repeat)):
            for name, p in ways:  # in turn: all see the same machine
                wall, counts = run(p)
                if name not in best or wall < best[name][0]:
                    best[name] = (wall, counts)
    if best["geometry"][1] != best["off"][1]:
        raise SystemExit("bench_wear_cost: the geometry run left off's trajectory")
    for name, (wall, (steps, rejected, onsets, evals)) in best.items():
        print(f"{name:9s} {wall:6.3f} s ({steps} steps, {rejected} rejected, {onsets} onsets, {evals} evaluations)"
              f"  {wall / best['off'][0]:.3f} x off")
    for name, us in kernels().items():
        print(f"{name:26s} {us:.3f} us per call")


if __name__ == "__main__":
    main()
