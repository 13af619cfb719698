"""The step-control keys: bad values, capabilities, the min_step failure, landing points, statistics."""

import json
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

from flapcosim.cli import main
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load
from two_mass_helpers import TWO_MASS

DEMO = """
name = "adaptive"
[experiment]
stop = 0.5
step = 1e-3
algorithm = "jacobi"
extrapolation = 1
output_interval = 0.01
step_control = "adaptive"
""" + TWO_MASS


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BAD = [
    ('step_control = "adaptiv"', ["experiment.step_control", "'adaptiv'", "'adaptive'"]),
    ("step_control = 1", ["experiment.step_control", "expected \"fixed\" or \"adaptive\""]),
    ("tolerance = 0.0", ["experiment.tolerance", "expected a positive number"]),
    ("tolerance = 2.0", ["experiment.tolerance", "must be below 1"]),
    ('absolute_tolerance = "small"', ["experiment.absolute_tolerance", "expected a positive number"]),
    ("min_step = 2e-3", ["experiment.min_step", "larger than the initial step"]),
    ("max_step = 5e-4", ["experiment.max_step", "smaller than the initial step"]),
    ("min_step = -1e-6", ["experiment.min_step", "expected a positive number"]),
    ("iterations = 0", ["experiment.iterations", "whole number of passes >= 1"]),
    ("iterations = 2.5", ["experiment.iterations", "whole number of passes >= 1"]),
    ("iterations = true", ["experiment.iterations", "whole number of passes >= 1"]),
    ("coupling_tolerance = -1e-3", ["experiment.coupling_tolerance", "expected a positive number"]),
]


@pytest.mark.parametrize("line, fragments", BAD, ids=[b[0] for b in BAD])
def test_bad_step_control_values_exit_2_naming_the_key(tmp_path, capsys, oscillator, line, fragments):
    keep = "" if line.startswith("step_control") else 'step_control = "adaptive"\n'
    text = DEMO.replace('step_control = "adaptive"', keep + line)
    path = write(tmp_path, text)
    code, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet")
    assert code == 2, err
    assert str(path) in err.splitlines()[0]
    for frag in fragments:
        assert frag in err, (frag, err)
    assert not (tmp_path / "out").exists()


def test_set_takes_the_step_control_keys_and_check_reports_them(tmp_path, capsys, oscillator):
    path = write(tmp_path, DEMO.replace('step_control = "adaptive"\n', ""))
    code, err = run_cli(capsys, "run", path, "--out", tmp_path / "out", "--quiet",
                        "--set", 'experiment.step_control="adaptive"', "--set", "experiment.tolerance=1e-3")
    assert code == 0, err
    meta = json.loads((tmp_path / "out" / "run.json").read_text())
    assert meta["scenario"]["experiment"]["step_control"] == "adaptive"
    assert meta["scenario"]["experiment"]["tolerance"] == 1e-3
    code, err = run_cli(capsys, "check", path, "--set", "experiment.iterations=0")
    assert code == 2 and "experiment.iterations" in err


def _lag_scenario(fmu, extra):
    return f"""
[experiment]
stop = 0.1
step = 1e-3
{extra}
[fmus.lag]
fmu = "{fmu}"
[fmus.lag.parameters]
T = 0.2
[inputs."lag.u"]
signal = "constant"
value = 1.0
"""


def _without_variable_steps(lag_fmu, tmp_path):
    """The C lag with canHandleVariableCommunicationStepSize="false" in its model description."""
    out = tmp_path / "LagFixed.fmu"
    with zipfile.ZipFile(lag_fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'canHandleVariableCommunicationStepSize="true"',
                                    b'canHandleVariableCommunicationStepSize="false"')
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("verb", ["run", "check"])
def test_an_fmu_without_state_handling_is_refused_naming_instance_and_capability(tmp_path, capsys, lag_fmu, verb):
    # the C lag declares no canGetAndSetFMUstate
    for extra in ('step_control = "adaptive"', "iterations = 3"):
        path = write(tmp_path, _lag_scenario(lag_fmu, extra))
        code, err = run_cli(capsys, verb, path, *(["--out", tmp_path / "o", "--quiet"] if verb == "run" else []))
        assert code == 2, err
        assert "fmus.lag.fmu" in err and "instance 'lag' lacks canGetAndSetFMUstate" in err
        assert f"which experiment.{extra} needs" in err
        assert "Traceback" not in err
    # fixed and explicit needs neither
    code, err = run_cli(capsys, verb, write(tmp_path, _lag_scenario(lag_fmu, "")),
                        *(["--out", tmp_path / "o", "--quiet"] if verb == "run" else []))
    assert code == 0, err


