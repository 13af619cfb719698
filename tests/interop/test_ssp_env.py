"""export-ssp refusals, reading bad SSP packages, and `flapcosim env`."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from flapcosim.cosim.errors import InputError
from flapcosim.cosim.scenario_files import load

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "system" / "flap_jacobi.toml"


def cli(*args):
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True)


def test_a_time_varying_signal_is_refused_naming_the_input(tmp_path):
    p = cli("export-ssp", ROOT / "scenarios" / "ema" / "sine_1hz.toml", "--out", tmp_path / "x.ssp")
    assert p.returncode == 2
    assert 'inputs."ema.position_command": a sine signal cannot be expressed in SSP' in p.stderr
    assert not (tmp_path / "x.ssp").exists()


@pytest.fixture(scope="module")
def package(tmp_path_factory, project_fmu):
    out = tmp_path_factory.mktemp("ssp") / "flap.ssp"
    p = cli("export-ssp", SCENARIO, "--out", out)
    assert p.returncode == 0, p.stderr
    return out


def test_package_holds_units_parameters_step_and_fmus(package):
    with zipfile.ZipFile(package) as z:
        assert {"SystemStructure.ssd", "resources/EMA.fmu", "resources/Linkage.fmu"} <= set(z.namelist())
        ssd = z.read("SystemStructure.ssd").decode()
    assert '<ssc:Real unit="m/s" />' in ssd and '<ssc:Unit name="N">' in ssd
    assert 'baseStepSize="0.0001"' in ssd and 'type="com.opensimulationplatform"' in ssd
    assert '<ssv:Parameter name="position_command">' in ssd
    sc = load(package)
    assert sc.experiment.step == 1e-4 and sc.experiment.algorithm == "jacobi" and sc.experiment.stop == 0.1
    assert sc.inputs == {"ema.position_command": {"signal": "constant", "value": 0.002}}
    assert [tuple(c) for c in sc.connections] == [("ema.nut_velocity", "linkage.nut_velocity"),
                                                  ("linkage.rod_position", "ema.rod_position"),
                                                  ("linkage.rod_force", "ema.rod_force")]


def _rewrite(package, tmp_path, edit):
    out = tmp_path / "edited.ssp"
    with zipfile.ZipFile(package) as z, zipfile.ZipFile(out, "w") as w:
        for n in z.namelist():
            data = z.read(n)
            w.writestr(n, edit(data.decode()).encode() if n == "SystemStructure.ssd" else data)
    return out


@pytest.mark.parametrize("edit, fragment", [
    (lambda s: s.replace('baseStepSize="0.0001"', "").replace('stepSize="0.0001"', ""), "no step size"),
    (lambda s: s.replace('source="resources/Linkage.fmu"', 'source="resources/Nope.fmu"'),
     "Component 'linkage': source 'resources/Nope.fmu' is not an FMU in the package"),
    # a connection without startElement starts at the system's own connector (issue 15: read, not refused)
    (lambda s: s.replace('startElement="linkage"', "", 1),
     "System 'flap_jacobi'/Connection[1]: system 'flap_jacobi' has no connector 'rod_position'"),
    (lambda s: s.replace('<ssv:Real value="0.002"', '<ssv:Real value="two"'), "is not a Real"),
])
def test_bad_packages_are_input_errors_naming_the_element(package, tmp_path, edit, fragment):
    with pytest.raises(InputError) as e:
        load(_rewrite(package, tmp_path, edit))
    assert any(fragment in p for p in e.value.problems), e.value.problems


def test_env_prints_preload_and_pythonpath_for_this_installation(project_fmu):
    import sys
    import sysconfig

    p = cli("env", project_fmu("EMA"))
    assert p.returncode == 0, p.stderr
    lines = [l for l in p.stdout.splitlines() if l.startswith("export ")]
    preload = lines[0].split("=", 1)[1]
    assert lines[0].startswith("export LD_PRELOAD=") and Path(preload).is_file() and "libpython" in preload
    assert lines[1] == f"export PYTHONHOME={sys.base_prefix}"
    assert sysconfig.get_paths()["purelib"] in lines[2]
