"""`flapcosim report paper` stopped by SIGTERM keeps the finished cases; --resume runs the rest."""

import json
import signal
import subprocess
import sys
import time


def _status(run_json):
    try:
        return json.loads(run_json.read_text())["status"]
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def test_sigterm_keeps_finished_cases_and_resume_runs_the_rest(tmp_path, project_fmu):
    project_fmu("EMA"), project_fmu("Linkage")
    out = tmp_path / "report"
    args = [sys.executable, "-m", "flapcosim", "report", "paper", "--cases", "s54_ideal_drive_ideal,s54_ema_ideal",
            "--stop-time", "1.0", "--workers", "1", "--no-figures", "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first, second = out / "runs" / "s54_ideal_drive_ideal" / "run.json", out / "runs" / "s54_ema_ideal" / "run.json"
    deadline = time.monotonic() + 240
    while not (_status(first) == "ok" and _status(second) == "running"):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == (f"flapcosim: report interrupted by SIGTERM: 1 of 2 cases finished "
                                            f"(kept in {out / 'runs'}; --resume continues)")
    assert _status(second) == "interrupted"
    kept = first.stat().st_mtime_ns

    again = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"1 cases already done in {out / 'runs'}" in again.stderr
    assert first.stat().st_mtime_ns == kept and _status(second) == "ok"
    assert "report in" in again.stdout
