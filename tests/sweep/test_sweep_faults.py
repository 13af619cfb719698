"""Sweeps under faults: crashing and hanging points, a Dask worker killed, the sweep process killed.

The Dask tests run a real scheduler and worker processes (conftest.dask_cluster); the faulty points
use tests/faulty_fmu (conftest.faulty_fmu), the others the demo oscillator.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sweep_helpers import ROOT, demo_sweep, flapcosim, read_summary

FAULTY_SWEEP = """
extends = "{root}/scenarios/demo/two_mass.toml"
name = "faulty_sweep"
[experiment]
stop = 1.0
{experiment}
[fmus.mass]
fmu = "{fmu}"
{isolation}
[fmus.mass.parameters]
fault_at = 0.5
[sweep]
mode = "zip"
[sweep.parameters]
"mass.fault" = ["none", "{fault}", "none"]
"mass.x0" = [0.5, 1.0, 2.0]
[sweep.metrics]
x1_amplitude = "amplitude(mass.x)"
"""

# six points of about a second each (10 s of the oscillator at 1e-3 s)
SLOW = """
mode = "zip"
[sweep.parameters]
"experiment.stop" = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
"mass.x0" = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
"""


def faulty_sweep(path: Path, fmu, fault: str, isolation: str = 'isolation = "process"', experiment="") -> Path:
    path.write_text(FAULTY_SWEEP.format(root=ROOT.as_posix(), fmu=Path(fmu).as_posix(), fault=fault,
                                        isolation=isolation, experiment=experiment))
    return path


def _wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.05)


def _sweep_process(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "flapcosim", "sweep", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("isolation, workers, message", [
    ("", 1, "the worker process died"),
    ("", 2, "the worker process died"),
    ('isolation = "process"', 2,
     "instance 'mass': fmi2DoStep: the FMU's process died (signal SIGSEGV) at t=0.5 s"),
])
def test_a_crashing_point_is_a_failed_row_and_the_sweep_goes_on(tmp_path, faulty_fmu, demo_fmus, isolation, workers,
                                                                 message):
    out = tmp_path / "out"
    proc = flapcosim("sweep", faulty_sweep(tmp_path / "s.toml", faulty_fmu, "segfault", isolation), "--out", out,
                     "--workers", workers)
    assert proc.returncode == 1
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert message in rows[1]["message"]
    if isolation:  # the crashed point keeps its rows up to the last good step
        lines = (out / "points" / "p001" / "timeseries.csv").read_text().splitlines()
        assert len(lines) == 1 + 51 and lines[-1].startswith("0.5,")


def test_a_hanging_point_on_dask_is_ended_by_call_timeout_and_recorded_as_failed(tmp_path, faulty_fmu,
                                                                                  dask_cluster):
    path = faulty_sweep(tmp_path / "h.toml", faulty_fmu, "hang", experiment="call_timeout = 5.0")
    t0 = time.monotonic()
    proc = flapcosim("sweep", path, "--out", tmp_path / "out", "--scheduler", dask_cluster["address"], timeout=120)
    assert time.monotonic() - t0 < 60  # the FMU sleeps for an hour
    assert proc.returncode == 1, proc.stderr
    rows = read_summary(tmp_path / "out" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert ("instance 'mass': fmi2DoStep did not return within 5 s (call_timeout) at t=0.5 s"
            in rows[1]["message"])


def test_a_dask_worker_killed_mid_sweep_has_its_points_run_elsewhere(tmp_path, dask_cluster):
    from distributed import Client

    out = tmp_path / "out"
    sweep = _sweep_process(demo_sweep(tmp_path / "slow.toml", SLOW), "--out", out, "--scheduler",
                           dask_cluster["address"], "--quiet")
    with Client(dask_cluster["address"], timeout=30) as client:
        try:
            busy = {}
            _wait_for(lambda: busy.update({w: ts for w, ts in client.processing().items() if ts}) or busy, 60,
                      "a worker running a point")
            worker = next(iter(busy))
            pid = client.run(os.getpid, workers=[worker])[worker]
            os.kill(pid, signal.SIGKILL)  # a worker process of the cluster this module started
            stdout, stderr = sweep.communicate(timeout=180)
        finally:
            sweep.kill()
            sweep.wait()
        client.wait_for_workers(2, timeout=60)  # its nanny restarts it, for the tests that follow
    assert sweep.returncode == 0, stderr
    rows = read_summary(out / "summary.csv")
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        meta = json.loads((out / "points" / r["id"] / "run.json").read_text())
        assert meta["status"] == "ok" and meta["steps_done"] == 10000


def test_a_point_the_scheduler_cancels_runs_again(tmp_path, dask_cluster):
    """distributed's wait raises FuturesCancelledError when the scheduler drops a task (seen as "already
    forgotten" around a worker's death): the point is submitted again, and the sweep goes on."""
    from distributed import Client, Future

    out = tmp_path / "out"
    sweep = _sweep_process(demo_sweep(tmp_path / "slow.toml", SLOW), "--out", out, "--scheduler",
                           dask_cluster["address"], "--quiet")
    with Client(dask_cluster["address"], timeout=30) as client:
        try:
            running = set()
            _wait_for(lambda: running.update(k for keys in client.processing().values() for k in keys
                                             if str(k).startswith("flapcosim-")) or running, 60,
                      "a point running")
            key = next(iter(running))
            client.cancel([Future(key, client)], force=True)  # for every client: as the scheduler's own drop
            stdout, stderr = sweep.communicate(timeout=300)
        finally:
            sweep.kill()
            sweep.wait()
    assert sweep.returncode == 0, stderr
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    rows = read_summary(out / "summary.csv")
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows), rows


def test_a_killed_sweep_resumes_keeping_every_finished_point_and_running_none_twice(tmp_path, dask_cluster):
    out = tmp_path / "out"
    path = demo_sweep(tmp_path / "slow.toml", SLOW)
    sweep = _sweep_process(path, "--out", out, "--scheduler", dask_cluster["address"], "--quiet")
    try:
        def two_done():  # the summary is rewritten as points finish
            summary = out / "summary.csv"
            return summary.is_file() and sum(r["status"] == "ok" for r in read_summary(summary)) >= 2
        _wait_for(two_done, 120, "two points in the summary")
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
    finally:
        sweep.kill()
        sweep.wait()
    rows = read_summary(out / "summary.csv")  # what the summary held when the sweep was killed
    assert len(rows) == 6 and {r["status"] for r in rows} <= {"ok", "not run"}
    finished = {}
    for p in (out / "points").iterdir():
        meta = p / "run.json"
        if meta.is_file() and json.loads(meta.read_text())["status"] == "ok":
            finished[p.name] = (meta.read_bytes(), (p / "timeseries.csv").read_bytes())
    assert {r["id"] for r in rows if r["status"] == "ok"} <= set(finished)

    again = flapcosim("sweep", path, "--out", out, "--scheduler", dask_cluster["address"], "--resume", timeout=240)
    assert again.returncode == 0, again.stderr
    assert f"({len(finished)} already done)" in again.stdout
    rows = read_summary(out / "summary.csv")
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows)
    for pid, (meta, series) in finished.items():  # not run again: the files are the very same
        assert (out / "points" / pid / "run.json").read_bytes() == meta
        assert (out / "points" / pid / "timeseries.csv").read_bytes() == series
