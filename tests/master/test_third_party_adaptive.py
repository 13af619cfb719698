"""A third-party FMU in adaptive mode: a pythonfmu lag built here with pythonfmu's own state handling."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load

LAG = '''
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Lag(Fmi2Slave):
    description = "first-order lag T y' = u + w - y, exact for held inputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.T, self.u, self.w, self.y = 0.1, 0.0, 0.0, 0.0
        self.register_variable(Real("T", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("w", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        v = self.u + self.w
        self.y = v + (self.y - v) * math.exp(-step_size / self.T)
        return True
'''


@pytest.fixture(scope="module")
def lag(tmp_path_factory):
    from pythonfmu.builder import FmuBuilder

    d = tmp_path_factory.mktemp("pylag")
    script = d / "lag.py"
    script.write_text(LAG)
    # pythonfmu's default state handling: the registered variables, which are all this lag's state
    return FmuBuilder.build_FMU(script, dest=d, needsExecutionTool=False, canGetAndSetFMUstate=True)


def scenario(tmp_path, oscillator, lag, extra=""):
    p = tmp_path / "s.toml"
    p.write_text(f"""
[experiment]
stop = 2.0
step = 1e-3
algorithm = "jacobi"
extrapolation = 1
step_control = "adaptive"
tolerance = 1e-4
[fmus.mass]
fmu = "{oscillator['mass']}"
[fmus.mass.parameters]
x0 = 1.0
[fmus.lag]
fmu = "{lag}"
[[connections]]
from = "mass.x"
to = "lag.u"
[[connections]]
from = "lag.y"
to = "mass.force"
{extra}""")
    return p


def test_a_pythonfmu_lag_coupled_to_the_mass_follows_the_exact_solution(tmp_path, oscillator, lag):
    # m x'' = -k x + y,  T y' = x - y
    r = run_scenario(load(scenario(tmp_path, oscillator, lag), [("experiment.stop", 1.0)]))
    assert r.ok, r.message
    k, T = 4 * math.pi**2, 0.1
    A = np.array([[0, 1, 0], [-k, 0, 1], [1 / T, 0, -1 / T]])
    exact = np.array([expm(A * t) @ [1.0, 0.0, 0.0] for t in r["time"]])
    err = np.max(np.abs(r["mass.x"] - exact[:, 0])) / np.max(np.abs(exact[:, 0]))
    assert 1e-6 < err < 2e-4, err  # about the tolerance, 1e-4
    st = r.info["step_statistics"]
    assert st["smallest_step"] < st["largest_step"] / 2  # the steps really varied


def test_its_rollbacks_leave_no_trace(tmp_path, oscillator, lag):
    sc = load(scenario(tmp_path, oscillator, lag), [("experiment.stop", 0.5)])
    direct, forced = run_scenario(sc), run_scenario(sc, reject_every=2)
    assert direct.ok and forced.ok
    assert forced.info["step_statistics"]["rejected_steps"] > direct.info["step_statistics"]["rejected_steps"]
    assert np.array_equal(direct.data, forced.data)


def test_steps_land_on_the_corners_of_a_table_signal(tmp_path, oscillator, lag):
    corners = [0.25, 0.5, 0.55, 1.3]
    extra = f"""[inputs."lag.w"]
signal = "table"
time = [0.0, {", ".join(map(str, corners))}]
value = [0.0, 0.0, 0.5, -0.2, 0.1]
"""
    r = run_scenario(load(scenario(tmp_path, oscillator, lag, extra)))
    assert r.ok, r.message
    t = r["time"]  # no output_interval: every accepted step is recorded
    for c in corners:
        assert c in t, c
    # the ramp's corners are where the input's slope jumps; nowhere does a step straddle one
    assert not any(a < c < b for a, b in zip(t, t[1:]) for c in corners)
