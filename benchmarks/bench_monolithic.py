"""Co-simulation against the monolithic reference of the same physics, both warm, in one process.

    python benchmarks/bench_monolithic.py [--cases a,b] [--repeat N]

The co-simulation is `flapcosim run` of the paper case (run.json's wall time); the monolithic
reference is flapcosim.paper.monolithic.simulate at its own tolerance (rtol 1e-8, what the co-simulation
error study uses).  Both run once first to load their compiled kernels; then best of --repeat.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default="s54_ema_ideal,s54_ema_j1")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    print_reference_loop()
    from flapcosim.paper.monolithic import simulate
    from flapcosim.paper.cases import case_path
    from flapcosim.cosim.runner import run_file

    for case in a.cases.split(","):
        path = case_path(case.strip())
        run_file(path, stop_time=0.01)
        simulate(path, stop_time=0.01)
        cosim, mono = float("inf"), float("inf")
        for _ in range(a.repeat):
            r = run_file(path)
            assert r.ok, r.message
            cosim = min(cosim, r.wall_time)
            t0 = time.perf_counter()
            simulate(path)
            mono = min(mono, time.perf_counter() - t0)
        print(f"{case}: co-simulation {cosim:.2f} s, monolithic {mono:.2f} s, ratio {cosim / mono:.2f}", flush=True)


if __name__ == "__main__":
    main()
