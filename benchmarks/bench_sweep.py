"""Sweep speed-up: an 8-point sweep of the linkage (four clearance joints, 2 s simulated, about
1.2 s of wall time per point) on 2 local workers against 1, best of --repeat runs.

    python benchmarks/bench_sweep.py [--repeat 2] [--dask]

--dask also runs the sweep on a Dask scheduler and a 2-process worker started here on
127.0.0.1 (the Dask path: FMUs sent, points run in a point process per worker thread).
Prints the wall times, the CPU time the sweep's processes used (CPU / wall = the cores
they actually got), the speed-up, and the load average before and after: the figure
means little on a machine that is busy with other work.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SWEEP = f"""
extends = "{(ROOT / "scenarios" / "linkage" / "no_ema_j1234.toml").as_posix()}"
name = "bench_sweep"
[sweep]
mode = "grid"
[sweep.parameters]
"linkage.joint1.clearance" = [2e-5, 4e-5, 6e-5, 8e-5, 1e-4, 1.2e-4, 1.4e-4, 1.6e-4]
[sweep.metrics]
shaft_angle_amplitude = "amplitude(linkage.shaft_angle, last=1.0)"
peak_contact_force = "peak(linkage.joint1.contact_force)"
"""


def point_times(out: Path) -> float:
    """The mean wall time of one point inside its worker (summary.csv's wall_time_s)."""
    import csv

    with open(out / "summary.csv", newline="") as f:
        times = [float(r["wall_time_s"]) for r in csv.DictReader(f)]
    return sum(times) / len(times)


CPU = {}  # out folder -> CPU seconds the sweep's processes used


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def sweep(path: Path, out: Path, *extra) -> float:
    t0, c0 = time.perf_counter(), _children_cpu()
    proc = subprocess.run([sys.executable, "-m", "flapcosim", "sweep", str(path), "--out", str(out), "--quiet",
                           *map(str, extra)], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    CPU[out] = _children_cpu() - c0  # the command and its forked workers (a Dask cluster's are not children)
    if proc.returncode != 0:
        sys.exit(f"sweep failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall


def start_dask(tmp: Path) -> tuple[str, list]:
    dask = Path(sys.executable).with_name("dask")
    sched_file = tmp / "scheduler.json"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", sched_file], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    while not sched_file.is_file():
        time.sleep(0.2)
    time.sleep(0.2)
    address = json.loads(sched_file.read_text())["address"]
    procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                                   "--local-directory", tmp / "space"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, start_new_session=True))
    from distributed import Client

    with Client(address, timeout=30) as c:
        c.wait_for_workers(2, timeout=60)
    return address, procs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--dask", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        path = tmp / "sweep.toml"
        path.write_text(SWEEP)
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        sweep(path, tmp / "warm", "--workers", 2)  # builds the FMU, fills numba's cache
        ones = [sweep(path, tmp / f"w1-{i}", "--workers", 1) for i in range(a.repeat)]
        twos = [sweep(path, tmp / f"w2-{i}", "--workers", 2) for i in range(a.repeat)]
        one, two = min(ones), min(twos)
        for label, walls, prefix in (("1 worker ", ones, "w1"), ("2 workers", twos, "w2")):
            best = tmp / f"{prefix}-{walls.index(min(walls))}"
            print(f"8 points, {label}: {min(walls):6.2f} s wall, {CPU[best]:6.2f} s CPU ({CPU[best] / min(walls):.2f} cores)"
                  f", a point {point_times(best):.2f} s;  runs: {' '.join(f'{x:.2f}' for x in walls)}")
        print(f"speed-up {one / two:.2f}")
        if a.dask:
            address, procs = start_dask(tmp)
            try:
                sweep(path, tmp / "dwarm", "--scheduler", address)
                d = min(sweep(path, tmp / f"d-{i}", "--scheduler", address) for i in range(a.repeat))
                print(f"8 points, Dask, 2 worker processes: {d:6.2f} s   speed-up {one / d:.2f} over 1 local worker"
                      f"   (a point: {point_times(tmp / 'd-0'):.2f} s in its child process)")
            finally:
                for p in reversed(procs):
                    os.killpg(p.pid, signal.SIGTERM)
                    p.wait(timeout=30)
        print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
