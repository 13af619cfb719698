"""A C host runs EMA.fmu with the environment `flapcosim env` prints, and gets fmpy's result.

C hosts (FMU Compliance Checker, fmusim, the OMSimulator command line) do not link libpython:
without the printed LD_PRELOAD a pythonfmu FMU cannot even be loaded, and without PYTHONHOME and
PYTHONPATH its interpreter finds neither the standard library nor numpy.
"""

import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).resolve().parent
STEPS, H, COMMAND = 300, 1e-4, 0.002


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc/gcc): the C-host test needs one")
    exe = tmp_path_factory.mktemp("host") / "fmi_host"
    subprocess.run([cc, "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(HERE / "c_host" / "fmi_host.c"),
                    "-o", str(exe), "-ldl"], check=True)
    return exe


def env_from_flapcosim(fmu):
    p = subprocess.run([sys.executable, "-m", "flapcosim", "env", str(fmu)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    env = {}
    for line in p.stdout.splitlines():
        if line.startswith("export "):
            key, _, value = line[len("export "):].partition("=")
            env[key] = shlex.split(value)[0]
    assert set(env) == {"LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"}
    return env


def fmpy_result(fmu, unzipped, md, vr):
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="EMA", instanceName="ref")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal([vr["position_command"]], [COMMAND])
    f.exitInitializationMode()
    for n in range(STEPS):
        f.doStep(n * H, H)
    out = f.getReal([vr["nut_position"], vr["motor_speed"]])
    f.terminate()
    f.fmi2FreeInstance(f.component)
    return out


def test_a_c_host_runs_ema_with_the_printed_environment(host, project_fmu, tmp_path):
    fmu = project_fmu("EMA")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu), str(tmp_path / "ema"))
    cmd = [str(host), unzipped, "EMA", md.guid, str(STEPS), repr(H), "set", f"{vr['position_command']}={COMMAND!r}",
           "get", str(vr["nut_position"]), str(vr["motor_speed"])]
    base = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}  # a clean shell: no Python of ours around

    bare = subprocess.run(cmd, capture_output=True, text=True, env=base, timeout=300)
    assert bare.returncode != 0  # libpython is not there: the FMU's library cannot be loaded
    env = env_from_flapcosim(fmu)
    no_home = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                             env={**base, **{k: v for k, v in env.items() if k != "PYTHONHOME"}})
    assert no_home.returncode != 0  # the interpreter starts but misses the standard library

    run = subprocess.run(cmd, capture_output=True, text=True, env={**base, **env}, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    t, nut, speed = map(float, run.stdout.split())
    assert t == pytest.approx(STEPS * H)
    assert nut > 0.0  # the EMA moved towards the command
    assert [nut, speed] == fmpy_result(fmu, unzipped, md, vr)  # the same computation, bit for bit
