"""FMI 3.0 FMUs as slaves, C test FMUs (tests/master/fmi3_fmu): the staircase as co-simulation (with
a variable of each FMI 3.0 type) alone, isolated, iterated, and in a system with FMI 2.0
co-simulation and Model Exchange instances; the bouncing ball as Model Exchange, against the exact
bounce times and the FMI 2.0 ball."""

import json
import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from flapcosim.cosim.errors import InputError
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load
from flapcosim.cosim.slaves.fmi2 import read_model
from flapcosim.cosim.system import describe

T = 0.13


def flapcosim(*args):
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def stairs_x(t, height=1.0, switch=None):
    """The integral of the staircase that steps by `height` at k T (or at the times `switch`)."""
    switch = np.arange(1, 20) * T if switch is None else switch
    return np.array([height * sum(max(0.0, tt - s) for s in switch) for tt in t])


def toml(tmp_path, fmu, params="", extra_exp="", name="s3.toml", step=0.01):
    path = tmp_path / name
    path.write_text(f"""
[experiment]
stop = 1.0
step = {step}
{extra_exp}
[fmus.s]
fmu = "{fmu}"
[fmus.s.parameters]
{params}
""")
    return path


def test_fmi3_variables_are_read_with_their_types(fmi3_stairs):
    m = read_model(fmi3_stairs)
    assert m.fmi_version == "3.0" and m.interface == "cs"
    got = {n: (v.type, v.fmi_type) for n, v in m.variables.items()}
    assert got == {"x": ("Real", "Float64"), "y": ("Real", "Float64"), "T": ("Real", "Float64"),
                   "step": ("Real", "Float32"), "events": ("Integer", "Int32"), "frozen": ("Boolean", "Boolean"),
                   "label": ("String", "String"), "end_at": ("Real", "Float64"),
                   "handled": ("Integer", "Int32"), "rogue": ("Boolean", "Boolean"), "crash_at": ("Real", "Float64"),
                   "crash_in": ("Integer", "Int32")}  # the independent time is not one
    assert m.capabilities["canGetAndSetFMUstate"]


def test_fmi3_staircase_runs_exactly_with_each_type_set(tmp_path, fmi3_stairs):
    r = run_scenario(load(toml(tmp_path, fmi3_stairs, 'step = 2.5\nlabel = "three"')), tmp_path / "out")
    assert r.ok, r.message
    t = r["time"]
    k = np.floor(t / T + 1e-9)
    assert np.array_equal(r["s.events"], k)  # Int32
    assert np.array_equal(r["s.y"], 2.5 * k)  # the Float32 parameter set
    assert np.max(np.abs(r["s.x"] - stairs_x(t, 2.5))) < 1e-12
    frozen = run_scenario(load(toml(tmp_path, fmi3_stairs, "frozen = true", name="f.toml")))  # Boolean
    assert frozen.ok and not frozen["s.y"].any()


def test_fmi3_termination_ends_the_run_with_exit_0(tmp_path, fmi3_stairs):
    out = tmp_path / "out"
    p = flapcosim("run", toml(tmp_path, fmi3_stairs, "end_at = 0.5"), "--quiet", "--out", out)
    assert p.returncode == 0, p.stderr
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "terminated" and info["terminated_by"] == "s"
    rows = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    assert rows["time"][-1] == pytest.approx(0.49)  # the start of the step it ended in


def test_fmi3_isolated_and_rolled_back_gives_the_same_staircase(tmp_path, fmi3_stairs):
    a = run_scenario(load(toml(tmp_path, fmi3_stairs)), tmp_path / "a")
    b = run_scenario(load(toml(tmp_path, fmi3_stairs), isolate=True), tmp_path / "b")
    assert a.ok and b.ok, (a.message, b.message)
    assert (tmp_path / "a" / "timeseries.csv").read_bytes() == (tmp_path / "b" / "timeseries.csv").read_bytes()
    c = run_scenario(load(toml(tmp_path, fmi3_stairs, extra_exp="iterations = 3", name="it.toml")))
    assert c.ok, c.message  # every pass restores the FMU state (fmi3SetFMUState) and repeats the step
    assert np.array_equal(c["s.y"], a["s.y"]) and np.max(np.abs(c["s.x"] - a["s.x"])) < 1e-12


def test_mixed_fmi3_cs_fmi2_me_and_fmi2_cs_in_one_system(tmp_path, fmi3_stairs, me_fmus, lag_fmu):
    # stairs (FMI 3.0 CS) pushes the oscillator (FMI 2.0 ME), whose position the lag (FMI 2.0 CS) follows
    path = tmp_path / "mixed.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 0.01
