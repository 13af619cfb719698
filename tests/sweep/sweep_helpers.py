"""Helpers of the sweep tests: the CLI in a subprocess, sweep files, summaries.

Sweeps run through `python -m flapcosim` in a child process: the local backend
forks workers, and the process that forks must not have loaded FMUs (this
pytest process may have, in other tests).
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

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


def wait_for(predicate, proc, timeout: float, what: str):
    """Wait until `predicate()`; fail if it takes longer than `timeout` s or the process `proc` (if
    given) ends first."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if (proc is not None and proc.poll() is not None) or time.monotonic() > deadline:
            if proc is not None:
                proc.kill()
            pytest.fail(f"waiting for {what}: {proc.communicate() if proc is not None else 'timed out'}")
        time.sleep(0.05)


def one_point_per_worker(address: str, n: int = 2) -> bool:
    """Whether the cluster runs n tasks, one on each of n workers (so none waits in a worker's queue)."""
    from distributed import Client

    with Client(address, timeout=30) as client:
        busy = [len(keys) for keys in client.processing().values() if keys]
    return busy == [1] * n


def stopped_within(proc, seconds: float) -> str:
    """The stderr of `proc`, which must end within `seconds` (it is killed if it does not)."""
    t0 = time.monotonic()
    try:
        _, err = proc.communicate(timeout=seconds)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"still running {seconds} s after the signal: {proc.communicate()}")
    assert time.monotonic() - t0 < seconds
    return err


def run_status(path):
    try:
        return json.loads(path.read_text())["status"]
    except (FileNotFoundError, json.JSONDecodeError):
        return None
