"""Wall time of the whole paper report, optionally side by side with another revision.

    python benchmarks/bench_report.py [--workers 2] [--repeat N] [--against REV]

Runs `flapcosim report paper --workers N` (every case, the figures and the co-simulation error
study) into a temporary folder, in a fresh process, and prints its wall time and summary line
with the reference loop measured just before.  --against REV checks REV out into a temporary
worktree with its own virtual environment (as bench_paper.py does) and runs it too, old and new
alternating, --repeat times each; both share $FLAPCOSIM_CACHE (the same FMU sources give the same
FMUs and kernels).  Before the first timed run each side compiles its monolithic reference's
kernels (cached in its package's __pycache__) with a short run.  Figures are of this machine at
this moment only: compare the two sides of one run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
WARM_UP = ("try:\n"  # the package's layout since issue 16, then the flat one of older revisions
           "    from flapcosim.paper.monolithic import simulate; from flapcosim.paper.cases import case_path\n"
           "except ImportError:\n"
           "    from flapcosim.monolithic import simulate; from flapcosim.paper_cases import case_path\n"
           "simulate(case_path('s54_ema_j1'), stop_time=0.01)")


def report(python: str, root: Path, workers: int, out: Path) -> tuple[float, str]:
    """(wall time, the report's last line) of one `report paper` in a fresh process."""
    cmd = [python, "-m", "flapcosim", "report", "paper", "--workers", str(workers), "--out", str(out)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=root)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise SystemExit(f"bench_report: report paper failed in {root} (exit {p.returncode}): {tail}")
    return wall, p.stdout.strip().splitlines()[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2, help="report paper --workers (default 2)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per side")
    ap.add_argument("--against", metavar="REV", help="also run REV (a git revision) side by side")
    a = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from bench_paper import setup_against
    from reference_loop import print_reference_loop

    sides = [("new", sys.executable, ROOT)]
    with tempfile.TemporaryDirectory() as tmp:
        try:
            if a.against:
                print(f"setting up {a.against} in a temporary worktree and venv ...", flush=True)
                py, wt = setup_against(a.against, Path(tmp))
                sides.insert(0, ("old", py, wt))
            for _, py, root in sides:
                subprocess.run([py, "-c", WARM_UP], check=True, cwd=root, capture_output=True)
            walls: dict[str, list[float]] = {side: [] for side, _, _ in sides}
            for k in range(max(1, a.repeat)):
                for side, py, root in sides:  # alternate old and new: both see the same machine
                    print_reference_loop()
                    wall, summary = report(py, root, a.workers, Path(tmp) / f"report-{side}-{k}")
                    walls[side].append(wall)
                    print(f"  {side}: report paper --workers {a.workers}: {wall:.1f} s wall; {summary}", flush=True)
            print_reference_loop()
        finally:
            if a.against:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(Path(tmp) / "worktree")],
                               capture_output=True)
    best = {side: min(w) for side, w in walls.items()}
    print("best: " + ", ".join(f"{side} {w:.1f} s" for side, w in best.items())
          + (f"; speed-up {best['old'] / best['new']:.2f}x" if a.against else ""))


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    main()
