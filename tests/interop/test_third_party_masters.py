"""The flap system (EMA <-> linkage, Jacobi, 1e-4 s) in libcosim and Ecos, against `flapcosim run`.

Third-party masters run in child processes (run_libcosim.py, run_ecos.py) that write a JSON file
and end with os._exit.  Findings that shape what is compared (docs/interop.md):
- libcosim and Ecos read every output before handing the new inputs; flapcosim reads
  feed-through outputs (linkage.rod_force depends on nut_velocity through drive.damping) after.
  With drive.damping = 0 the schemes coincide; with the damper they differ from the first step
  in which the nut moves (measured: rod_force 25.2 N in flapcosim, 0 in libcosim, at step 51).
- The flap system at this step amplifies rounding differences fast (a 2.5e-16 change of the
  command passes 1e-9 relative after ~260 steps in flapcosim itself), and libcosim's time is
  integer nanoseconds, t_n = n*100000/1e9, not t0 + n*h: comparisons stop at 0.01 s.
"""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flapcosim.cosim.runner import run_file

HERE = Path(__file__).resolve().parent
SCENARIO = HERE.parents[1] / "scenarios" / "system" / "flap_jacobi.toml"
RECORD = ["ema.nut_velocity", "ema.nut_position", "ema.motor_speed", "ema.i_q", "linkage.rod_position",
          "linkage.rod_force"]
CONNECTIONS = [["ema.nut_velocity", "linkage.nut_velocity"], ["linkage.rod_position", "ema.rod_position"],
               ["linkage.rod_force", "ema.rod_force"]]
COMMAND = 0.002  # the scenario's constant position command
# the scenario's parameters, for the masters driven through their APIs
PARAMETERS = {f"{inst}.{name}": value for inst, spec in tomllib.loads(SCENARIO.read_text())["fmus"].items()
              for name, value in spec.get("parameters", {}).items()}


def ours(stop, damping=None):
    sets = [] if damping is None else [("linkage.drive.damping", damping)]
    res = run_file(SCENARIO, overrides=sets, stop_time=stop)
    assert res.ok, res.message
    return res


