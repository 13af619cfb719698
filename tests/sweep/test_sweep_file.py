"""Sweep files: grid and zip expansion, point hashes, and bad input rejected before anything runs."""

import pytest

from flapcosim.cli import main
from flapcosim.sweeps.file import load_sweep

from sweep_helpers import SCENARIOS, demo_sweep

ROOT_DEMO = SCENARIOS / "demo" / "two_mass.toml"
SCENARIOS_EMA = SCENARIOS / "sweeps" / "ema_stiffness_frequency.toml"


def test_grid_is_the_cartesian_product_in_file_order(tmp_path, demo_fmus):
    sw = load_sweep(demo_sweep(tmp_path / "s.toml", """
mode = "grid"
[sweep.parameters]
"coupling.kc" = [10.0, 20.0]
"mass.x0" = [0.5, 1.0, 2.0]
"""))
    assert [p.id for p in sw.points] == ["p000", "p001", "p002", "p003", "p004", "p005"]
    assert [(p.params["coupling.kc"], p.params["mass.x0"]) for p in sw.points] == [
        (10.0, 0.5), (10.0, 1.0), (10.0, 2.0), (20.0, 0.5), (20.0, 1.0), (20.0, 2.0)]
    p = sw.points[4]
    assert p.data["fmus"]["coupling"]["parameters"]["kc"] == 20.0
    assert p.data["fmus"]["mass"]["parameters"]["x0"] == 1.0
    assert "sweep" not in p.data
    assert len({q.hash for q in sw.points}) == 6


def test_zip_pairs_values_and_takes_every_kind_of_key(tmp_path, demo_fmus):
    # unquoted dotted keys (mass.x0) arrive as nested TOML tables and are joined back
    sw = load_sweep(demo_sweep(tmp_path / "s.toml", """
mode = "zip"
[sweep.parameters]
mass.x0 = [0.5, 1.0, 2.0]
"experiment.step" = [1e-3, 5e-4, 2.5e-4]
"""))
    assert [p.params for p in sw.points] == [
        {"mass.x0": 0.5, "experiment.step": 1e-3}, {"mass.x0": 1.0, "experiment.step": 5e-4},
        {"mass.x0": 2.0, "experiment.step": 2.5e-4}]
    assert [p.data["experiment"]["step"] for p in sw.points] == [1e-3, 5e-4, 2.5e-4]
    assert sw.keys == ["mass.x0", "experiment.step"]


def test_master_input_fields_can_be_swept(demo_fmus, project_fmu):
    project_fmu("EMA")
    sw = load_sweep(SCENARIOS_EMA)
    freqs = {p.params['inputs."ema.position_command".frequency'] for p in sw.points}
    assert freqs == {1.0, 2.0, 4.0} and len(sw.points) == 9
    assert sw.points[1].data["inputs"]["ema.position_command"]["frequency"] == 2.0


def test_point_hash_follows_the_resolved_scenario(tmp_path, demo_fmus):
    body = """
[sweep.parameters]
"mass.x0" = [0.5, 1.0]
"""
    a = load_sweep(demo_sweep(tmp_path / "a.toml", body))
    b = load_sweep(demo_sweep(tmp_path / "b.toml", body))
    assert [p.hash for p in a.points] == [p.hash for p in b.points]
    c = load_sweep(demo_sweep(tmp_path / "c.toml", body.replace("[sweep.parameters]", "[sweep.parameters]\n\"mass.k\" = [40.0]")))
    assert not {p.hash for p in a.points} & {p.hash for p in c.points}


BAD = [
    ('mode = "grd"\n[sweep.parameters]\n"mass.k" = [1.0]', "sweep.mode: unknown mode 'grd'"),
    ('mod = "grid"\n[sweep.parameters]\n"mass.k" = [1.0]', "sweep.mod: unknown key (did you mean 'mode'?)"),
    ('[sweep.parameters]\n"mass.kk" = [1.0]', "sweep.parameters.\"mass.kk\": instance 'mass' has no variable 'kk'"),
    ('[sweep.parameters]\n"mas.k" = [1.0]', "sweep.parameters.\"mas.k\": override 'mas.k': no instance 'mas'"),
    ('[sweep.parameters]\n"experiment.stopp" = [1.0]', "sweep.parameters.\"experiment.stopp\": unknown experiment key"),
    ('[sweep.parameters]\n"mass.k" = [1.0, "x"]', "sweep.parameters.\"mass.k\"[1]: wrong type: Real variable, got str"),
    ('[sweep.parameters]\n"mass.x" = [1.0]', "sweep.parameters.\"mass.x\": cannot be set (causality output"),
    ('[sweep.parameters]\n"mass.k" = []', "sweep.parameters.\"mass.k\": expected a non-empty array"),
    ('[sweep.parameters]\n\'inputs."mass.force".value\' = [1.0]',
     "sweep.parameters.'inputs.\"mass.force\".value': override 'inputs.\"mass.force\".value': no master input"),
    ('[sweep.parameters]\n"experiment.stop" = [1.0, 1.00005]', "experiment.stop: stop - start = 1.00005 is not a whole "
     "number of steps of 0.001 (sweep point p001: experiment.stop = 1.00005)"),
    ('mode = "zip"\n[sweep.parameters]\n"mass.k" = [1.0, 2.0]\n"mass.m" = [1.0]',
     "sweep.parameters: mode \"zip\" needs arrays of equal length"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nbad = "amplitud(mass.x)"',
     "sweep.metrics.bad: unknown reduction 'amplitud' (did you mean 'amplitude'?)"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nbad = "amplitude(mass.xx)"',
     "sweep.metrics.bad: 'mass.xx' is not recorded (did you mean 'mass.x'?)"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nbad = "amplitude(mass.v)"',
     "sweep.metrics.bad: 'mass.v' is not recorded"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nbad = "amplitude(mass.x, lst=1)"',
     "sweep.metrics.bad: unknown argument 'lst'"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nbad = "amplitude mass.x"', "sweep.metrics.bad: cannot parse"),
    ('[sweep.parameters]\n"mass.k" = [1.0]\n[sweep.metrics]\nstatus = "peak(mass.x)"',
     "sweep.metrics.status: the name of a summary column already"),
]


@pytest.mark.parametrize("body, message", BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_bad_sweep_files_exit_2_naming_the_file_and_key(tmp_path, capsys, demo_fmus, body, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'extends = "{ROOT_DEMO.as_posix()}"\n[sweep]\n{body}\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {message}" in err, err
    assert not out.exists()  # nothing ran


def test_a_file_without_a_sweep_table_exits_2(tmp_path, capsys, demo_fmus):
    assert main(["sweep", str(ROOT_DEMO)]) == 2
    assert "sweep: missing" in capsys.readouterr().err
