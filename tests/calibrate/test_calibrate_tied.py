"""A tied parameter: one physical quantity that two FMUs each carry (the paper's EMA body mass is in
the linkage's `ema.housing_mass` and the EMA's `anchorage.housing_mass`) is one free value set on
both keys, fitted, reported and written to calibrated.toml on both."""

import json
import tomllib

import pytest

from calib_helpers import calibration, flapcosim, measured

# the truth has kc = k: one value, two FMUs
TRUTH = {"coupling.kc": 25.0, "mass.k": 25.0}
TIED = """
[free."coupling.kc"]
low = 5.0
high = 50.0
scale = "log"
start = 10.0
tied = ["mass.k"]
"""


def test_a_tied_parameter_is_fitted_on_both_keys(tmp_path):
    measured(tmp_path, truth=TRUTH)
    cal = calibration(tmp_path, TIED, budget=14)
    r = flapcosim("calibrate", cal, "--out", tmp_path / "out", "--workers", "2")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "calibration.json").read_text())
    assert list(s["parameters"]) == ["coupling.kc"]
    p = s["parameters"]["coupling.kc"]
    assert p["identifiable"] and abs(p["value"] - 25.0) <= 3 * p["std_error"], p
    # had the tie not reached mass.k (its default stays), no value of kc alone would fit the data
    assert s["targets"][0]["after"] < 0.02, s["targets"][0]
    calibrated = tomllib.loads((tmp_path / "out" / "calibrated.toml").read_text())
    assert calibrated["fmus"]["coupling"]["parameters"]["kc"] == p["value"]
    assert calibrated["fmus"]["mass"]["parameters"]["k"] == p["value"]
    assert s["reproduced"] is True


BAD = {
    "tied to a non-parameter": ('[free."coupling.kc"]\nlow = 5.0\nhigh = 50.0\ntied = ["mass.x"]\n',
                                "free.\"coupling.kc\".tied (mass.x): mass.x is not a Real parameter"),
    "tied to an unknown variable": ('[free."coupling.kc"]\nlow = 5.0\nhigh = 50.0\ntied = ["mass.kk"]\n',
                                    "free.\"coupling.kc\".tied (mass.kk): instance 'mass' of two_mass_short.toml"
                                    " has no variable 'kk'"),
    "tied to a free parameter": ('[free."coupling.kc"]\nlow = 5.0\nhigh = 50.0\ntied = ["mass.k"]\n'
                                 '[free."mass.k"]\nlow = 10.0\nhigh = 60.0\n',
                                 "'mass.k' is already set by free.\"coupling.kc\""),
    "tied not a list": ('[free."coupling.kc"]\nlow = 5.0\nhigh = 50.0\ntied = "mass.k"\n',
                        "free.\"coupling.kc\".tied: expected a list"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_tie_is_one_line_naming_the_key(tmp_path, case):
    free, expected = BAD[case]
    measured(tmp_path)
    cal = calibration(tmp_path, free, budget=5)
    r = flapcosim("calibrate", cal, "--out", tmp_path / "out")
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(cal) in lines[0] and expected in lines[0], r.stderr