algorithm = "jacobi"
[fmus.s]
fmu = "{fmi3_stairs}"
[fmus.o]
fmu = "{me_fmus['osc']}"
relative_tolerance = 1e-10
[fmus.o.parameters]
k = 100.0
[fmus.lag]
fmu = "{lag_fmu}"
[fmus.lag.parameters]
T = 0.05
[[connections]]
from = "s.y"
to = "o.F"
[[connections]]
from = "o.x"
to = "lag.u"
""")
    system = describe(load(path))
    assert [(m.fmi_version, m.interface) for m in system.models.values()] == [("3.0", "cs"), ("2.0", "me"),
                                                                             ("2.0", "cs")]
    r = run_scenario(load(path))
    assert r.ok, r.message
    t, y, x, lag = r["time"], r["s.y"], r["o.x"], r["lag.y"]
    from scipy.linalg import expm

    h = 0.01
    A = np.array([[0.0, 1.0], [-100.0, 0.0]])
    E = expm(A * h)
    G = np.linalg.solve(A, E - np.eye(2))
    s, xs, ls = np.zeros(2), [0.0], [0.0]
    for n in range(len(t) - 1):  # Jacobi: each gets the others' values at t_n, held over the step
        ls.append(x[n] + (ls[-1] - x[n]) * math.exp(-h / 0.05))
        s = E @ s + G @ np.array([0.0, y[n]])
        xs.append(s[0])
    assert np.abs(x).max() > 0.05
    assert np.max(np.abs(x - np.array(xs))) < 1e-6
    assert np.max(np.abs(lag - np.array(ls))) < 1e-12


def test_fmi3_bad_input_is_one_line(tmp_path, fmi3_stairs):
    p = flapcosim("run", toml(tmp_path, fmi3_stairs, "stepp = 1.0"), "--quiet")
    assert p.returncode == 2 and "instance 's' has no variable 'stepp' (did you mean 'step'" in p.stderr, p.stderr
    with pytest.raises(InputError, match="has no Model Exchange interface"):
        read_model(fmi3_stairs, "me")
    # an FMU with a clock: refused by name (arrays: test_fmi3_arrays.py)
    with zipfile.ZipFile(fmi3_stairs) as z:
        text, lib = z.read("modelDescription.xml").decode(), z.read("binaries/x86_64-linux/stairs3.so")
    for extra, message in [('<Clock name="tick" valueReference="20" causality="input" variability="discrete"/>',
                            "variable 'tick': Clock variables (clocks) are not supported")]:
        fmu = tmp_path / "bad.fmu"
        with zipfile.ZipFile(fmu, "w") as z:
            z.writestr("modelDescription.xml", text.replace("</ModelVariables>", extra + "</ModelVariables>"))
            z.writestr("binaries/x86_64-linux/stairs3.so", lib)
        p = flapcosim("info", fmu)
        assert p.returncode == 2 and message in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_fmi3_me_ball_bounces_exactly_as_the_fmi2_ball(tmp_path, fmi3_fmus, me_fmus):
    def ball(fmu, name):
        path = tmp_path / name
        path.write_text(f"""
