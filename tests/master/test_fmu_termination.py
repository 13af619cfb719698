"""An FMU that ends the simulation itself (FMI 2.0 section 4.2.3): Discard + fmi2Terminated."""

import json

import numpy as np
from fmpy.util import read_csv

from flapcosim.cli import main

SCENARIO = """
name = "ending"
[experiment]
stop = 1.0
step = 1e-3
output_interval = {interval}
algorithm = "{algorithm}"
[fmus.mass]
fmu = "{mass}"
[fmus.lag]
fmu = "{lag}"
[fmus.lag.parameters]
T = 0.1
{param} = 0.4
[[connections]]
from = "mass.x"
to = "lag.u"
[[connections]]
from = "lag.y"
to = "mass.force"
"""


def _run(tmp_path, capsys, oscillator, lag_fmu, param, algorithm="jacobi", interval=1e-3):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(mass=oscillator["mass"], lag=lag_fmu, param=param, algorithm=algorithm,
                                    interval=interval))
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out)])
    cap = capsys.readouterr()
    return code, cap, read_csv(out / "timeseries.csv"), json.loads((out / "run.json").read_text())


def test_fmu_ending_the_run_is_a_normal_end_at_its_last_successful_time(tmp_path, capsys, oscillator, lag_fmu):
    code, cap, ts, meta = _run(tmp_path, capsys, oscillator, lag_fmu, "end_at")
    assert code == 0, cap.err
    assert meta["status"] == "terminated" and meta["terminated_by"] == "lag"
    assert meta["stopped_at"] == 0.4 and meta["steps_done"] == 400
    assert "instance 'lag' ended the simulation" in meta["message"] and "0.4" in meta["message"]
    assert ts["time"][-1] == 0.4 and len(ts) == 401  # the row at the last successful time is kept
    assert "ended the simulation" in cap.out and "failed" not in cap.err


def test_row_at_the_end_is_recorded_between_output_points_with_the_values_of_that_instant(
        tmp_path, capsys, oscillator, lag_fmu):
    # Gauss-Seidel: the mass has stepped to 0.401 when the lag ends it; the last row is that of t = 0.4
    (tmp_path / "every").mkdir()
    full_code, _, full, _ = _run(tmp_path / "every", capsys, oscillator, lag_fmu, "discard_at",
                                 algorithm="gauss-seidel")
    assert full_code == 1 and full["time"][-1] == 0.4  # a Discard without termination fails at the same step
    code, _, ts, meta = _run(tmp_path, capsys, oscillator, lag_fmu, "end_at", algorithm="gauss-seidel",
                             interval=0.03)
    assert code == 0 and meta["status"] == "terminated"
    assert list(ts["time"][-2:]) == [0.39, 0.4]
    assert ts["mass.x"][-1] == full["mass.x"][-1] and ts["lag.y"][-1] == full["lag.y"][-1]


def test_discard_without_termination_stays_a_failure(tmp_path, capsys, oscillator, lag_fmu):
    code, cap, ts, meta = _run(tmp_path, capsys, oscillator, lag_fmu, "discard_at")
    assert code == 1
    line = cap.err.strip().splitlines()[-1]
    assert "instance 'lag'" in line and "fmi2DoStep returned Discard" in line and "t=0.4" in line
    assert meta["status"] == "failed" and meta["failed_at"] == 0.4
    assert np.isclose(ts["time"][-1], 0.4)
