"""Adaptive steps and fixed-point iteration on the two-mass oscillator, against its exact solution.

Both halves integrate exactly for held inputs, so every error left is the coupling's.
"""

import math

import numpy as np
import pytest

from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario_files import load
from two_mass_helpers import TWO_MASS, relative_error

SYSTEM = """
name = "two_mass"
[experiment]
stop = 2.0
step = 1e-3
algorithm = "jacobi"
extrapolation = 1
output_interval = 0.02
step_control = "adaptive"
""" + TWO_MASS


@pytest.fixture
def path(tmp_path, oscillator):
    p = tmp_path / "s.toml"
    p.write_text(SYSTEM)
    return p


def run(path, **keys):
    r = run_scenario(load(path, [(f"experiment.{k}", v) for k, v in keys.items() if k not in ("kc", "dc")]
                          + [(f"coupling.{k}", v) for k, v in keys.items() if k in ("kc", "dc")]))
    assert r.ok, r.message
    return r


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_extrapolating_error_follows_the_tolerance_and_steps_grow_as_its_square_root(path, algorithm):
    tols = [1e-3, 1e-4, 3e-5]
    runs = [run(path, algorithm=algorithm, tolerance=tol) for tol in tols]
    errs = [relative_error(r) for r in runs]
    steps = [r.info["step_statistics"]["accepted_steps"] for r in runs]
    assert all(a > b for a, b in zip(errs, errs[1:])), errs  # monotone
    assert all(0.2 < e / tol < 2.0 for e, tol in zip(errs, tols)), errs  # within a small factor
    # steps ~ tol^(-1/2): second order
    orders = [math.log(nb / na) / math.log(ta / tb) for na, nb, ta, tb in zip(steps, steps[1:], tols, tols[1:])]
    assert all(0.35 < o < 0.65 for o in orders), (steps, orders)


def test_holding_error_follows_the_tolerance_and_steps_grow_as_its_inverse(path):
    tols = [1e-2, 3e-3]
    runs = [run(path, extrapolation=0, tolerance=tol, stop=1.0) for tol in tols]
    errs = [relative_error(r) for r in runs]
    assert errs[0] > errs[1]
    assert all(0.2 < e / tol < 2.0 for e, tol in zip(errs, tols)), errs
    steps = [r.info["step_statistics"]["accepted_steps"] for r in runs]
    order = math.log(steps[1] / steps[0]) / math.log(tols[0] / tols[1])  # first order
    assert 0.85 < order < 1.15, steps


@pytest.mark.parametrize("algorithm, extrapolation", [("jacobi", 1), ("gauss-seidel", 0)])
def test_a_rejected_and_restored_step_leaves_no_trace(path, algorithm, extrapolation):
    # every 3rd step is first tried at twice its length, rejected and rolled back, then taken:
    # the accepted trajectory must be the same, bit for bit, as the run that took those steps directly
    keys = dict(algorithm=algorithm, extrapolation=extrapolation, tolerance=1e-3 if extrapolation else 1e-2,
                stop=0.5)
    direct = run(path, **keys)
    sc = load(path, [(f"experiment.{k}", v) for k, v in keys.items()])
    forced = run_scenario(sc, reject_every=3)
    assert forced.ok, forced.message
    a, b = direct.info["step_statistics"], forced.info["step_statistics"]
    assert b["accepted_steps"] == a["accepted_steps"] > 30
    assert b["rejected_steps"] >= a["rejected_steps"] + a["accepted_steps"] // 3
    assert np.array_equal(direct.data, forced.data)


def test_adaptive_with_iterations_is_within_the_tolerance(path):
    r = run(path, tolerance=1e-4, iterations=5)
    st = r.info["step_statistics"]
    assert st["iterations"] >= 2 * (st["accepted_steps"] + st["rejected_steps"])  # every step iterated
    # the estimate is the explicit predictor's defect: the converged steps are more accurate than that
    assert relative_error(r) < 1e-4


# a stiff coupling spring: the fast mode (about 23 Hz, damping ratio 0.14) at h = 10 ms, a quarter
# of its period
STIFF = [("experiment.step_control", "fixed"), ("coupling.kc", 1e4), ("coupling.dc", 20.0)]


def stiff(path, h, algorithm="jacobi", iterations=1):
    return run_scenario(load(path, STIFF + [("experiment.step", h), ("experiment.algorithm", algorithm),
                                            ("experiment.iterations", iterations)]))


def test_iterations_keep_a_stiff_coupling_stable_where_explicit_jacobi_diverges(path):
    explicit = stiff(path, 0.01)
    assert not explicit.ok or relative_error(explicit, 1e4, 20.0) > 100
    iterated = [stiff(path, h, iterations=20) for h in (0.01, 0.005)]
    assert all(r.ok and r.info["step_statistics"]["unconverged_steps"] == 0 for r in iterated)
    errs = [relative_error(r, 1e4, 20.0) for r in iterated]
    assert errs[0] < 0.4 and errs[1] < errs[0] / 3, errs  # bounded, and converging with the step
    gs = stiff(path, 0.01, "gauss-seidel", iterations=20)
    assert gs.ok and relative_error(gs, 1e4, 20.0) < 0.4
