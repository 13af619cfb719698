"""`flapcosim sweep` on local worker processes: summary, point files, failures, resume, plots."""

import json

import numpy as np
import pytest
from fmpy.util import read_csv

from sweep_helpers import SCENARIOS, demo_sweep, flapcosim, read_summary

GRID = """
mode = "grid"
[sweep.parameters]
"coupling.kc" = [10.0, 40.0]
"mass.x0" = [0.5, 1.0]
"""


@pytest.fixture(scope="module")
def grid_run(tmp_path_factory, demo_fmus):
    tmp = tmp_path_factory.mktemp("grid")
    path = demo_sweep(tmp / "grid.toml", GRID)
    proc = flapcosim("sweep", path, "--out", tmp / "out", "--workers", 2, "--plot")
    return path, tmp / "out", proc


def test_grid_sweep_writes_a_row_and_the_files_of_every_point(grid_run):
    _, out, proc = grid_run
    assert proc.returncode == 0, proc.stderr
    rows = read_summary(out / "summary.csv")
    assert list(rows[0]) == ["id", "coupling.kc", "mass.x0", "x1_amplitude", "x2_amplitude", "force_peak",
                             "status", "message", "wall_time_s"]
    assert [r["id"] for r in rows] == ["p000", "p001", "p002", "p003"]
    assert all(r["status"] == "ok" and r["message"] == "" and float(r["wall_time_s"]) > 0 for r in rows)
    for r in rows:
        meta = json.loads((out / "points" / r["id"] / "run.json").read_text())
        assert meta["status"] == "ok"
        assert meta["sweep_point"]["parameters"] == {"coupling.kc": float(r["coupling.kc"]), "mass.x0": float(r["mass.x0"])}
        assert meta["scenario"]["fmus"]["coupling"]["parameters"]["kc"] == float(r["coupling.kc"])
        # the metric in the summary is the reduction of the point's own time series
        ts = read_csv(out / "points" / r["id"] / "timeseries.csv")
        assert float(r["x1_amplitude"]) == 0.5 * (ts["mass.x"].max() - ts["mass.x"].min())
        assert float(r["force_peak"]) == np.abs(ts["coupling.force"]).max()


def test_the_system_is_linear_so_every_metric_scales_with_x0(grid_run):
    # the oscillator is linear and starts from x = x0, v = 0: doubling x0 doubles every response
    rows = {(float(r["coupling.kc"]), float(r["mass.x0"])): r for r in read_summary(grid_run[1] / "summary.csv")}
    for kc in (10.0, 40.0):
        for m in ("x1_amplitude", "x2_amplitude", "force_peak"):
            assert float(rows[kc, 1.0][m]) == pytest.approx(2 * float(rows[kc, 0.5][m]), rel=1e-12)
    # a stiffer coupling gives a different response (the parameter reached the FMU)
    assert float(rows[40.0, 1.0]["x1_amplitude"]) != float(rows[10.0, 1.0]["x1_amplitude"])


