"""EMA speed: 2 s simulated of the 10 mm / 2 Hz sine, EMA alone (budget 0.5 s wall on one core).

Prints: the one-time JIT compile (fresh numba cache, child process), the physics model alone
(Python loop over EmaModel.step) at communication steps 1e-4 and 1e-3 s, and EMA.fmu run by
flapcosim (scenarios/ema/sine_2hz.toml, warm numba cache).  Run: python benchmarks/bench_ema.py
"""

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COLD = """
import time
t0 = time.perf_counter()
from flapcosim.ema.model import EmaModel
m = EmaModel(); m.initialize(0.0); m.step(0.0, 1e-4, 0.0, 0.0, 0.0)
print(time.perf_counter() - t0)
"""


def main():
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True, text=True, check=True)
        print(f"JIT compile (cold numba cache, import + first step): {float(out.stdout):.2f} s")

    from flapcosim.ema.model import simulate

    cmd = lambda t: 0.01 * math.sin(2 * math.pi * 2.0 * t)  # noqa: E731
    simulate(command=cmd, stop=0.01, step=1e-4)  # load the cached kernel
    for step in (1e-4, 1e-3):
        best = min(_timed(lambda: simulate(command=cmd, stop=2.0, step=step)) for _ in range(3))
        print(f"physics model, 2 s at 2 Hz, communication step {step:g} s: {best:.3f} s wall")

    from flapcosim.fmutools import project_fmus
    from flapcosim.cosim.runner import run_file

    project_fmus.ensure("EMA")
    scenario = Path(__file__).resolve().parents[1] / "scenarios" / "ema" / "sine_2hz.toml"
    run_file(scenario)  # extraction and numba cache of the FMU's own copy
    for step in (1e-4, 1e-3):
        res = min((run_file(scenario, step=step) for _ in range(3)), key=lambda r: r.wall_time)
        print(f"EMA.fmu in flapcosim, 2 s at 2 Hz, step {step:g} s: {res.wall_time:.3f} s wall "
              f"(runner's stepping loop, {res.steps_done} steps)")


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
