"""The `flapcosim` command as a user runs it: a real process, its files and exit codes."""

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "two_mass.toml"


def flapcosim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_run_writes_timeseries_and_run_json(tmp_path, oscillator):
    out = tmp_path / "out"
    p = flapcosim("run", DEMO, "--out", out, "--set", "mass.x0=0.5", "--stop-time", "0.5", "--step", "5e-4")
    assert p.returncode == 0, p.stderr
    assert "two_mass: 1000 steps of 0.0005 s" in p.stdout
    ts = read_csv(out / "timeseries.csv")
    assert ts.dtype.names == ("time", "mass.x", "coupling.x", "coupling.force")
    assert ts["time"][0] == 0.0 and ts["time"][-1] == pytest.approx(0.5)
    assert len(ts) == 51  # output_interval 0.01 s
    assert ts["mass.x"][0] == 0.5  # the --set value reached the FMU before initialisation
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "ok" and meta["steps_done"] == meta["steps_total"] == 1000
    assert meta["scenario"]["fmus"]["mass"]["parameters"]["x0"] == 0.5
    assert meta["scenario"]["experiment"]["step"] == 5e-4 and meta["algorithm"] == "jacobi"
    fmu = Path(meta["fmus"]["mass"]["file"])
    assert meta["fmus"]["mass"]["sha256"] == hashlib.sha256(fmu.read_bytes()).hexdigest()
    assert meta["wall_time_s"] > 0 and meta["real_time_factor"] > 0
    assert meta["versions"]["fmpy"] and meta["versions"]["pythonfmu"]


def test_results_default_to_results_name(tmp_path, oscillator):
    p = flapcosim("run", DEMO, "--stop-time", "0.05", "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout == ""  # --quiet
    assert (tmp_path / "results" / "two_mass" / "timeseries.csv").is_file()


def test_fmu_log_messages_are_forwarded_and_failure_exits_1(tmp_path, oscillator):
    p = flapcosim("run", DEMO, "--out", tmp_path / "o", "--set", "mass.fail_at=0.1")
    assert p.returncode == 1
    assert "[mass] Error logStatusError: failing on purpose at t=0.1" in p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("flapcosim: simulation failed: instance 'mass'")


def test_bad_input_through_the_console_exits_2(tmp_path):
    p = flapcosim("run", DEMO, "--set", "mass.nope=1")
    assert p.returncode == 2
    assert "fmus.mass.parameters.nope" in p.stderr and "Traceback" not in p.stderr
    p = flapcosim("run", DEMO, "--set", "mass.nope=1", "--debug")
    assert p.returncode != 0 and "Traceback" in p.stderr


def test_info_lists_variables_with_units(oscillator):
    p = flapcosim("info", oscillator["coupling"])
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert any(line.split()[:5] == ["force", "output", "continuous", "Real", "N"] for line in lines)
    assert any(line.split()[:6] == ["kc", "parameter", "fixed", "Real", "N/m", "10"] for line in lines)


def test_build_writes_a_valid_fmu(tmp_path):
    p = flapcosim("build", "oscillator-mass", "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    fmu = tmp_path / "OscillatorMass.fmu"
    assert fmu.is_file() and validate_fmu(str(fmu)) == []