def run_child(script, spec, tmp_path):
    spec_file, out_file = tmp_path / f"{script}.spec.json", tmp_path / f"{script}.out.json"
    spec_file.write_text(json.dumps(spec))
    proc = subprocess.run([sys.executable, str(HERE / script), str(spec_file), str(out_file)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{script} failed (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(out_file.read_text())


def api_spec(project_fmu, steps, initial):
    return {"step": 1e-4, "steps": steps, "record": RECORD, "connections": CONNECTIONS,
            "fmus": {"ema": str(project_fmu("EMA")), "linkage": str(project_fmu("Linkage"))},
            "initial": {"ema.position_command": COMMAND, **PARAMETERS, **initial}}


def max_rel(theirs, res, names, n):
    """Worst difference over the first n steps, relative to each signal's largest magnitude
    (absolute for a signal that is still zero)."""
    out = {}
    for k in names:
        a, b = np.array(theirs[k][:n]), res[k][1:n + 1]  # their rows start after the first step
        scale = np.abs(b).max()
        out[k] = float(np.abs(a - b).max() / (scale if scale > 0 else 1.0))
    return out


@pytest.fixture(scope="module")
def no_damper_ours(project_fmu):
    return ours(0.01, damping=0.0)


def test_libcosim_runs_the_flap_system_like_flapcosim(project_fmu, tmp_path, no_damper_ours):
    theirs = run_child("run_libcosim.py", api_spec(project_fmu, 100, {"linkage.drive.damping": 0.0}), tmp_path)
    assert np.abs(no_damper_ours["ema.nut_velocity"]).max() > 0  # the nut moves: the coupling is active
    rel = max_rel(theirs, no_damper_ours, RECORD, 100)
    assert max(rel.values()) < 1e-9, rel


def test_libcosim_reads_feedthrough_outputs_before_the_new_inputs(project_fmu, tmp_path):
    res = ours(0.006)
    theirs = run_child("run_libcosim.py", api_spec(project_fmu, 60, {}), tmp_path)
    v = res["ema.nut_velocity"][1:]
    k = int(np.flatnonzero(v)[0])  # the first step in which the nut moves
    damping = 2e4  # linkage default drive.damping
    assert theirs["linkage.rod_force"][k] == 0.0  # the linkage still holds the old (zero) velocity
    assert res["linkage.rod_force"][k + 1] == pytest.approx(damping * v[k], rel=1e-3)
    rel = max_rel(theirs, res, RECORD, k)  # up to then the two agree to rounding
    assert max(rel.values()) < 1e-12, rel


def test_exported_ssp_runs_in_libcosim_and_in_flapcosim(project_fmu, tmp_path, no_damper_ours):
    ssp = tmp_path / "flap.ssp"
    proc = subprocess.run([sys.executable, "-m", "flapcosim", "export-ssp", str(SCENARIO), "--out", str(ssp),
                           "--set", "linkage.drive.damping=0.0"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    theirs = run_child("run_libcosim.py", {"ssp": str(ssp), "step": 1e-4, "steps": 100, "record": RECORD,
                                           "instances": ["ema", "linkage"]}, tmp_path)
    rel = max_rel(theirs, no_damper_ours, RECORD, 100)
    assert max(rel.values()) < 1e-9, rel
    # flapcosim runs the package: the same trajectory as the TOML scenario, bit for bit
    back = run_file(ssp, stop_time=0.01)
    assert back.ok, back.message
    for k in RECORD:
        assert np.array_equal(back[k], no_damper_ours[k]), k


@pytest.fixture(scope="module")
def ecos_available():
    probe = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True)
    if probe.returncode != 0 and "libtbb" in probe.stderr:
        import os
        import shutil

        if os.geteuid() == 0 and shutil.which("apt-get"):
            cmd = ["apt-get", "install", "-y", "libtbb12"]
            if subprocess.run(cmd, capture_output=True).returncode != 0:
                subprocess.run(["apt-get", "update"], capture_output=True)
                subprocess.run(cmd, capture_output=True)
            probe = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"ecospy cannot be imported (needs Debian's libtbb12; not root or no apt-get):"
                    f" {probe.stderr.strip().splitlines()[-1] if probe.stderr.strip() else 'unknown'}")


def test_ecos_runs_the_flap_system_like_flapcosim(project_fmu, tmp_path, ecos_available, no_damper_ours):
    theirs = run_child("run_ecos.py", api_spec(project_fmu, 100, {"linkage.drive.damping": 0.0}), tmp_path)
    assert np.abs(no_damper_ours["ema.nut_velocity"]).max() > 0  # the nut moves: the coupling is active
    rel = max_rel(theirs, no_damper_ours, RECORD, 100)
    assert max(rel.values()) < 1e-9, rel


def test_ecos_also_reads_feedthrough_outputs_before_the_new_inputs(project_fmu, tmp_path, ecos_available,
                                                                   no_damper_ours):
    """Ecos, like libcosim, reads every output and then sets every input: during the step after the
    nut starts moving, the EMA still sees the rod force of the old (zero) nut velocity, so its nut
    velocity is the one of the run without the damper; flapcosim hands the new velocity first."""
    res = ours(0.006)
    theirs = run_child("run_ecos.py", api_spec(project_fmu, 60, {}), tmp_path)
    k = int(np.flatnonzero(res["ema.nut_velocity"][1:])[0])  # the first step in which the nut moves
    assert theirs["linkage.rod_force"][k] > 1.0  # the damper force of the new velocity (read after the step)
    v_ecos, v_ours, v_no_damper = theirs["ema.nut_velocity"][k + 1], res["ema.nut_velocity"][k + 2], \
        no_damper_ours["ema.nut_velocity"][k + 2]
    assert v_ecos == pytest.approx(v_no_damper, rel=1e-9)
    assert abs(v_ours - v_no_damper) > 1e-3 * abs(v_no_damper)
    rel = max_rel(theirs, res, RECORD, k)  # up to then the two agree to rounding
    assert max(rel.values()) < 1e-12, rel
