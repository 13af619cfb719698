"""Bad input: exit code 2 and one line naming the file, key path, instance and variable.

Every case is rejected before any FMU steps.
"""

import pytest

from flapcosim.cli import main

GOOD = """
name = "case"
[experiment]
stop = 0.1
step = 1e-3
[fmus.mass]
fmu = "OscillatorMass"
[fmus.coupling]
fmu = "OscillatorCoupling"
[[connections]]
from = "mass.x"
to = "coupling.x1"
[[connections]]
from = "coupling.force"
to = "mass.force"
"""


def run_cli(capsys, *args):
    code = main(list(args))
    return code, capsys.readouterr().err


def scenario(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_good_scenario_runs(tmp_path, capsys, oscillator):
    code, err = run_cli(capsys, "run", str(scenario(tmp_path, GOOD)), "--out", str(tmp_path / "out"), "--quiet")
    assert code == 0, err


CASES = [
    # (description, edit of GOOD, expected fragments of the message)
    ("malformed TOML", lambda s: s + "\n[experiment\n", ["malformed TOML"]),
    ("unknown top-level key", lambda s: 'experimnt = 1\n' + s, ["experimnt: unknown key", "'experiment'"]),
    ("unknown experiment key", lambda s: s.replace("step = 1e-3", "step = 1e-3\nstpo = 2"),
     ["experiment.stpo: unknown key", "'stop'"]),
    ("unknown instance", lambda s: s.replace('from = "mass.x"', 'from = "mas.x"'),
     ["connections[0].from", "unknown instance 'mas'", "'mass'"]),
    ("unknown variable", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.xl"'),
     ["connections[0].to", "instance 'coupling' has no variable 'xl'", "'x1'"]),
    ("unknown parameter", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nparameters = {mas = 2.0}'),
     ["fmus.mass.parameters.mas", "no variable 'mas'", "'m'"]),
    ("parameter of the wrong type", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nparameters = {m = "heavy"}'),
     ["fmus.mass.parameters.m", "wrong type", "Real"]),
    ("sampled input that is not an input", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nsampled_inputs = ["x"]'),
     ["fmus.mass.sampled_inputs", "'mass.x' is not a Real input"]),
    ("sampled input that does not exist", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nsampled_inputs = ["forse"]'),
     ["fmus.mass.sampled_inputs", "no variable 'forse'", "'force'"]),
    ("sampled inputs not an array", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nsampled_inputs = "force"'),
     ["fmus.mass.sampled_inputs", "expected an array"]),
    ("an output cannot be set", lambda s: s.replace('fmu = "OscillatorMass"', 'fmu = "OscillatorMass"\nparameters = {x = 1.0}'),
     ["fmus.mass.parameters.x", "cannot be set"]),
    ("output connected to an output", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.x"'),
     ["connections[0].to", "'coupling.x' is an output, not an input"]),
    ("input with two sources", lambda s: s + '[[connections]]\nfrom = "mass.v"\nto = "coupling.x1"\n',
     ["connections[2].to", "input 'coupling.x1' already has a source"]),
    ("incompatible units", lambda s: s.replace('from = "mass.x"', 'from = "mass.v"'),
     ["connections[0]", "incompatible units", "[m/s]", "[m]"]),
    ("factor that is not a number", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.x1"\nfactor = "2"'),
     ["connections[0].factor", "expected a number", "string '2'"]),
    ("map on a Real connection", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.x1"\nmap = [[0, 1]]'),
     ["connections[0].map", "a Real connection takes factor and offset, not map"]),
    ("map together with factor", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.x1"\nfactor = 2.0\nmap = [[0, 1]]'),
     ["connections[0].map", "either map", "or factor/offset"]),
    ("map that is not pairs", lambda s: s.replace('to = "coupling.x1"', 'to = "coupling.x1"\nmap = [0, 1]'),
     ["connections[0].map", "expected an array of [output value, input value] pairs"]),
    ("units of another dimension, with a factor", lambda s: s.replace('from = "mass.x"', 'from = "mass.v"').replace(
        'to = "coupling.x1"', 'to = "coupling.x1"\nfactor = 2.0'), ["connections[0]", "incompatible units", "[m/s]"]),
    ("non-positive step", lambda s: s.replace("step = 1e-3", "step = 0.0"), ["experiment.step: must be positive"]),
    ("stop before start", lambda s: s.replace("stop = 0.1", "stop = -1.0"), ["experiment.stop: must be greater than start"]),
    ("output interval not a multiple", lambda s: s.replace("step = 1e-3", "step = 1e-3\noutput_interval = 2.5e-3"),
     ["experiment.output_interval", "not a whole multiple"]),
    ("unknown algorithm", lambda s: s.replace("step = 1e-3", 'step = 1e-3\nalgorithm = "gauss-siedel"'),
     ["experiment.algorithm: unknown algorithm 'gauss-siedel'", "'gauss-seidel'"]),
    ("unknown project FMU", lambda s: s.replace('"OscillatorMass"', '"OscilatorMass"'),
     ["fmus.mass.fmu", "'OscilatorMass' is neither a project FMU", "'OscillatorMass'"]),
    ("a signal with an unknown field", lambda s: s + '[inputs."coupling.v1"]\nsignal = "sine"\namplitude = 1.0\nfreq = 2.0\n',
     ['inputs."coupling.v1".freq', "not a field of a sine signal", "'frequency'"]),
    ("a signal into a connected input", lambda s: s + '[inputs."coupling.x1"]\nsignal = "constant"\nvalue = 1.0\n',
     ['inputs."coupling.x1"', "already has a source"]),
    ("unknown recorded variable", lambda s: s + '[outputs]\nvariables = ["mass.q"]\n',
     ["outputs.variables[0]", "no variable 'q'"]),
    ("an order that misses an instance", lambda s: s.replace("step = 1e-3", 'step = 1e-3\norder = ["mass"]'),
     ["experiment.order", "missing: coupling"]),
]


@pytest.mark.parametrize("what, edit, fragments", CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_is_rejected_with_exit_2(tmp_path, capsys, oscillator, what, edit, fragments):
    path = scenario(tmp_path, edit(GOOD))
    code, err = run_cli(capsys, "run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert code == 2
    first = err.splitlines()[0]
    assert str(path) in first
    for frag in fragments:
        assert frag in err, (frag, err)
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing ran


def test_check_reports_every_problem_not_just_the_first(tmp_path, capsys, oscillator):
    text = GOOD.replace('to = "coupling.x1"', 'to = "coupling.x"').replace("step = 1e-3", "step = -1.0\nstpo = 1")
    code, err = run_cli(capsys, "check", str(scenario(tmp_path, text)))
    assert code == 2
    assert "experiment.step: must be positive" in err and "experiment.stpo: unknown key" in err
    text = GOOD.replace('to = "coupling.x1"', 'to = "coupling.x"').replace('from = "coupling.force"', 'from = "coupling.fo"')
    code, err = run_cli(capsys, "check", str(scenario(tmp_path, text)))
    assert code == 2
    assert "connections[0].to" in err and "connections[1].from" in err
    assert len(err.strip().splitlines()) == 2


def test_a_file_that_is_not_an_fmu(tmp_path, capsys):
    fake = tmp_path / "fake.fmu"
    fake.write_text("not a zip")
    text = GOOD.replace('fmu = "OscillatorMass"', f'fmu = "{fake}"')
    code, err = run_cli(capsys, "run", str(scenario(tmp_path, text)), "--quiet")
    assert code == 2
    assert "fmus.mass.fmu" in err and "fake.fmu: not an FMU" in err
    code, err = run_cli(capsys, "info", str(fake))
    assert code == 2 and "not an FMU" in err


def test_missing_scenario_file_and_bad_usage(tmp_path, capsys):
    code, err = run_cli(capsys, "run", str(tmp_path / "nope.toml"))
    assert code == 2 and "nope.toml: no such scenario file" in err
    code, err = run_cli(capsys, "run")
    assert code == 2 and "scenario" in err
    code, err = run_cli(capsys, "run", str(tmp_path / "x.toml"), "--set", "novalue")
    assert code == 2 and "--set 'novalue'" in err
    code, err = run_cli(capsys, "build", "flux")
    assert code == 2 and "unknown FMU 'flux'" in err


def test_set_override_of_an_unknown_instance(tmp_path, capsys, oscillator):
    code, err = run_cli(capsys, "run", str(scenario(tmp_path, GOOD)), "--set", "mas.m=2")
    assert code == 2 and "no instance 'mas'" in err and "'mass'" in err


def test_fmu_rejecting_a_parameter_value_names_it(tmp_path, capsys, lag_fmu):
    # the C lag refuses T <= 0 when it leaves initialisation: the run fails (exit 1) naming the instance
    text = f"""
[experiment]
stop = 0.1
step = 1e-3
[fmus.lag]
fmu = "{lag_fmu}"
[fmus.lag.parameters]
T = -1.0
"""
    code, err = run_cli(capsys, "run", str(scenario(tmp_path, text)), "--out", str(tmp_path / "o"), "--quiet")
    assert code == 1
    assert "instance 'lag'" in err and "fmi2ExitInitializationMode returned Error" in err
