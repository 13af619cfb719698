"""The coupling error of the master against the exact solution of the monolithic ODE.

Both halves of the oscillator integrate exactly for held inputs, so all error
left is the co-simulation's: order 1 in h with hold, order 2 with linear
extrapolation to the step's midpoint, for Jacobi and Gauss-Seidel.
"""

import math

import pytest

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load
from two_mass_helpers import TWO_MASS, relative_error as error_of

SYSTEM = """
name = "two_mass"
[experiment]
stop = 2.0
step = 1e-3
algorithm = "{algorithm}"
extrapolation = {extrapolation}
output_interval = 0.02
""" + TWO_MASS


def relative_error(path, step):
    r = run_scenario(load(path, [("experiment.step", step)]))
    assert r.ok, r.message
    return error_of(r)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("extrapolation, order", [(0, 1), (1, 2)])
def test_error_falls_with_the_step_at_the_expected_order(tmp_path, oscillator, algorithm, extrapolation, order):
    path = tmp_path / "s.toml"
    path.write_text(SYSTEM.format(algorithm=algorithm, extrapolation=extrapolation))
    steps = [4e-3, 2e-3, 1e-3]
    errs = [relative_error(path, h) for h in steps]
    observed = [math.log2(a / b) for a, b in zip(errs, errs[1:])]
    assert all(abs(o - order) < 0.1 for o in observed), (errs, observed)


def test_jacobi_with_extrapolation_is_within_1e_3_at_1ms(tmp_path, oscillator):
    path = tmp_path / "s.toml"
    path.write_text(SYSTEM.format(algorithm="jacobi", extrapolation=1))
    assert relative_error(path, 1e-3) < 1e-3


def test_initial_exchange_hands_outputs_to_inputs_before_the_first_step(tmp_path, oscillator):
    # the coupling force at t0 is computed from mass 1's initial position: -kc * x0
    path = tmp_path / "s.toml"
    path.write_text(SYSTEM.format(algorithm="jacobi", extrapolation=0))
    r = run_scenario(load(path, [("experiment.stop", 0.02)]))
    assert r["coupling.force"][0] == pytest.approx(-10.0)
