"""Speed of the linkage model: 10 mm 2 Hz sine velocity drive, 2 s, J1-J4 at 0.1 mm, flexible rod.

Prints the one-time numba compile/cache-load time (first call in this process) and the wall
time of the run itself for two communication steps, with the integrator's counters.
Run: python benchmarks/bench_linkage.py
"""

import math
import sys
import time
from pathlib import Path

from flapcosim.linkage.model import LinkageModel

V = 2 * math.pi * 2 * 0.01
W = 2 * math.pi * 2
# the linkage alone without gravity (its joints rattle freely): the benchmark's case since it was written
CASE = {**{f"joint{j}.clearance": 1e-4 for j in range(1, 5)}, "aux_rod.flexible": True,
        "initial.rod_velocity": V, "gravity.acceleration": 0.0}


def main():
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from reference_loop import print_reference_loop

    print_reference_loop()
    t0 = time.perf_counter()
    m = LinkageModel(CASE)
    m.step(1e-6, V, 0.0)
    print(f"first call (numba compile or cache load): {time.perf_counter() - t0:.2f} s")
    for h in (1e-4, 1e-3):
        m = LinkageModel(CASE)
        n = int(round(2.0 / h))
        t0 = time.perf_counter()
        for i in range(n):
            t = i * h
            assert m.step(h, V * math.cos(W * t), 0.0, t_start=t)
        wall = time.perf_counter() - t0
        steps, rejects, onsets, evals, _, stiff, _ = m.stats
        print(f"comm step {h:g} s: 2 s simulated in {wall:.3f} s wall ({steps} internal steps, {stiff} of them "
              f"by the stiff method, {rejects} rejected, {onsets} contact onsets, {evals} RHS evaluations)")


if __name__ == "__main__":
    main()
