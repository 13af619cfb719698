"""The two-mass oscillator (fmus/demo) as the master's tests use it: its instances and connections
as scenario text, and the error of a run against the exact solution."""

import math

import numpy as np

from flapcosim.demo.oscillator import monolithic

K = 4 * math.pi**2  # both springs: 1 Hz for a unit mass

# the coupling half and the three connections; append to a scenario's [fmus.mass] table
COUPLING = """[fmus.coupling]
fmu = "OscillatorCoupling"
[[connections]]
from = "mass.x"
to = "coupling.x1"
[[connections]]
from = "mass.v"
to = "coupling.v1"
[[connections]]
from = "coupling.force"
to = "mass.force"
"""
# the whole system, mass 1 starting at x0 = 1; append to a scenario's name and [experiment]
TWO_MASS = """[fmus.mass]
fmu = "OscillatorMass"
[fmus.mass.parameters]
x0 = 1.0
""" + COUPLING


def relative_error(r, kc=10.0, dc=0.5) -> float:
    """The largest error of both positions over the run, relative to the amplitude."""
    exact = monolithic(r["time"], [1, 0, 0, 0], 1, K, 0, 1, K, 0, kc, dc)
    err = max(np.max(np.abs(r["mass.x"] - exact[:, 0])), np.max(np.abs(r["coupling.x"] - exact[:, 2])))
    return err / np.max(np.abs(exact[:, [0, 2]]))
