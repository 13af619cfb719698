"""scenarios/ema/sine_*.toml reproduce the simulated EMA displacement of [A24] Table 4 within 3 %."""

from pathlib import Path

import numpy as np
import pytest

from flapcosim.cosim.runner import run_file

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "ema"
TABLE_4_MM = {1: 10.141, 2: 9.681, 4: 7.909}  # [A24] Table 4, simulation, no load


def amplitude_last_two_cycles(t, x, f):
    sel = t >= t[-1] - 2.0 / f - 1e-9
    return 0.5 * (x[sel].max() - x[sel].min())


@pytest.mark.parametrize("f", sorted(TABLE_4_MM))
def test_table_4_amplitude(f, project_fmu):
    project_fmu("EMA")
    res = run_file(SCENARIOS / f"sine_{f}hz.toml")
    assert res.ok, res.message
    t, x = res["time"], res["ema.nut_position"]
    assert t[-1] - t[0] >= 3.0 / f - 1e-9  # at least one settling cycle before the two measured
    amp_mm = amplitude_last_two_cycles(t, x, f) * 1e3
    assert amp_mm == pytest.approx(TABLE_4_MM[f], rel=0.03)
    assert np.isfinite(x).all()
