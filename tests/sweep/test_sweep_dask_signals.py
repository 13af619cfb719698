"""SIGINT / SIGTERM to `flapcosim sweep --scheduler`: on a real Dask cluster (conftest.dask_cluster)
the command stops within seconds, the points in flight stop at their macro step (recorded as
interrupted, not as failures), the finished ones are kept, and --resume runs the rest without
running a finished point again.  The same for `report paper --ensemble --scheduler`:
test_ensemble_report.py, whose cluster has the paper FMUs' numba kernels compiled already."""

import json
import signal
import subprocess
import sys
import time

import pytest

from sweep_helpers import (demo_sweep, flapcosim, one_point_per_worker, read_summary, run_status, stopped_within,
                           wait_for)

# two short points, then two that would take minutes: signalled while those run on the two workers
POINTS = """
mode = "zip"
[sweep.parameters]
"experiment.stop" = [0.5, 0.5, {long}, {long}]
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_dask_sweep_stops_its_points_in_flight_and_resume_runs_the_rest(tmp_path, dask_cluster, sig):
    path = demo_sweep(tmp_path / "s.toml", POINTS.format(long=2000.0))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "sweep", str(path), "--out", str(out),
                             "--scheduler", dask_cluster["address"]], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    wait_for(lambda: all(run_status(out / "points" / p / "run.json") == "ok" for p in ("p000", "p001")), proc, 120,
              "the short points")
    wait_for(lambda: one_point_per_worker(dask_cluster["address"]), proc, 60, "the long points, one per worker")
    time.sleep(1.0)  # stepping now
    proc.send_signal(sig)
    err = stopped_within(proc, 8)  # the long points would take minutes
    assert proc.returncode == 128 + sig, err
    assert err.strip().splitlines()[-1] == (
        f"flapcosim: sweep interrupted by {sig.name}: 2 of 4 points finished (summary in {out / 'summary.csv'});"
        " --resume runs the rest")
    assert "Fatal" not in err and "died" not in err and "failed" not in err
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "interrupted", "interrupted"]
    for p in ("p002", "p003"):  # stopped at a macro step, on the worker, and their files came back
        meta = json.loads((out / "points" / p / "run.json").read_text())
        assert meta["status"] == "interrupted" and meta["signal"] == sig.name and 0 < meta["stopped_at"] < 2000.0
        lines = (out / "points" / p / "timeseries.csv").read_text().splitlines()
        assert float(lines[-1].split(",")[0]) == meta["stopped_at"]
    done = {p: (out / "points" / p / "run.json").stat().st_mtime_ns for p in ("p000", "p001")}

    path.write_text(path.read_text().replace("2000.0", "0.25"))  # the rest, made short
    again = flapcosim("sweep", path, "--out", out, "--resume", "--scheduler", dask_cluster["address"])
    assert again.returncode == 0, again.stderr
    assert "(2 already done)" in again.stdout
    assert [r["status"] for r in read_summary(out / "summary.csv")] == ["ok"] * 4
    assert {p: (out / "points" / p / "run.json").stat().st_mtime_ns for p in done} == done  # none ran twice


def test_a_signalled_dask_sweep_does_not_start_the_points_left(tmp_path, dask_cluster):
    """Eight long points on two workers: the six queued never run, not even after the signal."""
    path = demo_sweep(tmp_path / "s.toml", f"[sweep.parameters]\n\"mass.x0\" = {[0.5 + k for k in range(8)]}\n"
                      "\"experiment.stop\" = [2000.0]\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "sweep", str(path), "--out", str(out),
                             "--scheduler", dask_cluster["address"], "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    from distributed import Client

    with Client(dask_cluster["address"], timeout=30) as client:
        wait_for(lambda: sum(map(len, client.processing().values())) >= 2, proc, 60, "two points running")
        time.sleep(1.0)
        proc.send_signal(signal.SIGTERM)
        err = stopped_within(proc, 8)
        assert proc.returncode == 143, err
        rows = read_summary(out / "summary.csv")
        assert sorted(r["status"] for r in rows) == ["interrupted"] * 2 + ["not run"] * 6
        assert sorted(p.name for p in (out / "points").iterdir()) == sorted(
            r["id"] for r in rows if r["status"] == "interrupted")
        wait_for(lambda: not any(client.processing().values()), None, 15, "the cluster idle")  # nothing left on it



HANGING = """
extends = "{root}/scenarios/demo/two_mass.toml"
name = "hanging_sweep"
[experiment]
stop = 1.0
[fmus.mass]
fmu = "{fmu}"
[fmus.mass.parameters]
fault_at = 0.5
[sweep]
mode = "zip"
[sweep.parameters]
"mass.fault" = ["none", "hang", "none"]
"""


def test_a_point_stuck_in_an_fmu_call_is_given_up_after_the_grace_and_its_worker_freed(tmp_path, faulty_fmu,
                                                                                         dask_cluster):
    """Not isolated, a hung doStep cannot stop at its macro step: 10 s (STOP_GRACE) after the signal the
    sweep kills that point's process on its worker, leaves the point `not run` and exits 143."""
    from distributed import Client

    from sweep_helpers import ROOT

    path = tmp_path / "h.toml"
    path.write_text(HANGING.format(root=ROOT.as_posix(), fmu=faulty_fmu.as_posix()))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "sweep", str(path), "--out", str(out),
                             "--scheduler", dask_cluster["address"], "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    wait_for(lambda: [run_status(out / "points" / p / "run.json") for p in ("p000", "p002")] == ["ok", "ok"], proc,
             120, "the two good points")
    time.sleep(1.0)  # the hanging point sleeps in its doStep by now
    proc.send_signal(signal.SIGTERM)
    err = stopped_within(proc, 20)
    assert proc.returncode == 143, err
    assert [r["status"] for r in read_summary(out / "summary.csv")] == ["ok", "not run", "ok"]
    assert not (out / "points" / "p001").exists()
    with Client(dask_cluster["address"], timeout=30) as client:  # its worker is free again
        wait_for(lambda: not any(client.processing().values()), None, 15, "the cluster idle")