[experiment]
stop = 3.0
step = 0.01
[fmus.ball]
fmu = "{fmu}"
relative_tolerance = 1e-9
""")
        return path

    m = read_model(fmi3_fmus["ball3"])
    assert (m.fmi_version, m.interface, m.n_states, m.n_indicators) == ("3.0", "me", 2, 1)
    r3 = run_scenario(load(ball(fmi3_fmus["ball3"], "b3.toml")), tmp_path / "b3")
    r2 = run_scenario(load(ball(me_fmus["ball"], "b2.toml")))
    assert r3.ok and r2.ok, (r3.message, r2.message)
    lb = np.unique(r3["ball.last_bounce"][r3["ball.last_bounce"] > 0])
    t1 = math.sqrt(2 / 9.81)
    exact = t1 + np.concatenate([[0], np.cumsum([2 * 0.8**k * t1 for k in range(1, 6)])])
    assert len(lb) == 6 and np.max(np.abs(lb - exact)) < 1e-6
    for c in ("ball.h", "ball.v", "ball.last_bounce", "ball.bounces"):  # one integration, two FMI versions
        assert np.array_equal(r3[c], r2[c]), c
    stats = json.loads((tmp_path / "b3" / "run.json").read_text())["step_statistics"]["integrators"]["ball"]
    assert stats["state_events"] == 6
    iso = run_scenario(load(ball(fmi3_fmus["ball3"], "b3.toml"), isolate=True))
    assert iso.ok and np.array_equal(iso["ball.h"], r3["ball.h"])


def test_fmi3_cs_event_mode_and_early_return_step_the_staircase_exactly(tmp_path, fmi3_fmus):
    """stairs3 with hasEventMode returns early at each event inside a step (eventHandlingNeeded), and the
    master's event iteration steps it up (fmi3UpdateDiscreteStates); at step 0.05 the events at k T fall
    inside steps and on step ends (13 T = 0.65).  The same staircase as the FMU's own event handling."""
    plain = run_scenario(load(toml(tmp_path, fmi3_fmus["stairs3"], name="p.toml", step=0.05)))
    path = toml(tmp_path, fmi3_fmus["stairs3_events"], name="e.toml", step=0.05)
    assert read_model(fmi3_fmus["stairs3_events"]).capabilities["hasEventMode"]
    for isolate in (False, True):
        r = run_scenario(load(path, isolate=isolate))
        assert r.ok, r.message
        t = r["time"]
        k = np.floor(t / T + 1e-9)
        assert np.array_equal(r["s.events"], k) and np.array_equal(r["s.y"], k)
        assert np.array_equal(r["s.handled"], k) and not plain["s.handled"].any()  # by the master's event mode
        assert np.max(np.abs(r["s.x"] - stairs_x(t))) < 1e-12
        assert np.max(np.abs(r["s.x"] - plain["s.x"])) < 1e-12
    # iterated: every pass restores the state and repeats the step with its events
    it = run_scenario(load(toml(tmp_path, fmi3_fmus["stairs3_events"], extra_exp="iterations = 2", name="it.toml",
                                step=0.05)))
    assert it.ok and np.array_equal(it["s.handled"], r["s.handled"]) and np.array_equal(it["s.x"], r["s.x"])


def test_fmi3_cs_early_return_without_event_mode_fails_with_a_message(tmp_path, fmi3_stairs):
    out = tmp_path / "out"
    p = flapcosim("run", toml(tmp_path, fmi3_stairs, "rogue = true", step=0.05), "--quiet", "--out", out)
    assert p.returncode == 1, p.stderr
    assert ("instance 's': fmi3DoStep returned early (earlyReturn) at 0.13 s, though it has no event mode and the"
            " master instantiated it with eventModeUsed = earlyReturnAllowed = false; at t=0.1 s") in p.stderr, p.stderr
    rows = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    assert rows["time"][-1] == pytest.approx(0.1)  # the results so far are kept


@pytest.mark.parametrize("crash_in, call, at", [(1, "fmi3DoStep", 0.5), (2, "fmi3GetFloat64", 0.49),
                                                (3, "fmi3GetInt32", 0.49)])  # a get: after the step from 0.49 s
def test_a_crashing_isolated_fmi3_fmu_is_named_with_its_fmi3_call(tmp_path, fmi3_stairs, crash_in, call, at):
    path = tmp_path / "crash.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 0.01
[fmus.s]
fmu = "{fmi3_stairs}"
isolation = "process"
[fmus.s.parameters]
crash_at = 0.5
crash_in = {crash_in}
""")
    out = tmp_path / "out"
    p = flapcosim("run", path, "--quiet", "--out", out)
    assert p.returncode == 1, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert f"instance 's': {call}: the FMU's process died (signal SIGSEGV) at t={at:g} s" in line, line
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
    rows = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    assert rows["time"][-1] == pytest.approx(at)  # the rows before the crash


def test_isolation_names_the_calls_of_each_fmi_version_and_interface(fmi3_fmus, me_fmus, fmi3_stairs):
    from flapcosim.cosim.slaves.isolation_wire import fmi_name

    cs3, me3, me2 = read_model(fmi3_stairs), read_model(fmi3_fmus["ball3"]), read_model(me_fmus["ball"])
    assert [fmi_name(op, cs3) for op in [("instantiate",), ("step", 0.0, 0.1), ("set", 0, b""),
                                         ("call", "get_state", ()), ("call", "get_values", ("Integer", [4]))]] == [
        "fmi3InstantiateCoSimulation", "fmi3DoStep", "fmi3SetFloat64", "fmi3GetFMUState", "fmi3GetInt32"]
    assert fmi_name(("call", "set_value", (cs3.variables["step"], 1.0)), cs3) == "fmi3SetFloat32"
    assert fmi_name(("instantiate",), me3) == "fmi3InstantiateModelExchange"
    assert fmi_name(("step", 0.0, 0.1), me3) == "the integration step (fmi3GetContinuousStateDerivatives, ...)"
    assert fmi_name(("step", 0.0, 0.1), me2) == "the integration step (fmi2GetDerivatives, ...)"
    assert fmi_name(("step", 0.0, 0.1)) == "fmi2DoStep" and fmi_name(("get", 0)) == "fmi2GetReal"
