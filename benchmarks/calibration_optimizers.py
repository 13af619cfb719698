"""Side by side: the calibration optimisers of `flapcosim calibrate`, on the demo two-mass problem or
on a reduced paper problem.

    python benchmarks/calibration_optimizers.py [--workers N] [--budget N]
    python benchmarks/calibration_optimizers.py --paper [--workers N] [--budget N]

The "measured" CSV is a run of scenarios/demo/two_mass.toml (2 s) with coupling.kc = 20 N/m and
mass.k = 30 N/m, plus 1 % noise (tests/calibrate/calib_helpers.py).  Each [optimizer] global method,
followed by least_squares, starts from kc = 5.5, k = 58 (near a corner of the box) with the same budget.
Printed per method: the final train objective, the evaluation at which the objective first came
within 1 % of its final value, and the distance of each estimate from the truth in standard errors.

--paper: the paper problem cut to what a side by side can afford on this machine: the EMA-to-shaft
ratio arm and the position gain (the two parameters the screening found the displacements and angles
most sensitive to), fitted to the simulated x and theta amplitudes of Table 4 at 2 and 4 Hz and of
Table 5 at 2 Hz (six cells, three cases an evaluation), from a start away from today's values.  Printed
per method: the final train objective, the evaluation at which it first came within 1 % of its final
value, the cells met, and each estimate with its standard error.
"""

import argparse
import csv
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "calibrate"))
from calib_helpers import TRUTH, calibration, flapcosim, measured  # noqa: E402

FREE = """
[free."coupling.kc"]
low = 5.0
high = 50.0
scale = "log"
start = 5.5

[free."mass.k"]
low = 10.0
high = 60.0
start = 58.0
"""

PAPER_CELLS = ["table_4.x_amp.2_hz_no_load", "table_4.theta_amp.2_hz_no_load", "table_4.x_amp.4_hz_no_load",
               "table_4.theta_amp.4_hz_no_load", "table_5.x_amp.2_hz_500_n_m", "table_5.theta_amp.2_hz_500_n_m"]
PAPER = """name = "paper_small"
scenario = "{scenario}"

[free."linkage.aux_lever.input_arm"]
low = 0.107
high = 0.120
start = 0.109

[free."ema.control.position.kp"]
low = 18.0
high = 26.0
start = 25.0
""" + "".join(f'\n[[targets]]\nkind = "paper"\ncell = "{c}"\n' for c in PAPER_CELLS) + """
[optimizer]
budget = {budget}
seed = 1
global = "{g}"
local = "{loc}"
"""

METHODS = [("sobol", "least_squares"), ("differential_evolution", "least_squares"), ("cma", "least_squares"),
           ("none", "least_squares"), ("sobol", "none")]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--budget", type=int, default=None, help="evaluations per method (40; 16 with --paper)")
    ap.add_argument("--paper", action="store_true", help="the reduced paper problem instead of the demo")
    a = ap.parse_args()
    if a.paper:
        return paper(a.workers, a.budget or 16)
    a.budget = a.budget or 40
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        measured(d)
        print("| global + local | final objective | evaluations to within 1 % | kc error / s.e. | k error / s.e. |")
        print("|---|---|---|---|---|")
        for g, loc in METHODS:
            cal = calibration(d, FREE, budget=a.budget, extra=f'global = "{g}"\nlocal = "{loc}"\n')
            out = d / f"out-{g}-{loc}"
            r = flapcosim("calibrate", cal, "--out", out, "--workers", a.workers, "--quiet")
            if r.returncode != 0:
                print(f"| {g} + {loc} | failed: {r.stderr.strip().splitlines()[-1]} | | | |")
                continue
            s = json.loads((out / "calibration.json").read_text())
            objs = [float(row["objective"]) for row in csv.DictReader(open(out / "evaluations.csv"))]
            first = None
            final = min(objs)
            for i, o in enumerate(objs, 1):
                if o <= 1.01 * final:
                    first = i
                    break
            errs = []
            for key, truth in TRUTH.items():
                p = s["parameters"][key]
                errs.append(f"{(p['value'] - truth) / p['std_error']:+.2f}" if p["std_error"] else "-")
            print(f"| {g} + {loc} | {final:.5g} | {first} of {len(objs)} | {errs[0]} | {errs[1]} |", flush=True)


def _first_within(objs: list[float]) -> int:
    final = min(objs)
    return next(i for i, o in enumerate(objs, 1) if o <= 1.01 * final)


def paper(workers: int, budget: int) -> None:
    import time

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        print(f"reduced paper problem: 2 free, {len(PAPER_CELLS)} cells, budget {budget}, {workers} workers")
        print("| global + local | final objective | evaluations to within 1 % | cells met | arm (mm) | position kp (1/s) | wall (s) |")
        print("|---|---|---|---|---|---|---|")
        for g, loc in METHODS:
            cal = d / f"paper-{g}-{loc}.toml"
            cal.write_text(PAPER.format(scenario=ROOT / "scenarios" / "paper" / "system.toml", budget=budget,
                                        g=g, loc=loc))
            out = d / f"out-{g}-{loc}"
            t0 = time.perf_counter()
            r = flapcosim("calibrate", cal, "--out", out, "--workers", workers, "--quiet", timeout=7200)
            wall = time.perf_counter() - t0
            if r.returncode != 0:
                print(f"| {g} + {loc} | failed: {r.stderr.strip().splitlines()[-1]} | | | | | |")
                continue
            s = json.loads((out / "calibration.json").read_text())
            objs = [float(row["objective"]) for row in csv.DictReader(open(out / "evaluations.csv"))]
            met = sum(bool(t["met"]) for t in s["targets"])
            cols = []
            for key, scale in (("linkage.aux_lever.input_arm", 1e3), ("ema.control.position.kp", 1.0)):
                p = s["parameters"][key]
                err = "n/a" if p["std_error"] is None else f"{p['std_error'] * scale:.3g}"
                cols.append(f"{p['value'] * scale:.4g} ± {err}")
            print(f"| {g} + {loc} | {min(objs):.5g} | {_first_within(objs)} of {len(objs)} | {met} of"
                  f" {len(s['targets'])} | {cols[0]} | {cols[1]} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
