"""Work-precision of the step-control modes on the paper system, against the monolithic reference.

For each case (2 Hz command; short runs: the paper system costs about 0.4 ms per macro step): the
shaft-angle waveform error max|θ − θ_ref| / peak, the θ peak and the α peak (1 ms mean) deviations,
over the whole run, against flapcosim.paper.monolithic at rtol 1e-8; then wall time, accepted macro steps
and passes (FMU steps per slave, rejected and repeated passes included).

    python benchmarks/work_precision.py [--stop 0.5] [--cases s54_ema_ideal,s54_ema_j1,s54_ema_j1234] [--only TEXT]

--only keeps the runs whose label contains TEXT (e.g. "iqn-ils").
"""

import argparse
import math
import time

import numpy as np

from flapcosim.sweeps.metrics import interval_rate
from flapcosim.paper.monolithic import simulate
from flapcosim.paper.cases import case_path
from flapcosim.cosim.runner import run_file

GRID = 1e-4  # the reference's record grid
RUNS = (
    [("fixed GS, extrapolation 1", "gauss-seidel", 1, h, {}) for h in (2.5e-4, 1e-4, 5e-5)]
    + [("fixed Jacobi, hold", "jacobi", 0, h, {}) for h in (1e-4, 5e-5)]
    + [("fixed Jacobi, extrapolation 1", "jacobi", 1, h, {}) for h in (1e-4, 5e-5)]
    + [("adaptive GS, extrapolation 1", "gauss-seidel", 1, 1e-4, {"step_control": "adaptive", "tolerance": tol})
       for tol in (3e-3, 1e-3, 3e-4, 1e-4)]
    + [("adaptive GS, extrapolation 1, 3 passes", "gauss-seidel", 1, 1e-4,
        {"step_control": "adaptive", "tolerance": 1e-3, "iterations": 3})]
    + [("iterative Jacobi, extrapolation 1", "jacobi", 1, h, {"iterations": 10}) for h in (1e-3, 5e-4, 2.5e-4)]
    + [("iterative GS, extrapolation 1", "gauss-seidel", 1, 5e-4, {"iterations": 10})]
    # fixed-point iteration accelerated (coupling_acceleration), fixed and adaptive steps
    + [(f"iterative Jacobi, extrapolation 1, {acc}", "jacobi", 1, h, {"iterations": 20, "coupling_acceleration": acc})
       for acc in ("aitken", "iqn-ils") for h in (1e-3, 5e-4, 2.5e-4, 1e-4)]
    + [("adaptive GS, extrapolation 1, iqn-ils", "gauss-seidel", 1, 1e-4,
        {"step_control": "adaptive", "tolerance": tol, "iterations": 20, "coupling_acceleration": "iqn-ils"})
       for tol in (1e-3, 3e-4, 1e-4)]
)


def deviation(t, theta, omega, ref):
    idx = np.rint((t - ref["t"][0]) / GRID).astype(int)
    assert np.max(np.abs(ref["t"][idx] - t)) < 1e-9, "output times off the reference grid"
    th_ref = ref["theta"][idx]
    peak = np.max(np.abs(th_ref))
    out = {"theta_wave": np.max(np.abs(theta - th_ref)) / peak,
           "theta_peak": abs(np.max(np.abs(theta)) - peak) / peak, "alpha_peak": math.nan}
    if t[1] - t[0] < 1e-3 - 1e-12:  # 0.5 ms outputs
        _, a = interval_rate(t, omega, 1e-3)
        _, a_ref = interval_rate(t, ref["omega"][idx], 1e-3)
        out["alpha_peak"] = abs(np.max(np.abs(a)) - np.max(np.abs(a_ref))) / np.max(np.abs(a_ref))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop", type=float, default=0.5)
    ap.add_argument("--cases", default="s54_ema_ideal,s54_ema_j1,s54_ema_j1234")
    ap.add_argument("--only", default="", help="only the runs whose label contains this")
    a = ap.parse_args()
    for case in a.cases.split(","):
        path = case_path(case)
        w0 = time.perf_counter()
        t, rec = simulate(path, stop_time=a.stop)
        ref = {"t": t, "theta": rec["linkage.shaft_angle"], "omega": rec["linkage.shaft_speed"]}
        print(f"\n{case}, {a.stop:g} s (monolithic reference {time.perf_counter() - w0:.1f} s)\n")
        print("| scheme | step or tolerance | θ waveform | θ peak | α peak | accepted steps | passes | wall (s) |")
        print("|---|---|---|---|---|---|---|---|")
        for label, alg, ex, h, keys in RUNS:
            if a.only not in label:
                continue
            over = [("experiment.algorithm", alg), ("experiment.extrapolation", ex),
                    ("experiment.output_interval", max(h, 5e-4))]  # on the reference grid; α needs 0.5 ms
            over += [(f"experiment.{k}", v) for k, v in keys.items()]
            r = run_file(path, overrides=over, stop_time=a.stop, step=h)
            what = f"tol {keys['tolerance']:g}" if "tolerance" in keys else f"h = {h:g} s"
            st = r.info["step_statistics"]
            if not r.ok:
                print(f"| {label} | {what} | failed: {r.message} | | | {st['accepted_steps']} | {st['iterations']} | "
                      f"{r.wall_time:.1f} |", flush=True)
                continue
            d = deviation(r["time"], r["linkage.shaft_angle"], r["linkage.shaft_speed"], ref)
            pct = lambda v: "n/a" if not math.isfinite(v) else f"{100 * v:.2g} %"  # noqa: E731
            print(f"| {label} | {what} | {pct(d['theta_wave'])} | {pct(d['theta_peak'])} | {pct(d['alpha_peak'])} | "
                  f"{st['accepted_steps']} | {st['iterations']} | {r.wall_time:.1f} |", flush=True)


if __name__ == "__main__":
    main()