def test_an_fmu_without_variable_steps_is_refused_in_adaptive_mode(tmp_path, capsys, lag_fmu):
    fixed = _without_variable_steps(lag_fmu, tmp_path)
    code, err = run_cli(capsys, "check", write(tmp_path, _lag_scenario(fixed, 'step_control = "adaptive"')))
    assert code == 2
    lines = err.strip().splitlines()
    assert any("instance 'lag' lacks canGetAndSetFMUstate" in ln for ln in lines)
    assert any("instance 'lag' lacks canHandleVariableCommunicationStepSize" in ln for ln in lines)


def test_min_step_with_the_error_too_large_exits_1_and_keeps_the_results(tmp_path, capsys, oscillator):
    text = DEMO.replace("step = 1e-3", "step = 4e-3\nmin_step = 4e-3\ntolerance = 3e-4").replace(
        "stop = 0.5", "stop = 2.0")
    out = tmp_path / "out"
    code, err = run_cli(capsys, "run", write(tmp_path, text), "--out", out, "--quiet")
    assert code == 1, err
    line = err.strip().splitlines()[-1]
    assert "step size control" in line and "with the minimum step 0.004 s" in line
    assert "worst interface variable 'coupling.v1' (from 'mass.v')" in line
    meta = json.loads((out / "run.json").read_text())
    t_fail = meta["failed_at"]
    assert meta["status"] == "failed" and f"t={t_fail:.9g} s" in line and t_fail > 0
    ts = read_csv(out / "timeseries.csv")
    assert ts["time"][-1] <= t_fail and len(ts) >= 2  # every output point before the failure
    st = meta["step_statistics"]
    assert st["accepted_steps"] == meta["steps_done"] > 0 and st["rejected_steps"] >= 1


def test_adaptive_steps_land_on_output_points_and_the_statistics_add_up(tmp_path, oscillator):
    r = run_scenario(load(write(tmp_path, DEMO)))
    assert r.ok, r.message
    # the fixed loop's integer counting: start + k * output_interval, exactly
    assert np.array_equal(r["time"], np.array([k * 0.01 for k in range(51)]))
    st = r.info["step_statistics"]
    assert st["accepted_steps"] == r.steps_done and st["iterations"] >= st["accepted_steps"] + st["rejected_steps"]
    assert st["smallest_step"] <= st["mean_step"] <= st["largest_step"] <= 0.01
    assert st["mean_step"] == pytest.approx(0.5 / st["accepted_steps"])
    assert st["largest_step"] > 1e-3  # it grew beyond the initial step


def test_without_output_interval_every_accepted_step_is_recorded(tmp_path, oscillator):
    r = run_scenario(load(write(tmp_path, DEMO.replace("output_interval = 0.01\n", ""))))
    assert r.ok, r.message
    t = r["time"]
    assert len(t) == r.steps_done + 1 and t[-1] == 0.5
    h = np.diff(t)
    assert h.min() < h.max() / 2  # the steps really vary
    assert r.info["scenario"]["experiment"]["output_interval"] is None


def test_fixed_runs_report_their_statistics_too(tmp_path, oscillator):
    r = run_scenario(load(write(tmp_path, DEMO.replace('step_control = "adaptive"\n', ""))))
    st = r.info["step_statistics"]
    assert st["accepted_steps"] == 500 and st["rejected_steps"] == 0 and st["mean_step"] == 1e-3
    assert "step_control" not in r.info["scenario"]["experiment"]  # default scenarios resolve as before
