"""A real Dask scheduler and worker processes on 127.0.0.1, for the tests of --scheduler (sweep, life)."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _stop(proc: subprocess.Popen) -> None:
    """End a process group started here: SIGTERM, then SIGKILL if it lingers."""
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=15)


@contextlib.contextmanager
def dask_cluster(tmp: Path, nworkers: int = 2, worker_cwd: Path | None = None):
    """A scheduler and `nworkers` worker processes of 1 thread each; yields {"address", "worker_cache"}.
    The workers have a FLAPCOSIM_CACHE of their own (the FMUs reach them through the run, not the
    session's cache) and run in `worker_cwd` (default: the test's folder)."""
    from distributed import Client

    sched_file = tmp / "scheduler.json"
    dask = Path(sys.executable).with_name("dask")
    procs = []
    try:
        # worker-saturation 1.0: a worker is handed a task only when a thread of it is free, so the points
        # start in the order they were submitted.  Dask's default (1.1) hands a 1-thread worker two, and it
        # may run the second first: a long point then held a short one queued behind it for its whole run,
        # and the signal tests, which wait for the short points before they signal the long ones, failed
        scheduler_env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}
        procs.append(subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", sched_file], stdout=open(tmp / "scheduler.log", "w"), stderr=subprocess.STDOUT,
            start_new_session=True, env=scheduler_env))
        deadline = time.monotonic() + 60
        while not sched_file.is_file():
            if procs[0].poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"dask scheduler did not start: {(tmp / 'scheduler.log').read_text()[-2000:]}")
            time.sleep(0.2)
        time.sleep(0.2)  # the file is written whole, but give the writer a moment
        address = json.loads(sched_file.read_text())["address"]
        env = {**os.environ, "FLAPCOSIM_CACHE": str(tmp / "worker-cache")}
        procs.append(subprocess.Popen(
            [dask, "worker", address, "--nworkers", str(nworkers), "--nthreads", "1", "--no-dashboard",
             "--local-directory", tmp / "worker-space"], stdout=open(tmp / "worker.log", "w"),
            stderr=subprocess.STDOUT, start_new_session=True, env=env, cwd=worker_cwd))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(nworkers, timeout=60)
        yield {"address": address, "worker_cache": tmp / "worker-cache"}
    finally:
        for p in reversed(procs):
            _stop(p)
