"""How the cost of a paper run grows: wall time per simulated second against the number of
clearance joints, the flexible rod, the communication step and the simulated time.

    python benchmarks/cost_growth.py [--stop-time T]

Every run is the coupled EMA-linkage system of scenarios/paper (2 Hz, 10 mm), in this process,
after one warm-up run, so that the figures are the stepping's cost (FMU loading excluded; it is
bench_paper.py's "FMU loading").  The reference loop's time is printed first.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def per_second(case: str, stop: float, step: float | None = None) -> tuple[float, str]:
    from flapcosim.paper.cases import case_path
    from flapcosim.cosim.runner import run_file

    r = run_file(case_path(case), stop_time=stop, step=step)
    sim = r.simulated_time()
    if not r.ok:
        return float("nan"), f"failed at {r.failed_at:.4g} s ({r.message.split(':')[-1].strip()})"
    return r.wall_time / sim, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=0.5, help="simulated time of the joint/rod/step rows")
    a = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    print_reference_loop()
    per_second("s54_ema_ideal", 0.05)  # warm-up: load both FMUs and their kernels once
    T = a.stop_time
    rows = []
    for n, case in enumerate(("s54_ema_ideal", "s54_ema_j1", "s54_ema_j12", "s54_ema_j123", "s54_ema_j1234")):
        rows.append((f"clearance joints: {n}", case, T, None))
    rows.append(("flexible rod: on (1 joint)", "s55_ema_j1_flexible", T, None))
    for h in (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5):
        rows.append((f"communication step {h:g} s (1 joint)", "s54_ema_j1", T, h))
    for stop in (0.5, 1.5, 6.0):
        rows.append((f"simulated time {stop:g} s (1 joint)", "s54_ema_j1", stop, None))
    print(f"| what varies | case | simulated | wall per simulated s |")
    print(f"|---|---|---|---|")
    for label, case, stop, step in rows:
        w, note = per_second(case, stop, step)
        print(f"| {label} | {case} | {stop:g} s | {w:.3f} s {note}|", flush=True)


if __name__ == "__main__":
    main()
