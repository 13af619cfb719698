"""`flapcosim sweep --scheduler`: a real Dask scheduler and worker processes on 127.0.0.1 (conftest.dask_cluster)."""

import numpy as np

from sweep_helpers import demo_sweep, flapcosim, read_summary

GRID = """
mode = "grid"
[sweep.parameters]
"coupling.kc" = [10.0, 40.0]
"mass.x0" = [0.5, 1.0]
"""


def _without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_a_dask_sweep_gives_the_summary_and_files_of_the_local_run(tmp_path, dask_cluster):
    path = demo_sweep(tmp_path / "grid.toml", GRID)
    remote = flapcosim("sweep", path, "--out", tmp_path / "dask", "--scheduler", dask_cluster["address"])
    assert remote.returncode == 0, remote.stderr
    local = flapcosim("sweep", path, "--out", tmp_path / "local", "--workers", 2)
    assert local.returncode == 0, local.stderr
    rows = read_summary(tmp_path / "dask" / "summary.csv")
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert _without_wall_time(rows) == _without_wall_time(read_summary(tmp_path / "local" / "summary.csv"))
    for r in rows:  # the points' files came back from the workers
        a = np.loadtxt(tmp_path / "dask" / "points" / r["id"] / "timeseries.csv", delimiter=",", skiprows=1)
        b = np.loadtxt(tmp_path / "local" / "points" / r["id"] / "timeseries.csv", delimiter=",", skiprows=1)
        assert np.array_equal(a, b)
    # the workers ran the FMU files the sweep sent (their own cache holds them), not builds of their own
    received = sorted(p.name for p in (dask_cluster["worker_cache"] / "received").glob("*/*.fmu"))
    assert received == ["OscillatorCoupling.fmu", "OscillatorMass.fmu"]
    assert not (dask_cluster["worker_cache"] / "fmus").exists()


def test_a_failing_point_on_dask_is_recorded_and_resume_reuses_the_rest(tmp_path, dask_cluster):
    path = demo_sweep(tmp_path / "f.toml", """
mode = "zip"
[sweep.parameters]
"mass.fail_at" = [-1.0, 0.5, -1.0, -1.0]
"mass.x0" = [0.5, 1.0, 2.0, 4.0]
""")
    out = tmp_path / "out"
    proc = flapcosim("sweep", path, "--out", out, "--scheduler", dask_cluster["address"])
    assert proc.returncode == 1
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "ok"]
    assert "instance 'mass'" in rows[1]["message"] and "t=0.5" in rows[1]["message"]
    again = flapcosim("sweep", path, "--out", out, "--scheduler", dask_cluster["address"], "--resume")
    assert again.returncode == 1 and "(3 already done)" in again.stdout


def test_an_unreachable_scheduler_is_bad_input(tmp_path, demo_fmus):
    path = demo_sweep(tmp_path / "g.toml", GRID)
    proc = flapcosim("sweep", path, "--out", tmp_path / "out", "--scheduler", "tcp://127.0.0.1:9")
    assert proc.returncode == 2
    assert "--scheduler tcp://127.0.0.1:9: cannot connect" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_point_process_that_dies_fails_only_its_point(tmp_path, demo_fmus):
    """The task function outside Dask: its point process is killed mid-run (as a crash in an FMU would)."""
    import os
    import signal
    import threading
    from pathlib import Path

    from flapcosim.sweeps import dask_cluster as sweep_dask
    from flapcosim.sweeps.points import make_jobs
    from flapcosim.sweeps.file import load_sweep

    sw = load_sweep(demo_sweep(tmp_path / "long.toml", '[sweep.parameters]\n"experiment.stop" = [300.0, 0.5]\n'))
    jobs = make_jobs(sw, tmp_path / "out")
    fmus = [[inst, sha, Path(path).name, Path(path).read_bytes()] for inst, (path, sha) in sw.fmu_files.items()]
    proc = sweep_dask._point_process(frozenset(sha for _, sha, _, _ in fmus))
    killer = threading.Timer(1.0, os.kill, (proc.pid, signal.SIGKILL))
    killer.start()
    try:
        row, files = sweep_dask.run_point_remote(jobs[0], fmus)
        assert row["status"] == "failed" and "the point's process died (exit code -9)" in row["message"]
        assert files == {}
        row, files = sweep_dask.run_point_remote(jobs[1], fmus)  # a new point process takes the next point
        assert row["status"] == "ok" and sorted(files) == ["run.json", "timeseries.csv"]
        assert sweep_dask._local.proc.pid != proc.pid
    finally:
        killer.cancel()
        sweep_dask._local.proc.stdin.close()  # it ends at the end of its input
        sweep_dask._local.proc.wait(timeout=30)
