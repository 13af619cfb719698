"""`flapcosim duty`: the cycle-averaged heating against a direct simulation of the same duty (with heat
capacities shrunk so that the direct run is short), the energy per cycle, bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flapcosim.cosim.overrides import apply_override
from flapcosim.cosim.runner import run_scenario
from flapcosim.cosim.scenario import check
from flapcosim.cosim.scenario_files import load_raw

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "ema" / "sine_2hz.toml"  # the EMA alone, 10 mm at 2 Hz

# an exaggerated duty: capacities / 40 and a housing 5x worse cooled, so that 40 s of cycling heat the
# winding by tens of kelvin (R +10 %) and the magnets more (the PRSM friction heats the rotor)
HOT = {"ema.thermal.capacity.winding": 30.0, "ema.thermal.capacity.stator": 112.5,
       "ema.thermal.capacity.rotor": 87.5, "ema.thermal.capacity.housing": 175.0,
       "ema.thermal.resistance.housing_ambient": 0.4}
LOAD = 6000.0  # N of rod force, compression
DURATION = 40.0


def _duty_file(tmp_path, body: str) -> Path:
    f = tmp_path / "duty.toml"
    f.write_text(body)
    return f


def _toml_parameters() -> str:
    lines = [f'"{k}" = {v!r}' for k, v in HOT.items()]
    lines.append(f"'inputs.\"ema.rod_force\".value' = {LOAD!r}")
    return "\n".join(lines)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flapcosim", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT)


def test_cycle_averaged_heating_matches_a_direct_simulation(tmp_path):
    f = _duty_file(tmp_path, f"""
name = "hot_test"
[heating]
scenario = "{SCENARIO}"
duration = {DURATION}
warmup = 1
max_step = 2.0
[parameters]
{_toml_parameters()}
""")
    out = tmp_path / "out"
    r = _cli("duty", f, "--out", out, "--no-figures", "--quiet")
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "duty.json").read_text())
    assert res["status"] == "ok"
    ups = res["heating"]["updates"]
    assert ups[0]["time"] == 0.0 and ups[-1]["time"] == pytest.approx(DURATION)
    # the full model ran fewer cycles than the duty has (a short duty: the 30-minute one saves ~50x)
    assert res["heating"]["simulated_cycles"] < DURATION / 0.5

    data = load_raw(SCENARIO)
    for k, v in list(HOT.items()) + [('inputs."ema.rod_force".value', LOAD), ("experiment.output_interval", 0.5),
                                     ("experiment.stop", DURATION)]:
        apply_override(data, k, v)
    data["outputs"]["variables"] += ["ema.temperature.winding", "ema.temperature.magnet", "ema.temperature.housing"]
    direct = run_scenario(check(data, SCENARIO))
    assert direct.status == "ok"
    t = direct["time"]
    assert t[-1] == pytest.approx(DURATION)
    for node, key in (("winding", "ema.temperature.winding"), ("rotor", "ema.temperature.magnet"),
                      ("housing", "ema.temperature.housing")):
        t_direct = np.interp([u["time"] for u in ups], t, direct[key])
        err = np.abs(np.array([u[f"temperature.{node}"] for u in ups]) - t_direct)
        assert err.max() <= 2.0, (node, err)
    rise_w = direct["ema.temperature.winding"][-1] - direct["ema.temperature.winding"][0]
    rise_m = direct["ema.temperature.magnet"][-1] - direct["ema.temperature.magnet"][0]
    assert rise_w > 15.0 and rise_m > 15.0  # a real duty: the error bound is not trivially met
    # the curve between updates
    curve = np.loadtxt(out / "temperatures.csv", delimiter=",", skiprows=1)
    assert curve[0, 0] == 0.0 and np.all(np.diff(curve[:, 0]) > 0)
    assert np.max(np.abs(np.interp(curve[:, 0], t, direct["ema.temperature.winding"]) - curve[:, 1])) <= 2.0


def test_energy_per_cycle_balances(tmp_path):
    f = _duty_file(tmp_path, f"""
name = "energy_test"
[energy]
scenarios = ["{SCENARIO}"]
warmup = 1
[parameters]
'inputs."ema.rod_force".value' = {LOAD!r}
""")
    out = tmp_path / "out"
    r = _cli("duty", f, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "duty.json").read_text())
    (row,) = res["energy"]
    e = row["energy"]
    assert row["period"] == 0.5
    # the cycle's balance: input = load work + losses + change of the stored energy
    out_sum = sum(e[k] for k in ("mechanical", "copper", "iron", "inverter", "friction", "damping", "stored"))
    assert out_sum == pytest.approx(e["electrical"], rel=1e-6)
    assert all(e[k] > 0 for k in ("copper", "iron", "inverter", "friction"))
    assert (out / "energy_per_cycle.md").read_text().count("|") > 10
    assert (out / "figures" / "energy_per_cycle.png").stat().st_size > 1000


@pytest.mark.parametrize("body, message", [
    ("name = 'x'\n", "nothing to do"),
    ("[heating]\nscenario = 'nope.toml'\nduration = 10.0\n", "no scenario file"),
    (f"[heating]\nscenario = '{SCENARIO}'\nduration = -1.0\n", "heating].duration: expected a positive number"),
    (f"[heating]\nscenario = '{SCENARIO}'\nduration = 1.0\nspeed = 3\n", "unknown key(s) speed"),
    (f"[energy]\nscenarios = ['{SCENARIO}']\n[parameters]\n'ema.losses.iron' = 0.5\n", "losses.iron"),
])
def test_bad_duty_files_are_one_line_errors(tmp_path, body, message):
    f = _duty_file(tmp_path, body)
    r = _cli("duty", f, "--out", tmp_path / "out", "--quiet", "--no-figures")
    assert r.returncode == 2, r.stderr
    assert message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
