"""Helpers of the sweep tests: the CLI in a subprocess, sweep files, summaries.

Sweeps run through `python -m flapcosim` in a child process: the local backend
forks workers, and the process that forks must not have loaded FMUs (this
pytest process may have, in other tests).
"""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
REFERENCE = Path(__file__).parent / "reference"

# the two-mass oscillator, short: each point is about 0.1 s of wall time
DEMO_SWEEP = """
extends = "{root}/scenarios/demo/two_mass.toml"
name = "demo_sweep"
[experiment]
stop = 1.0
[sweep]
{sweep}
[sweep.metrics]
x1_amplitude = "amplitude(mass.x)"
x2_amplitude = "amplitude(coupling.x, last=0.5)"
force_peak = "peak(coupling.force)"
"""


def flapcosim(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    """`flapcosim ARGS` in a child process (the session's FLAPCOSIM_CACHE is inherited)."""
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def demo_sweep(path: Path, sweep: str) -> Path:
    path.write_text(DEMO_SWEEP.format(root=ROOT.as_posix(), sweep=sweep))
    return path


def read_summary(path: Path) -> list[dict]:
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))


