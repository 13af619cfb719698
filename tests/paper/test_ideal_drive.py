"""The ideal-drive swap: the same linkage, the EMA replaced by the master's ideal velocity signal,
gives the kinematic result."""

import math

import numpy as np
import pytest

from flapcosim.linkage.geometry import make_geometry, shaft_angle_from_rod
from flapcosim.linkage.parameters import resolve
from flapcosim.paper.cases import case_path
from flapcosim.cosim.runner import run_file
from flapcosim.cosim.scenario_files import load


def test_the_swap_is_a_scenario_without_the_ema():
    sc = load(case_path("s54_ideal_drive_ideal"))
    assert set(sc.fmus) == {"linkage"} and not sc.connections
    assert sc.inputs["linkage.nut_velocity"]["signal"] == "sine"
    coupled = load(case_path("s54_ema_ideal"))
    # the same linkage: only the start velocity differs (the ideal sine drive starts at its peak speed)
    lp_ideal, lp_coupled = dict(sc.fmus["linkage"]["parameters"]), dict(coupled.fmus["linkage"]["parameters"])
    assert lp_ideal.pop("initial.rod_velocity") > 0 and lp_coupled.pop("initial.rod_velocity", 0.0) == 0.0
    assert lp_ideal == lp_coupled


def test_ideal_drive_gives_the_kinematic_result(project_fmu):
    project_fmu("Linkage")
    res = run_file(case_path("s54_ideal_drive_ideal"), stop_time=0.6)
    assert res.ok, res.message
    t = res["time"]
    s = res["linkage.rod_position"]
    # the rod follows the integral of the commanded velocity, 10 mm sin(2 pi 2 t): the master holds the
    # signal's midpoint value over each step (extrapolation 1), a midpoint rule, so to O(h^2); the drive
    # spring deflects by rod_force / 1e9 N/m < 0.2 um
    assert np.max(np.abs(s - 0.01 * np.sin(4 * math.pi * t))) < 3e-7
    # the shaft angle is the closed-form kinematics of that rod displacement
    params = load(case_path("s54_ideal_drive_ideal")).fmus["linkage"]["parameters"]
    g = make_geometry(resolve(params))
    theta = np.array([shaft_angle_from_rod(g, v) for v in s])
    assert np.max(np.abs(res["linkage.shaft_angle"] - theta)) < 1e-6
    # the angular-velocity peak of the ideal mechanism: 125.66 mm/s over the 114.4 mm arm (sheet 9.1)
    assert math.degrees(np.max(np.abs(res["linkage.shaft_speed"]))) == pytest.approx(62.94, rel=2e-3)
