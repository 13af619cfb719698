"""SIGINT and SIGTERM stop a run at the end of the current macro step, and SIGKILL loses at most
the last second: real `flapcosim run` processes, signalled while they step."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fmpy.util import read_csv

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "two_mass.toml"


def start(out: Path, *args, scenario=DEMO):
    return subprocess.Popen([sys.executable, "-m", "flapcosim", "run", str(scenario), "--out", str(out), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def data_rows(csv: Path) -> int:
    try:
        return max(0, len(csv.read_bytes().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def wait_for_rows(proc, csv: Path, n: int, timeout=120.0):
    end = time.monotonic() + timeout
    while data_rows(csv) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "the run wrote no rows"
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_at_a_macro_step_with_rows_and_run_json(tmp_path, oscillator, sig):
    out = tmp_path / "out"
    proc = start(out, "--stop-time", "10000", "--quiet")  # 1e7 steps: hours
    wait_for_rows(proc, out / "timeseries.csv", 3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    assert err.count("\n") == 1 and f"interrupted by {sig.name} at t=" in err, err
    assert "Fatal" not in err and "failed" not in err
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted" and meta["signal"] == sig.name
    ts = read_csv(out / "timeseries.csv")
    # the last row is at the macro step where it stopped, recorded even between output points
    assert ts["time"][-1] == meta["stopped_at"] == pytest.approx(meta["steps_done"] * 1e-3)
    assert meta["stopped_at"] > 0.02 and f"t={meta['stopped_at']:.9g} s" in err


def test_ctrl_c_during_the_ema_step_is_not_an_fmu_fault(tmp_path, project_fmu):
    """The EMA runs Python (and numba) inside the host: Ctrl-C must not raise inside its fmi2DoStep."""
    project_fmu("EMA")
    out = tmp_path / "out"
    proc = start(out, "--stop-time", "1000", "--quiet", scenario=ROOT / "scenarios" / "ema" / "ema_alone.toml")
    wait_for_rows(proc, out / "timeseries.csv", 20)  # stepping: nearly all the time is inside the EMA
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted by SIGINT" in err and "instance 'ema'" not in err
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"


def test_sigkill_loses_at_most_the_last_second(tmp_path, oscillator):
    out = tmp_path / "out"
    csv = out / "timeseries.csv"
    proc = start(out, "--stop-time", "10000", "--quiet", "--set", "experiment.output_interval=1e-3")
    wait_for_rows(proc, csv, 1)
    assert json.loads((out / "run.json").read_text())["status"] == "running"
    sizes, t_end = [], time.monotonic() + 4.0
    while time.monotonic() < t_end:
        sizes.append((time.monotonic(), csv.stat().st_size))
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    growth = [t for (t, s), (_, s0) in zip(sizes[1:], sizes) if s > s0]
    gaps = [b - a for a, b in zip([sizes[0][0]] + growth, growth + [sizes[-1][0]])]
    assert len(growth) >= 2 and max(gaps) < 1.6, gaps  # written about every second (shared machine: slack)
    ts = read_csv(csv)  # whole rows only: the file never ends in half a row
    assert len(ts) > 100 and ts["time"][-1] == pytest.approx((len(ts) - 1) * 1e-3)
    assert json.loads((out / "run.json").read_text())["status"] == "running"  # never half-written
