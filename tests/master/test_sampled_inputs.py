"""Inputs a slave samples at the step's start (`sampled_inputs`) keep the value of that instant
when the master extrapolates.

The EMA alone (scenarios/ema/sine_2hz.toml) has three inputs: its position command (a master sine),
its position feedback (its own nut position) and a constant rod force.  Its digital controller
samples the first two at each step's start, the constant is the same at any instant.  Declared
sampled (by the FMU's annotation, or by the scenario), extrapolation must therefore give exactly the
zero-order-hold run; undeclared (`sampled_inputs = []`), the controller sees the command h/2 early
and the response leads.
"""

import numpy as np

from flapcosim.cosim.runner import run_file
from flapcosim.paper.cases import scenario_dir

SINE = scenario_dir().parent / "ema" / "sine_2hz.toml"
STOP = 0.3


def _run(tmp_path, name, extrapolation, sampled=None):
    p = tmp_path / f"{name}.toml"
    text = f'extends = "{SINE.as_posix()}"\nname = "{name}"\n[experiment]\nextrapolation = {extrapolation}\n'
    if sampled is not None:  # else the FMU's own declaration
        text += f"[fmus.ema]\nsampled_inputs = {sampled!r}\n".replace("'", '"')
    p.write_text(text)
    res = run_file(p, stop_time=STOP)
    assert res.ok, res.message
    return res["ema.nut_position"]


def test_declared_sampled_inputs_are_handed_the_step_start_value(tmp_path, project_fmu):
    project_fmu("EMA")
    hold = _run(tmp_path, "hold", 0, [])
    declared = _run(tmp_path, "declared", 1, ["position_command", "rod_position"])
    annotated = _run(tmp_path, "annotated", 1)  # EMA.fmu declares the same two
    undeclared = _run(tmp_path, "undeclared", 1, [])
    assert np.array_equal(declared, hold)
    assert np.array_equal(annotated, hold)
    # undeclared, the sampled command is the one of t + h/2: the nut runs ahead by about
    # h/2 * its speed (3.8 um over these 0.3 s at h = 1e-4 s)
    lead = np.max(np.abs(undeclared - hold))
    assert 2e-6 < lead < 2e-5
