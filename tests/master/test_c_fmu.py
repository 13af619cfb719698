"""An FMU that pythonfmu did not build: a first-order lag written in C."""

import math

import numpy as np
from scipy.linalg import expm

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load


def test_lag_alone_follows_its_exact_step_response(tmp_path, lag_fmu):
    path = tmp_path / "lag.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 1e-3
[fmus.lag]
fmu = "{lag_fmu}"
[fmus.lag.parameters]
T = 0.2
[inputs."lag.u"]
signal = "step"
time = 0.0
final = 2.0
""")
    r = run_scenario(load(path))
    assert r.ok, r.message
    t = r["time"]
    assert np.max(np.abs(r["lag.y"] - 2.0 * (1 - np.exp(-t / 0.2)))) < 1e-12


def test_lag_coupled_both_ways_to_a_pythonfmu_mass(tmp_path, lag_fmu, oscillator):
    # m x'' = -k x + y,  T y' = x - y  (the lag's output pushes the mass it follows)
    path = tmp_path / "coupled.toml"
    path.write_text(f"""
[experiment]
stop = 2.0
step = 1e-3
algorithm = "jacobi"
extrapolation = 1
output_interval = 0.01
[fmus.mass]
fmu = "{oscillator['mass']}"
[fmus.mass.parameters]
x0 = 1.0
[fmus.lag]
fmu = "{lag_fmu}"
[fmus.lag.parameters]
T = 0.1
[[connections]]
from = "mass.x"
to = "lag.u"
[[connections]]
from = "lag.y"
to = "mass.force"
""")
    r = run_scenario(load(path))
    assert r.ok, r.message
    k, T = 4 * math.pi**2, 0.1
    A = np.array([[0, 1, 0], [-k, 0, 1], [1 / T, 0, -1 / T]])
    exact = np.array([expm(A * t) @ [1.0, 0.0, 0.0] for t in r["time"]])
    assert np.max(np.abs(r["mass.x"] - exact[:, 0])) < 1e-4
    assert np.max(np.abs(r["lag.y"] - exact[:, 2])) < 1e-4
