"""coupling_acceleration: Aitken relaxation and IQN-ILS of fixed-point iteration, on real FMUs.

The demo's stiff spring against its exact solution (where plain iteration diverges), the key's
bad values, and the paper system (EMA.fmu + Linkage.fmu) where plain iteration Discards.
"""

import json

import numpy as np
import pytest

from flapcosim.cli import main
from flapcosim.paper.monolithic import simulate
from flapcosim.paper.cases import case_path
from flapcosim.cosim.runner import run_file, run_scenario
from flapcosim.cosim.scenario_files import load
from two_mass_helpers import TWO_MASS
from two_mass_helpers import relative_error as two_mass_error

KC, DC = 1e5, 63.0  # a 71 Hz coupling mode (damping ratio 0.14) at h = 10 ms: ω h = 4.5
SYSTEM = """
name = "two_mass"
[experiment]
stop = 2.0
step = 0.01
algorithm = "jacobi"
extrapolation = 1
output_interval = 0.02
iterations = 50
""" + TWO_MASS + f"""[fmus.coupling.parameters]
kc = {KC!r}
dc = {DC!r}
"""


@pytest.fixture
def path(tmp_path, oscillator):
    p = tmp_path / "s.toml"
    p.write_text(SYSTEM)
    return p


def run(path, **keys):
    return run_scenario(load(path, [(f"experiment.{k}", v) for k, v in keys.items()]))


def relative_error(r):
    return two_mass_error(r, KC, DC)


@pytest.mark.parametrize("value, fragment", [('"aitkin"', "'aitken'"), ("1", "expected 'none', 'aitken', 'iqn-ils'")])
def test_a_bad_acceleration_exits_2_naming_the_key(tmp_path, capsys, oscillator, value, fragment):
    p = tmp_path / "bad.toml"
    p.write_text(SYSTEM.replace("iterations = 50", f"iterations = 50\ncoupling_acceleration = {value}"))
    code = main(["run", str(p), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert str(p) in err and "experiment.coupling_acceleration" in err and fragment in err, err
    assert not (tmp_path / "out").exists()


def test_an_acceleration_without_iterations_exits_2(tmp_path, capsys, oscillator):
    p = tmp_path / "one.toml"
    p.write_text(SYSTEM.replace("iterations = 50", 'coupling_acceleration = "aitken"'))
    code = main(["check", str(p)])
    err = capsys.readouterr().err
    assert code == 2 and "experiment.coupling_acceleration" in err and "experiment.iterations > 1" in err, err


def test_accelerated_iteration_converges_on_a_stiff_spring_where_plain_iteration_diverges(path, tmp_path, capsys):
    plain = run(path)
    # the loop gain exceeds 1: the passes grow, every step is kept unconverged and the run blows up
    assert not plain.ok or relative_error(plain) > 100
    assert plain.info["step_statistics"]["unconverged_steps"] > 0
    errors = {}
    for acc in ("aitken", "iqn-ils"):
        for alg in ("jacobi", "gauss-seidel"):
            r = run(path, coupling_acceleration=acc, algorithm=alg)
            assert r.ok, r.message
            st = r.info["step_statistics"]
            assert st["unconverged_steps"] == 0 and st["iterations"] < 6 * st["accepted_steps"], st
            errors[acc, alg] = relative_error(r)
    # one fixed point, whichever way it is reached: the implicit (trapezoidal) coupling, bounded
    assert max(errors.values()) < 1.2 and max(errors.values()) - min(errors.values()) < 1e-3, errors
    # and converging as the step comes to resolve the mode (ω h = 0.45 at 1 ms)
    fine = run(path, coupling_acceleration="iqn-ils", step=0.001)
    assert fine.ok and relative_error(fine) < 0.15, relative_error(fine)
    # the key reaches run.json's resolved scenario
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet",
                 "--set", 'experiment.coupling_acceleration="aitken"', "--set", "experiment.stop=0.1"])
    assert code == 0, capsys.readouterr().err
    meta = json.loads((tmp_path / "out" / "run.json").read_text())
    assert meta["scenario"]["experiment"]["coupling_acceleration"] == "aitken"


def test_none_is_plain_iteration_and_an_accelerator_changes_only_the_way_to_the_fixed_point(path):
    keys = dict(step=0.002, stop=0.5)  # where plain iteration converges
    plain = run(path, **keys)
    none = run(path, coupling_acceleration="none", **keys)
    assert plain.ok and np.array_equal(plain.data, none.data)
    assert plain.info["step_statistics"] == none.info["step_statistics"]
    iqn = run(path, coupling_acceleration="iqn-ils", **keys)
    assert iqn.ok and not np.array_equal(iqn.data, plain.data)
    assert iqn.info["step_statistics"]["iterations"] < plain.info["step_statistics"]["iterations"]
    # the same fixed point, to within the coupling tolerance's effect
    assert abs(relative_error(iqn) - relative_error(plain)) < 1e-3


CASE = "s54_ema_ideal"  # no clearance: the fully engaged drive spring
STOP = 0.06


def test_iqn_ils_keeps_iterative_jacobi_stable_on_the_paper_system_where_plain_iteration_discards():
    t, rec = simulate(case_path(CASE), stop_time=STOP)
    over = [("experiment.algorithm", "jacobi"), ("experiment.extrapolation", 1), ("experiment.iterations", 20),
            ("experiment.output_interval", 5e-4)]
    plain = run_file(case_path(CASE), overrides=over, stop_time=STOP, step=2.5e-4)
    assert not plain.ok and "Discard" in plain.message
    acc = run_file(case_path(CASE), overrides=over + [("experiment.coupling_acceleration", "iqn-ils")],
                   stop_time=STOP, step=2.5e-4)
    assert acc.ok, acc.message
    st = acc.info["step_statistics"]
    assert st["unconverged_steps"] == 0 and st["iterations"] < 4 * st["accepted_steps"], st
    idx = np.rint(acc["time"] / 1e-4).astype(int)
    theta_ref = rec["linkage.shaft_angle"][idx]
    assert np.max(np.abs(acc["linkage.shaft_angle"] - theta_ref)) / np.max(np.abs(theta_ref)) < 0.005
