"""Connection transformations of a scenario: `factor`/`offset` on Real connections reach the FMU."""

import math

import numpy as np

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load


def test_the_input_gets_factor_times_the_output_plus_offset(tmp_path, lag_fmu, oscillator):
    path = tmp_path / "scaled.toml"
    path.write_text(f"""
[experiment]
stop = 1.0
step = 1e-3
algorithm = "jacobi"
[fmus.mass]
fmu = "{oscillator['mass']}"
[fmus.lag]
fmu = "{lag_fmu}"
[fmus.lag.parameters]
T = 0.05
[[connections]]
from = "mass.x"
to = "lag.u"
factor = 2.0
offset = 0.5
[outputs]
variables = ["mass.x", "lag.u", "lag.y"]
""")
    r = run_scenario(load(path))
    assert r.ok, r.message
    x, u, y = r["mass.x"], r["lag.u"], r["lag.y"]
    assert np.array_equal(u, 2.0 * x + 0.5)
    # what the lag integrated is the transformed value, held over each step (its exact step)
    decay = math.exp(-1e-3 / 0.05)
    assert np.max(np.abs(y[1:] - (u[:-1] + (y[:-1] - u[:-1]) * decay))) < 1e-12
    assert y.max() > 2.0  # 2 x0 + 0.5 = 2.5 at the start: the offset and factor are there