def test_a_sweep_point_is_the_run_of_its_scenario(grid_run, tmp_path):
    path, out, _ = grid_run
    proc = flapcosim("run", path, "--out", tmp_path / "run", "--quiet", "--set", "coupling.kc=40.0", "--set", "mass.x0=0.5")
    assert proc.returncode == 0, proc.stderr
    single = np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)
    point = np.loadtxt(out / "points" / "p002" / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.array_equal(single, point)


def test_plot_draws_a_heat_map_per_metric_for_a_two_parameter_grid(grid_run):
    import matplotlib.image

    out = grid_run[1]
    names = sorted(p.name for p in (out / "plots").iterdir())
    assert names == ["force_peak.png", "x1_amplitude.png", "x2_amplitude.png"]
    img = matplotlib.image.imread(out / "plots" / "x1_amplitude.png")
    assert img.shape[0] > 100 and img.shape[1] > 100 and img.std() > 0.05  # drawn, not blank


FAILING = """
mode = "zip"
[sweep.parameters]
"mass.fail_at" = [-1.0, 0.5, -1.0]
"mass.x0" = [0.5, 1.0, 2.0]
"""


def test_a_failing_point_is_recorded_and_the_others_go_on(tmp_path, demo_fmus):
    path = demo_sweep(tmp_path / "f.toml", FAILING)
    proc = flapcosim("sweep", path, "--out", tmp_path / "out", "--workers", 2)
    assert proc.returncode == 1
    rows = read_summary(tmp_path / "out" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "instance 'mass'" in rows[1]["message"] and "t=0.5" in rows[1]["message"]
    assert rows[1]["x1_amplitude"] == ""
    assert "sweep point p001 failed: instance 'mass'" in proc.stderr
    # the failed point keeps its rows up to the failure
    meta = json.loads((tmp_path / "out" / "points" / "p001" / "run.json").read_text())
    assert meta["status"] == "failed" and meta["failed_at"] == 0.5
    assert read_csv(tmp_path / "out" / "points" / "p001" / "timeseries.csv")["time"][-1] == 0.5


def test_a_value_the_fmu_rejects_fails_only_its_point(tmp_path, demo_fmus):
    # the type is right (Real), so the file checks pass; a NaN stiffness makes the run non-finite
    path = demo_sweep(tmp_path / "f.toml", '[sweep.parameters]\n"mass.k" = [39.0, nan]\n')
    proc = flapcosim("sweep", path, "--out", tmp_path / "out", "--workers", 1)
    assert proc.returncode == 1, proc.stderr
    rows = read_summary(tmp_path / "out" / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert rows[1]["message"]


def _mtimes(out):
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "points").glob("*/run.json")}


def test_resume_skips_the_points_done_with_the_same_scenario(tmp_path, demo_fmus):
    path = demo_sweep(tmp_path / "r.toml", FAILING)
    out = tmp_path / "out"
    assert flapcosim("sweep", path, "--out", out).returncode == 1
    first, before = read_summary(out / "summary.csv"), _mtimes(out)

    again = flapcosim("sweep", path, "--out", out, "--resume")
    assert again.returncode == 1
    assert "(2 already done)" in again.stdout
    after = _mtimes(out)
    assert after["p000"] == before["p000"] and after["p002"] == before["p002"]  # reused
    assert after["p001"] != before["p001"]  # the failed point ran again
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]  # noqa: E731
    assert strip(read_summary(out / "summary.csv")) == strip(first)

    # a changed value makes its point new; a changed metric is recomputed from the stored time series
    path.write_text(path.read_text().replace("[-1.0, 0.5, -1.0]", "[-1.0, -1.0, -1.0]")
                    .replace('"amplitude(coupling.x, last=0.5)"', '"amplitude(coupling.x, last=0.25)"'))
    third = flapcosim("sweep", path, "--out", out, "--resume")
    assert third.returncode == 0, third.stderr
    assert "(2 already done)" in third.stdout
    rows = read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    ts = read_csv(out / "points" / "p002" / "timeseries.csv")
    tail = ts["coupling.x"][ts["time"] >= 1.0 - 0.25 - 1e-12]
    assert float(rows[2]["x2_amplitude"]) == 0.5 * (tail.max() - tail.min())
    assert _mtimes(out)["p002"] == before["p002"]

    # without --resume every point runs again
    flapcosim("sweep", path, "--out", out)
    assert all(_mtimes(out)[k] != before[k] for k in ("p000", "p002"))


def test_ema_sweep_over_stiffness_and_command_frequency(tmp_path, project_fmu):
    """The project's EMA FMU in a 2-point zip sweep: the servo follows a 2 Hz command more closely than 4 Hz."""
    project_fmu("EMA")
    path = tmp_path / "ema.toml"
    path.write_text(f'''
extends = "{(SCENARIOS / "ema" / "sine_2hz.toml").as_posix()}"
name = "ema_small"
[experiment]
stop = 1.0
output_interval = 1e-3
[sweep]
mode = "zip"
[sweep.parameters]
"ema.prsm.contact_stiffness" = [1e8, 5e7]
'inputs."ema.position_command".frequency' = [2.0, 4.0]
[sweep.metrics]
nut_amplitude = "amplitude(ema.nut_position, last=0.5)"
''')
    proc = flapcosim("sweep", path, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    rows = read_summary(tmp_path / "out" / "summary.csv")
    a2, a4 = (float(r["nut_amplitude"]) for r in rows)
    assert 0.009 < a2 < 0.0105 and 0.006 < a4 < a2  # 10 mm command; the 4 Hz response is attenuated
    meta = json.loads((tmp_path / "out" / "points" / "p001" / "run.json").read_text())
    assert meta["scenario"]["fmus"]["ema"]["parameters"]["prsm.contact_stiffness"] == 5e7
    assert meta["scenario"]["inputs"]["ema.position_command"]["frequency"] == 4.0
