"""Adaptive steps and fixed-point iteration on the two-mass oscillator, against its exact solution.

1. Error and steps against the tolerance (step_control = "adaptive", 2 s): the maximum error of
   both positions relative to the amplitude, accepted and rejected steps, passes.
2. A stiff coupling spring (kc = 1e4 N/m, dc = 20 N s/m): explicit against iterated coupling at
   fixed steps.
3. A stiffer one (kc = 1e5 N/m, dc = 63 N s/m), where plain fixed-point iteration diverges:
   coupling_acceleration "none", "aitken", "iqn-ils" at fixed steps.

    python benchmarks/adaptive_demo.py [--accelerated]   (--accelerated: part 3 only)
"""

import argparse
import math
from pathlib import Path

import numpy as np

from flapcosim.demo.oscillator import monolithic
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "demo" / "two_mass.toml"
K = 4 * math.pi**2


def run(kc=10.0, dc=0.5, **keys):
    over = [("experiment.stop", 2.0), ("experiment.output_interval", 0.02), ("coupling.kc", kc), ("coupling.dc", dc)]
    r = run_scenario(load(SCENARIO, over + [(f"experiment.{k}", v) for k, v in keys.items()]))
    if not r.ok:
        return r, math.nan
    exact = monolithic(r["time"], [1, 0, 0, 0], 1, K, 0, 1, K, 0, kc, dc)
    e = max(np.max(np.abs(r["mass.x"] - exact[:, 0])), np.max(np.abs(r["coupling.x"] - exact[:, 2])))
    return r, e / np.max(np.abs(exact[:, [0, 2]]))


def accelerated():
    print("\nstiffer coupling (kc = 1e5 N/m, dc = 63 N s/m), fixed steps, extrapolation 1, up to 50 passes:\n")
    print("| algorithm | h | acceleration | error | passes | passes per step | unconverged steps |")
    print("|---|---|---|---|---|---|---|")
    for alg in ("jacobi", "gauss-seidel"):
        for h in (0.01, 0.005, 0.002, 0.001):
            for acc in ("none", "aitken", "iqn-ils"):
                r, e = run(kc=1e5, dc=63.0, algorithm=alg, extrapolation=1, step=h, iterations=50,
                           coupling_acceleration=acc)
                st = r.info["step_statistics"]
                err = f"{e:.3g}" if r.ok else f"failed at t = {r.failed_at:g} s"
                print(f"| {alg} | {h:g} | {acc} | {err} | {st['iterations']} | "
                      f"{st['iterations'] / st['accepted_steps']:.1f} | {st['unconverged_steps']} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--accelerated", action="store_true", help="only the accelerated iteration on the stiffer spring")
    if ap.parse_args().accelerated:
        accelerated()
        return
    print("| algorithm | extrapolation | tolerance | error | error / tolerance | accepted | rejected | passes |")
    print("|---|---|---|---|---|---|---|---|")
    for alg in ("jacobi", "gauss-seidel"):
        for ex, tols in ((0, (1e-2, 3e-3, 1e-3)), (1, (1e-3, 1e-4, 1e-5, 1e-6, 1e-7))):
            for tol in tols:
                r, e = run(algorithm=alg, extrapolation=ex, step_control="adaptive", tolerance=tol)
                st = r.info["step_statistics"]
                print(f"| {alg} | {ex} | {tol:g} | {e:.2e} | {e / tol:.2f} | {st['accepted_steps']} | "
                      f"{st['rejected_steps']} | {st['iterations']} |", flush=True)
    print("\nstiff coupling (kc = 1e4 N/m, dc = 20 N s/m), fixed steps:\n")
    print("| algorithm | extrapolation | h | iterations | error | passes | unconverged steps |")
    print("|---|---|---|---|---|---|---|")
    cases = [("jacobi", 1, (0.01, 0.005, 0.002)), ("gauss-seidel", 1, (0.01, 0.005, 0.002)),
             ("jacobi", 0, (0.01, 0.005))]
    for alg, ex, steps in cases:
        for h in steps:
            for it in (1, 20):
                r, e = run(kc=1e4, dc=20.0, algorithm=alg, extrapolation=ex, step=h, iterations=it)
                st = r.info["step_statistics"]
                err = f"{e:.2e}" if r.ok else f"failed: {r.message}"
                print(f"| {alg} | {ex} | {h:g} | {it} | {err} | {st['iterations']} | {st['unconverged_steps']} |",
                      flush=True)
    accelerated()


if __name__ == "__main__":
    main()
