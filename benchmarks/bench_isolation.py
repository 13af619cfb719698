"""Cost of crash isolation per macro step: the paper system in-process and isolated, side by side.

The system is set up as `flapcosim run` does it; only the macro steps are timed (an isolated
instance first starts a Python process and loads its FMU there, once per run).  The two modes
alternate, and the best of the repetitions counts, since the machine may be shared.  First, what
a bare hand-over costs here: a one-byte pipe round trip between two processes on one core and on
two (where the other core has to be woken).
Run: python benchmarks/bench_isolation.py [SCENARIO] [--steps N] [--reps N] [--only INSTANCE]
"""

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def per_step(path: str, isolate: bool, steps: int, only: str | None = None) -> float:
    from flapcosim.cosim.algorithm import Coupling
    from flapcosim.cosim.scenario_files import load
    from flapcosim.cosim.system import describe, instantiate

    sc = load(path, isolate=isolate and only is None)
    if isolate and only is not None:
        sc.fmus[only]["isolation"] = "process"
    system = describe(sc)
    try:
        instantiate(system)
        coupling = Coupling(system)
        t = sc.experiment.start
        for s in system.slaves.values():
            s.enter_initialization_mode()
        coupling.exchange(t)
        coupling.set_initial_inputs(t)
        coupling.exchange(t)
        for s in system.slaves.values():
            s.exit_initialization_mode()
        coupling.exchange(t)
        coupling.macro_step(0)
        t0 = time.perf_counter()
        for n in range(1, steps + 1):
            coupling.macro_step(n)
        return (time.perf_counter() - t0) / steps
    finally:
        system.free()


def pipe_round_trip(cpus: tuple[int, int] | None, n: int = 20000) -> float:
    """Seconds per one-byte round trip between this process and a forked child, pinned to `cpus`."""
    r1, w1 = os.pipe()
    r2, w2 = os.pipe()
    pid = os.fork()
    if pid == 0:
        if cpus:
            os.sched_setaffinity(0, {cpus[1]})
        for _ in range(n):
            os.read(r1, 1)
            os.write(w2, b"x")
        os._exit(0)
    mask = os.sched_getaffinity(0)
    if cpus:
        os.sched_setaffinity(0, {cpus[0]})
    t0 = time.perf_counter()
    for _ in range(n):
        os.write(w1, b"x")
        os.read(r2, 1)
    dt = (time.perf_counter() - t0) / n
    os.waitpid(pid, 0)
    os.sched_setaffinity(0, mask)
    for fd in (r1, w1, r2, w2):
        os.close(fd)
    return dt


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "paper" / "s54_ema_ideal.toml"))
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--only", metavar="INSTANCE", help="isolate this instance only (default: every instance)")
    a = p.parse_args()

    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) >= 2:  # before any FMU is loaded: the measurement forks
        same = min(pipe_round_trip((cpus[0], cpus[0])) for _ in range(3))
        other = min(pipe_round_trip((cpus[0], cpus[1])) for _ in range(3))
        print(f"bare pipe round trip: {same * 1e6:.1f} us on one core, {other * 1e6:.1f} us across two")
    per_step(a.scenario, False, 10)  # build the FMUs and load numba's kernels once
    best = {False: float("inf"), True: float("inf")}
    for rep in range(a.reps):
        for isolate in (False, True):
            cost = per_step(a.scenario, isolate, a.steps, a.only)
            best[isolate] = min(best[isolate], cost)
            print(f"rep {rep + 1}: {'isolated  ' if isolate else 'in-process'} {cost * 1e6:7.1f} us/step", flush=True)
    which = f"'{a.only}' isolated" if a.only else "every instance isolated"
    print(f"{Path(a.scenario).name}, {which}: in-process {best[False] * 1e6:.1f} us/step, isolated {best[True] * 1e6:.1f}"
          f" us/step, ratio {best[True] / best[False]:.2f} (best of {a.reps}, {a.steps} steps each)")


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # pythonfmu FMUs loaded here can crash at interpreter teardown
