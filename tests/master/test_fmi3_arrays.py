"""FMI 3.0 array variables (C test FMU tests/master/fmi3_fmu/decay3: x' = -k x + u, each an array of n
elements, n a structural parameter), one variable per element to the master: `x[2]`, `m[1,3]`.
Co-simulation and Model Exchange against the exact solution, connected element to element,
isolated, set whole or by element, and refused where they cannot be set."""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load
from flapcosim.cosim.slaves.fmi2 import read_model

H = 0.01


def flapcosim(*args):
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def scenario(tmp_path, fmu, a="", b="", name="d.toml", isolation=""):
    """a (co-simulation) drives b (Model Exchange) through y[1] -> u[2], Jacobi: inputs held from t_n."""
    path = tmp_path / name
    path.write_text(f"""
[experiment]
stop = 1.0
step = {H}
algorithm = "jacobi"
[fmus.a]
fmu = "{fmu}"
{isolation}
[fmus.a.parameters]
{a}
[fmus.b]
fmu = "{fmu}"
interface = "me"
relative_tolerance = 1e-10
{isolation}
[fmus.b.parameters]
{b}
[[connections]]
from = "a.y[1]"
to = "b.u[2]"
""")
    return path


def decay(x0, k, u, h=H):
    """The exact solution of x' = -k x + u with u[n] held over each step, at the steps' ends."""
    x = [x0]
    for un in u[:-1]:
        e = math.exp(-k * h)
        x.append(x[-1] * e + un / k * (1 - e))
    return np.array(x)


def test_arrays_are_one_variable_per_element(fmi3_fmus):
    m = read_model(fmi3_fmus["decay3"])
    assert m.arrays == {"k": (3,), "x0": (3,), "x": (3,), "der(x)": (3,), "u": (3,), "y": (3,), "m": (2, 3),
                        "ids": (2,), "twice": (2,)}  # sizes from the structural parameter n (start 3) and fixed ones
    assert [n for n in m.variables if n.startswith("m[")] == ["m[1,1]", "m[1,2]", "m[1,3]", "m[2,1]", "m[2,2]",
                                                             "m[2,3]"]  # row-major
    k = [m.variables[f"k[{i}]"] for i in (1, 2, 3)]
    assert [(v.start, v.element[1:]) for v in k] == [("1", (0, 3)), ("2", (1, 3)), ("3", (2, 3))]
    assert len({v.vr for v in m.variables.values()}) == len(m.variables)  # each element a key of its own
    assert m.variables["y[2]"].dependencies == ["u[1]", "u[2]", "u[3]"]  # y depends on the array u
    assert m.variables["n"].structural == "k, x0, x, der(x), u, y, m"
    p = flapcosim("info", fmi3_fmus["decay3"])
    assert p.returncode == 0 and "arrays (one variable per element, row-major): k[3], x0[3]" in p.stdout, p.stderr
    p = flapcosim("validate", fmi3_fmus["decay3"])  # fmpy's FMI 3.0 checks and the project's, per array
    assert p.returncode == 0 and "ok (fmpy validate_fmu and flapcosim checks)" in p.stdout, p.stdout + p.stderr


@pytest.mark.parametrize("isolated", [False, True])
def test_array_elements_match_the_exact_solution_in_cs_and_me(tmp_path, fmi3_fmus, isolated):
    path = scenario(tmp_path, fmi3_fmus["decay3"], a='x0 = [1.0, 2.0, 3.0]\n"k[3]" = 5.0\nids = [1, -4]',
                    b="k = [0.5, 1.5, 2.5]", isolation='isolation = "process"' if isolated else "")
    r = run_scenario(load(path), tmp_path / "out")
    assert r.ok, r.message
    t = r["time"]
    n = len(t)
    for j, (x0, k) in enumerate([(1.0, 1.0), (2.0, 2.0), (3.0, 5.0)], 1):  # co-simulation: exact steps
        exact = x0 * np.exp(-k * t)
        assert np.max(np.abs(r[f"a.x[{j}]"] - exact)) < 1e-14
        for i in (1, 2):
            assert np.array_equal(r[f"a.m[{i},{j}]"], i * r[f"a.x[{j}]"])
    assert np.array_equal(r["a.twice[1]"], np.full(n, 2.0)) and np.array_equal(r["a.twice[2]"], np.full(n, -8.0))
    assert np.array_equal(r["b.twice[1]"], np.full(n, 14.0))  # b keeps the start values
    # Model Exchange: b.u[2] is a.y[1] = a.x[1] held over each step, b.x[1] and b.x[3] free decays
    u = r["a.y[1]"]
    assert np.max(np.abs(r["b.x[2]"] - decay(1.0, 1.5, u))) < 1e-7
    assert np.max(np.abs(r["b.x[1]"] - np.exp(-0.5 * t))) < 1e-7
    assert np.max(np.abs(r["b.x[3]"] - np.exp(-2.5 * t))) < 1e-7  # CVODE restarted at every step (its input changes)
    assert np.array_equal(r["b.y[2]"][1:], r["b.x[2]"][1:] + u[:-1])  # feed-through of the input element (as held)
    with open(tmp_path / "out" / "timeseries.csv") as f:
        header = next(csv.reader(f))
    assert header == r.columns and "a.m[2,3]" in header  # quoted in the file: the name holds a comma
    if isolated:
        inproc = run_scenario(load(scenario(tmp_path, fmi3_fmus["decay3"], a='x0 = [1.0, 2.0, 3.0]\n"k[3]" = 5.0\n'
                                            'ids = [1, -4]', b="k = [0.5, 1.5, 2.5]", name="in.toml")))
        for c in r.columns:
            assert np.array_equal(r[c], inproc[c]), c


def test_array_elements_set_from_the_command_line_and_refused_with_one_line(tmp_path, fmi3_fmus):
    path = scenario(tmp_path, fmi3_fmus["decay3"])
    out = tmp_path / "out"
    p = flapcosim("run", path, "--quiet", "--out", out, "--set", "a.k[2]=4.0", "--set", "b.x0=[2, 2, 2]")
    assert p.returncode == 0, p.stderr
    rows = np.genfromtxt(out / "timeseries.csv", delimiter=",", skip_header=1)
    with open(out / "timeseries.csv") as f:
        header = next(csv.reader(f))
    col = {c: rows[:, i] for i, c in enumerate(header)}
    assert np.max(np.abs(col["a.x[2]"] - np.exp(-4.0 * col["time"]))) < 1e-14
    assert np.max(np.abs(col["b.x[1]"] - 2 * np.exp(-col["time"]))) < 1e-8
    assert json.loads((out / "run.json").read_text())["scenario"]["fmus"]["b"]["parameters"]["x0"] == [2, 2, 2]
    for args, message in [(("--set", "a.n=4"), "fmus.a.parameters.n: a structural parameter (it sizes k, x0, x,"),
                          (("--set", "a.x0=[1, 2]"), "the array 'x0' has shape [3]: expected a list of 3 values"),
                          (("--set", "a.k[4]=1"), "instance 'a' has no variable 'k[4]'"),
                          (("--set", "a.x[1]=1"), "cannot be set (causality output")]:
        p = flapcosim("run", path, "--quiet", *args)
        assert p.returncode == 2 and message in p.stderr and len(p.stderr.strip().splitlines()) == 1, (args, p.stderr)
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace('to = "b.u[2]"', 'to = "b.u[4]"'))
    p = flapcosim("check", bad)
    assert p.returncode == 2 and "instance 'b' has no variable 'u[4]'" in p.stderr, p.stderr
