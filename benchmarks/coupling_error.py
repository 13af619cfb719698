"""Coupling error of the master against the exact solution, per algorithm, extrapolation and step.

The two-mass oscillator demo (both halves exact for held inputs): the maximum
error of both positions over the run, relative to the amplitude, and the
observed order between successive steps.

    python benchmarks/coupling_error.py
"""

import math
from pathlib import Path

import numpy as np

from flapcosim.demo.oscillator import monolithic
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "demo" / "two_mass.toml"
K = 4 * math.pi**2


def error(algorithm, extrapolation, h, stop=2.0):
    sc = load(SCENARIO, [("experiment.algorithm", algorithm), ("experiment.extrapolation", extrapolation),
                         ("experiment.step", h), ("experiment.stop", stop), ("experiment.output_interval", 0.02)])
    r = run_scenario(sc)
    exact = monolithic(r["time"], [1, 0, 0, 0], 1, K, 0, 1, K, 0, 10, 0.5)
    e = max(np.max(np.abs(r["mass.x"] - exact[:, 0])), np.max(np.abs(r["coupling.x"] - exact[:, 2])))
    return e / np.max(np.abs(exact[:, [0, 2]]))


def main():
    steps = [4e-3, 2e-3, 1e-3, 5e-4]
    print("| algorithm | extrapolation | " + " | ".join(f"h = {h * 1e3:g} ms" for h in steps) + " | observed order |")
    print("|---|---|" + "---|" * len(steps) + "---|")
    for alg in ("jacobi", "gauss-seidel"):
        for ex in (0, 1):
            errs = [error(alg, ex, h) for h in steps]
            orders = [math.log2(a / b) for a, b in zip(errs, errs[1:])]
            print(f"| {alg} | {ex} | " + " | ".join(f"{e:.2e}" for e in errs)
                  + f" | {min(orders):.2f}–{max(orders):.2f} |")


if __name__ == "__main__":
    main()
