"""SIGINT / SIGTERM during a calibration: the evaluations finished are kept (exit 130 / 143), and
--resume continues without running any of them again."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from calib_helpers import FREE, calibration, flapcosim, measured


def rows(path):
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("how", ["SIGINT to the process group", "SIGINT to the calibration process",
                                 "SIGTERM to the calibration process"])
def test_signal_keeps_the_evaluations_and_resume_goes_on(tmp_path, how):
    measured(tmp_path)
    cal = calibration(tmp_path, FREE, budget=30)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "calibrate", str(cal), "--out", str(out),
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    while len(rows(out / "evaluations.csv")) < 3:  # the start and two of the global stage's batch
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    sig = signal.SIGINT if how.startswith("SIGINT") else signal.SIGTERM
    if how.endswith("group"):
        os.killpg(proc.pid, sig)  # Ctrl-C: every process of the group
    else:
        proc.send_signal(sig)  # a scheduler's SIGTERM, or a kill -INT, reaches this process only
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 128 + sig, err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"flapcosim: calibration interrupted by {sig.name}: ") and "--resume continues" in last
    assert "Traceback" not in err
    kept = rows(out / "evaluations.csv")
    assert 3 <= len(kept) < 30 and all(r["status"] == "ok" for r in kept)
    assert not (out / "calibration.json").exists()

    again = flapcosim("calibrate", cal, "--out", out, "--workers", "2", "--resume")
    assert again.returncode == 0, again.stderr
    after = rows(out / "evaluations.csv")
    assert after[:len(kept)] == kept and len(kept) < len(after) <= 30  # the search may end before its budget
    assert json.loads((out / "calibration.json").read_text())["evaluations"] == len(after)
    values = [(r["coupling.kc"], r["mass.k"]) for r in after]
    assert len(set(values)) == len(values)  # no evaluation twice
    assert f"({len(kept)} reused)" in again.stdout
    # the resumed search took the path of an uninterrupted one: the same evaluations, the same result
    whole = flapcosim("calibrate", cal, "--out", tmp_path / "whole", "--workers", "2", "--quiet")
    assert whole.returncode == 0, whole.stderr
    assert sorted(values) == sorted((r["coupling.kc"], r["mass.k"]) for r in rows(tmp_path / "whole" / "evaluations.csv"))
    assert (out / "calibrated.toml").read_text() == (tmp_path / "whole" / "calibrated.toml").read_text()
