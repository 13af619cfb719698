"""Step control on the paper system (EMA.fmu + Linkage.fmu): short runs of the 2 Hz J1 case."""

import numpy as np
import pytest

from flapcosim.paper.monolithic import simulate
from flapcosim.paper.cases import case_path
from flapcosim.cosim.runner import run_file

CASE = "s54_ema_j1"
STOP = 0.05


@pytest.fixture(scope="module")
def reference():
    t, rec = simulate(case_path(CASE), stop_time=STOP)
    return t, rec["linkage.shaft_angle"]


def waveform_error(r, reference):
    t_ref, theta_ref = reference
    idx = np.rint(r["time"] / 1e-4).astype(int)
    assert np.max(np.abs(t_ref[idx] - r["time"])) < 1e-9
    return np.max(np.abs(r["linkage.shaft_angle"] - theta_ref[idx])) / np.max(np.abs(theta_ref))


def test_an_adaptive_run_of_a_short_paper_case_against_the_monolithic_reference(reference):
    over = [("experiment.step_control", "adaptive"), ("experiment.tolerance", 1e-3),
            ("experiment.output_interval", 5e-4)]
    r = run_file(case_path(CASE), overrides=over, stop_time=STOP)
    assert r.ok, r.message
    assert waveform_error(r, reference) < 0.005  # the co-simulation target (cosim_error.TARGETS)
    st = r.info["step_statistics"]
    assert st["smallest_step"] < st["largest_step"] / 2 and st["accepted_steps"] > 50
    # rolled back every 3rd step: the same trajectory, bit for bit, through both FMUs' state handling
    forced = run_file(case_path(CASE), overrides=over, stop_time=STOP, reject_every=3)
    assert forced.ok and np.array_equal(forced.data, r.data)
    assert forced.info["step_statistics"]["accepted_steps"] == st["accepted_steps"]


def test_iterative_jacobi_is_stable_at_1ms_where_explicit_jacobi_fails(reference):
    over = [("experiment.algorithm", "jacobi"), ("experiment.output_interval", 1e-3)]
    explicit = run_file(case_path(CASE), overrides=over, stop_time=STOP, step=1e-3)
    assert not explicit.ok and "Discard" in explicit.message
    iterated = run_file(case_path(CASE), overrides=over + [("experiment.iterations", 10)], stop_time=STOP, step=1e-3)
    assert iterated.ok, iterated.message
    assert iterated.info["step_statistics"]["unconverged_steps"] == 0
    assert waveform_error(iterated, reference) < 0.05
