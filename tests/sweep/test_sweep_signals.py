"""SIGINT / SIGTERM during a local sweep: the points in flight stop at their macro step, the
finished ones are kept, and --resume runs the rest."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from sweep_helpers import demo_sweep, flapcosim, read_summary

# two short points, then two that would take minutes: signalled while those run
POINTS = """
mode = "zip"
[sweep.parameters]
"experiment.stop" = [0.5, 0.5, {long}, {long}]
"""


@pytest.mark.parametrize("how", ["SIGTERM to the sweep process", "SIGINT to the process group"])
def test_signal_stops_points_in_flight_and_resume_runs_the_rest(tmp_path, demo_fmus, how):
    path = demo_sweep(tmp_path / "s.toml", POINTS.format(long=2000.0))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "sweep", str(path), "--out", str(out),
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while not all((out / "points" / p / "run.json").is_file() for p in ("p000", "p001")):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    time.sleep(1.0)  # the long points are stepping now
    sig = signal.SIGTERM if how.startswith("SIGTERM") else signal.SIGINT
    if how.startswith("SIGTERM"):
        proc.send_signal(sig)  # a scheduler's SIGTERM reaches this process only: it forwards it
    else:
        os.killpg(proc.pid, sig)  # Ctrl-C: every process of the group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert err.strip().splitlines()[-1] == (
        f"flapcosim: sweep interrupted by {sig.name}: 2 of 4 points finished (summary in {out / 'summary.csv'});"
        " --resume runs the rest")
    assert "Fatal" not in err and "died" not in err
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "interrupted", "interrupted"]
    for p in ("p002", "p003"):
        meta = json.loads((out / "points" / p / "run.json").read_text())
        assert meta["status"] == "interrupted" and 0 < meta["stopped_at"] < 2000.0
    done = {p: (out / "points" / p / "run.json").stat().st_mtime_ns for p in ("p000", "p001")}

    path.write_text(path.read_text().replace("2000.0", "0.25"))  # the rest, made short
    again = flapcosim("sweep", path, "--out", out, "--resume", "--workers", "2")
    assert again.returncode == 0, again.stderr
    assert "(2 already done)" in again.stdout
    assert [r["status"] for r in read_summary(out / "summary.csv")] == ["ok"] * 4
    assert {p: (out / "points" / p / "run.json").stat().st_mtime_ns for p in done} == done  # none ran twice
