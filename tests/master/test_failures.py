"""A simulation that fails keeps the results computed so far and says where and why."""

import json

import numpy as np
from fmpy.util import read_csv

from flapcosim.cli import main

SCENARIO = """
name = "failing"
[experiment]
stop = 1.0
step = 1e-3
output_interval = 1e-2
[fmus.mass]
fmu = "OscillatorMass"
[fmus.mass.parameters]
fail_at = {fail_at}
[fmus.coupling]
fmu = "OscillatorCoupling"
[[connections]]
from = "mass.x"
to = "coupling.x1"
[[connections]]
from = "coupling.force"
to = "mass.force"
"""


def test_fmu_raising_mid_run_exits_1_with_partial_results(tmp_path, capsys, oscillator):
    path = tmp_path / "f.toml"
    path.write_text(SCENARIO.format(fail_at=0.5))
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 1
    line = err.strip().splitlines()[-1]
    assert "instance 'mass'" in line and "fmi2DoStep returned Fatal" in line and "t=0.5" in line
    ts = read_csv(out / "timeseries.csv")
    assert ts["time"][-1] == np.float64(0.5)  # every row up to the failing step
    assert len(ts) == 51
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "failed" and meta["failed_at"] == 0.5 and "instance 'mass'" in meta["message"]
    assert meta["steps_done"] == 500


def test_non_finite_value_stops_the_run(tmp_path, capsys, oscillator):
    # a negative mass makes the ground spring push away: x grows without bound, then overflows
    path = tmp_path / "f.toml"
    path.write_text(SCENARIO.format(fail_at=-1.0).replace("fail_at = -1.0", "fail_at = -1.0\nm = -1e-12\nk = 1e6"))
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 1
    assert "is not finite at t=" in err
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "failed"
