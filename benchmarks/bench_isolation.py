"""Cost of crash isolation per macro step: the paper system in-process and isolated, side by side.

The system is set up as `flapcosim run` does it; only the macro steps are timed (an isolated
instance first starts a Python process and loads its FMU there, once per run).  The two modes
alternate, and the best of the repetitions counts, since the machine may be shared (the median is
printed too); each line also gives the CPU time the master and the instance processes used per
step (/proc/PID/schedstat), which the machine's other jobs do not inflate as they do the wall
time.  First the reference loop, and what a bare hand-over costs here: a round trip between two
processes through pipes (and through eventfds), on one core and on two (where the other core has
to be woken).  With --variants the
isolated run is also measured without what makes it cheap, to show what each part buys: without
the one-core pin (affinity.OneCore), with each doStep sent at once (three round trips per
macro step instead of two), and with neither (the proxy as it was first merged).
Run: python benchmarks/bench_isolation.py [SCENARIO] [--steps N] [--reps N] [--only INSTANCE] [--variants]
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def per_step(path: str, isolate: bool, steps: int, only: str | None = None, pin: bool = True,
             hold_steps: bool = True) -> float:
    from flapcosim.cosim import affinity, isolation
    from flapcosim.cosim.algorithm import Coupling
    from flapcosim.cosim.scenario_files import load
    from flapcosim.cosim.system import describe, instantiate

    sc = load(path, isolate=isolate and only is None)
    if isolate and only is not None:
        sc.fmus[only]["isolation"] = "process"
    system = describe(sc)
    take, do_step = affinity.OneCore.take, isolation.IsolatedSlave.do_step
    if not pin:
        affinity.OneCore.take = lambda self: setattr(self, "users", self.users + 1)
    if not hold_steps:
        isolation.IsolatedSlave.do_step = lambda self, t, h: (do_step(self, t, h), self._fetch())[0]
    try:
        instantiate(system)
        coupling = Coupling(system)
        coupling.initialize(sc.experiment.start)
        coupling.macro_step(0)
        pids = [os.getpid()] + [s._proc.pid for s in system.slaves.values() if isinstance(s, isolation.IsolatedSlave)]
        cpu0 = sum(map(cpu_ns, pids))
        t0 = time.perf_counter()
        for n in range(1, steps + 1):
            coupling.macro_step(n)
        wall = (time.perf_counter() - t0) / steps
        return wall, (sum(map(cpu_ns, pids)) - cpu0) * 1e-9 / steps
    finally:
        system.free()
        affinity.OneCore.take, isolation.IsolatedSlave.do_step = take, do_step


def cpu_ns(pid: int) -> int:
    """CPU time a process has used so far [ns] (its main thread: the master's run is there)."""
    with open(f"/proc/{pid}/schedstat") as f:
        return int(f.read().split()[0])


def round_trip(cpus: tuple[int, int] | None, eventfd: bool = False, n: int = 20000) -> float:
    """Seconds per round trip between this process and a forked child, pinned to `cpus`: one byte
    over a pipe each way, or a count through an eventfd each way."""
    if eventfd:
        a, b = os.eventfd(0), os.eventfd(0)
        send, receive, fds = (lambda fd: os.eventfd_write(fd, 1)), os.eventfd_read, (a, b)
        there, back = (a, a), (b, b)
    else:
        r1, w1 = os.pipe()
        r2, w2 = os.pipe()
        send, receive, fds = (lambda fd: os.write(fd, b"x")), (lambda fd: os.read(fd, 1)), (r1, w1, r2, w2)
        there, back = (w1, r1), (w2, r2)
    pid = os.fork()
    if pid == 0:
        if cpus:
            os.sched_setaffinity(0, {cpus[1]})
        for _ in range(n):
            receive(there[1])
            send(back[0])
        os._exit(0)
    mask = os.sched_getaffinity(0)
    if cpus:
        os.sched_setaffinity(0, {cpus[0]})
    t0 = time.perf_counter()
    for _ in range(n):
        send(there[0])
        receive(back[1])
    dt = (time.perf_counter() - t0) / n
    os.waitpid(pid, 0)
    os.sched_setaffinity(0, mask)
    for fd in fds:
        os.close(fd)
    return dt


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "paper" / "s54_ema_ideal.toml"))
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--only", metavar="INSTANCE", help="isolate this instance only (default: every instance)")
    p.add_argument("--variants", action="store_true",
                   help="also measure the isolated run unpinned, with each doStep sent at once, and with neither")
    a = p.parse_args()
    from reference_loop import print_reference_loop

    print_reference_loop()

    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) >= 2:  # before any FMU is loaded: the measurement forks
        for kind in ("pipe", "eventfd"):
            same = min(round_trip((cpus[0], cpus[0]), kind == "eventfd") for _ in range(3))
            other = min(round_trip((cpus[0], cpus[1]), kind == "eventfd") for _ in range(3))
            print(f"bare {kind} round trip: {same * 1e6:.1f} us on one core, {other * 1e6:.1f} us across two")
    per_step(a.scenario, False, 10)  # build the FMUs and load numba's kernels once
    modes = {"in-process": (False, True, True), "isolated": (True, True, True)}
    if a.variants:
        modes.update({"unpinned": (True, False, True), "3 trips": (True, True, False),
                      "3 trips, unpinned": (True, False, False)})
    walls = {m: [] for m in modes}
    for rep in range(a.reps):
        for mode, (isolate, pin, hold) in modes.items():
            wall, cpu = per_step(a.scenario, isolate, a.steps, a.only, pin, hold)
            walls[mode].append(wall)
            print(f"rep {rep + 1}: {mode:<18} {wall * 1e6:7.1f} us/step, CPU of master and instances {cpu * 1e6:7.1f}"
                  " us/step", flush=True)
    which = f"'{a.only}' isolated" if a.only else "every instance isolated"
    base = min(walls["in-process"])
    print(f"{Path(a.scenario).name}, {which} ({a.reps} repetitions of {a.steps} steps), best (median) us/step: "
          + ", ".join(f"{m} {min(w) * 1e6:.1f} ({statistics.median(w) * 1e6:.1f})"
                      + ("" if m == "in-process" else f" = {min(w) / base:.2f}x") for m, w in walls.items()))

if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # pythonfmu FMUs loaded here can crash at interpreter teardown
