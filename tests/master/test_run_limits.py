"""Sizes before a run, a results folder that cannot be written, progress without a terminal."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flapcosim.cosim import budget
from flapcosim.cli import main
from flapcosim.cosim.progress import Progress

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "two_mass.toml"
HUGE = ["--set", "experiment.stop=1e12", "--set", "experiment.step=1e-9"]


def test_check_prints_steps_rows_and_csv_size(capsys, oscillator):
    assert main(["check", str(DEMO)]) == 0
    out = capsys.readouterr().out
    assert "5,000 macro steps, 501 output rows of 4 columns, timeseries.csv about" in out
    assert "refuses" not in out
    assert main(["check", str(DEMO), *HUGE]) == 0
    out = capsys.readouterr().out
    assert "1,000,000,000,000,000,000,000 macro steps" in out
    assert "run refuses it without --force: 1e+21 macro steps" in out


def test_csv_estimate_is_close_to_the_real_file(tmp_path, capsys, oscillator):
    assert main(["run", str(DEMO), "--out", str(tmp_path), "--quiet"]) == 0
    size = (tmp_path / "timeseries.csv").stat().st_size
    from flapcosim.cosim.scenario_files import load
    from flapcosim.cosim.system import describe

    e = budget.estimate(describe(load(DEMO)))
    assert e.rows == 501 and 0.7 * size < e.csv_bytes < 1.3 * size


def test_run_refuses_too_many_steps_unless_forced(tmp_path, capsys, oscillator):
    out = tmp_path / "out"
    assert main(["run", str(DEMO), "--out", str(out), *HUGE]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run refused: 1e+21 macro steps" in err and "--force" in err
    assert not (out / "run.json").exists()
    # with --force it runs: stopped here by SIGTERM once it steps
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "run", str(DEMO), "--out", str(out), *HUGE,
                             "--force", "--quiet"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "run.json").exists() or json.loads((out / "run.json").read_text())["steps_total"] < 1e21:
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143, proc.stderr.read()


def test_run_refuses_a_csv_larger_than_the_free_disk(tmp_path, capsys, oscillator, monkeypatch):
    # the disk is the environment here: 500 B free stands in for a full one
    monkeypatch.setattr(budget, "free_bytes", lambda folder: 500)
    assert main(["run", str(DEMO), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "run refused: timeseries.csv would take about 40.1 kB, more than the 500 B free for" in err
    assert main(["run", str(DEMO), "--out", str(tmp_path / "o"), "--force", "--quiet"]) == 0


@pytest.mark.parametrize("folder", ["/proc/nope", "{tmp}/file/sub", "{tmp}/readonly/sub"])
def test_unwritable_results_folder_is_exit_2_naming_it(tmp_path, capsys, oscillator, folder):
    (tmp_path / "file").write_text("a file, not a folder")
    (tmp_path / "readonly").mkdir(mode=0o500)
    folder = folder.format(tmp=tmp_path)
    p = subprocess.run([sys.executable, "-m", "flapcosim", "run", str(DEMO), "--out", folder],
                       capture_output=True, text=True, timeout=120)
    if folder.endswith("readonly/sub") and p.returncode == 0:
        pytest.skip("running as root: a read-only folder is writable")
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and f"flapcosim: error: {folder}: cannot write the results folder" in p.stderr


def test_progress_line_every_10_s_without_a_terminal(capsys):
    p = Progress(1000, "demo", span=(0.0, 2.0))
    assert not p.tty  # pytest captures stderr
    p.update(100, now=p.start + 5.0)
    assert capsys.readouterr().err == ""
    p.update(250, now=p.start + 10.0)
    p.update(260, now=p.start + 12.0)
    assert capsys.readouterr().err == "demo: t=0.5 s of 2 s (25.0 %), real-time factor 0.05, eta 30 s\n"
    p.update(500, now=p.start + 20.5)
    assert "t=1 s of 2 s (50.0 %)" in capsys.readouterr().err
    quiet = Progress(1000, "demo", enabled=False, span=(0.0, 2.0))
    quiet.update(500, now=quiet.start + 100)
    assert capsys.readouterr().err == ""


def test_cli_run_prints_progress_lines_to_a_pipe(tmp_path, oscillator):
    proc = subprocess.Popen([sys.executable, "-m", "flapcosim", "run", str(DEMO), "--out", str(tmp_path),
                             "--stop-time", "10000"], stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    line = proc.stderr.readline()
    elapsed = time.monotonic() - t0
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    assert proc.wait(timeout=60) == 130
    assert line.startswith("two_mass: t=") and "of 10000 s" in line and "real-time factor" in line and "eta" in line
    assert 9.0 < elapsed < 30.0, elapsed
    assert "interrupted by SIGINT" in rest
