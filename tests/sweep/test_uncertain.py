"""[uncertain] sections: reproducible samples, the distributions, sweep points, bad input (exit 2)."""

import csv

import numpy as np
import pytest
from scipy import stats

from flapcosim.cli import main
from flapcosim.cosim.errors import InputError
from flapcosim.sweeps.file import load_sweep
from flapcosim.sweeps.uncertain import parse

from sweep_helpers import ROOT, flapcosim

UNCERTAIN = """
extends = "{root}/scenarios/demo/two_mass.toml"
name = "demo_uncertain"
[experiment]
stop = 1.0
[fmus.coupling.parameters]
kc = 20.0
{body}
[sweep.metrics]
x1_amplitude = "amplitude(mass.x)"
"""

GOOD = """
[uncertain]
samples = 8
seed = 5
[uncertain."coupling.kc"]
distribution = "relative"
fraction = 0.1
[uncertain."mass.x0"]
distribution = "uniform"
low = 0.5
high = 1.5
"""


def _file(tmp_path, body, name="u.toml"):
    p = tmp_path / name
    p.write_text(UNCERTAIN.format(root=ROOT.as_posix(), body=body))
    return p


def test_members_are_points_reproducible_from_the_seed(tmp_path, demo_fmus):
    sw = load_sweep(_file(tmp_path, GOOD))
    assert [p.id for p in sw.points] == [f"p{i:03d}" for i in range(8)]
    assert sw.keys == ["coupling.kc", "mass.x0"]
    kc = np.array([p.params["coupling.kc"] for p in sw.points])
    x0 = np.array([p.params["mass.x0"] for p in sw.points])
    # relative: around the scenario's 20.0; Latin hypercube: one member in each eighth of each range
    assert sorted(np.floor((kc - 18.0) / 0.5).astype(int)) == list(range(8))
    assert sorted(np.floor((x0 - 0.5) / 0.125).astype(int)) == list(range(8))
    assert sw.points[3].data["fmus"]["coupling"]["parameters"]["kc"] == kc[3]
    again = load_sweep(_file(tmp_path, GOOD, "again.toml"))
    assert [p.params for p in again.points] == [p.params for p in sw.points]
    other = load_sweep(_file(tmp_path, GOOD.replace("seed = 5", "seed = 6"), "other.toml"))
    assert [p.params for p in other.points] != [p.params for p in sw.points]


def test_uncertain_times_a_grid(tmp_path, demo_fmus):
    body = GOOD.replace("samples = 8", "samples = 3") + '[sweep.parameters]\n"experiment.stop" = [0.5, 1.0]\n'
    sw = load_sweep(_file(tmp_path, body))
    assert len(sw.points) == 6
    assert [p.params["experiment.stop"] for p in sw.points] == [0.5] * 3 + [1.0] * 3
    # the same three members at each grid point
    assert [p.params["mass.x0"] for p in sw.points[:3]] == [p.params["mass.x0"] for p in sw.points[3:]]


def test_distributions_follow_their_laws():
    unc = parse({"samples": 4000, "seed": 1, "method": "sobol",
                 "a.n": {"distribution": "normal", "mean": 2.0, "std": 0.5},
                 "a.l": {"distribution": "lognormal", "median": 3.0, "sigma": 0.2},
                 "a.r": {"distribution": "lognormal", "sigma": 0.2}}, "f.toml")
    rows = [unc.values(r, {"fmus": {"a": {"parameters": {"r": 7.0}}}}, None) for r in unc.unit()]
    n = np.array([r["a.n"] for r in rows])
    lg = np.array([r["a.l"] for r in rows])
    assert stats.kstest(n, "norm", args=(2.0, 0.5)).pvalue > 0.05
    assert stats.kstest(np.log(lg), "norm", args=(np.log(3.0), 0.2)).pvalue > 0.05
    assert np.median([r["a.r"] for r in rows]) == pytest.approx(7.0, rel=0.01)  # around the scenario's value


def test_the_run_writes_the_sampled_values(tmp_path, demo_fmus):
    r = flapcosim("sweep", _file(tmp_path, GOOD.replace("samples = 8", "samples = 2")), "--workers", "1",
                  "--out", tmp_path / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(tmp_path / "out" / "summary.csv")))
    assert [row["status"] for row in rows] == ["ok", "ok"]
    assert float(rows[1]["mass.x0"]) == load_sweep(_file(tmp_path, GOOD.replace("samples = 8", "samples = 2"),
                                                        "b.toml")).points[1].params["mass.x0"]


@pytest.mark.parametrize("body, message", [
    ('[uncertain."coupling.kc"]\ndistribution = "gamma"\n', "uncertain.\"coupling.kc\".distribution: unknown distribution 'gamma'"),
    ('[uncertain."coupling.kc"]\ndistribution = "uniform"\nlow = 2.0\nhigh = 1.0\n', "uncertain.\"coupling.kc\": low (2) must be below high (1)"),
    ('[uncertain."coupling.kc"]\ndistribution = "normal"\nmean = 1.0\n', "uncertain.\"coupling.kc\".std: missing"),
    ('[uncertain."coupling.kc"]\ndistribution = "relative"\nfraction = 0.1\nwidth = 2\n', "uncertain.\"coupling.kc\".width: unknown field"),
    ('[uncertain."coupling.kc"]\ndistribution = "relative"\nfraction = 1.5\n', "fraction must be in (0, 1)"),
    ('[uncertain."coupling.nope"]\ndistribution = "relative"\nfraction = 0.1\n', "uncertain.\"coupling.nope\": instance 'coupling' has no variable 'nope'"),
    ('[uncertain."ghost.kc"]\ndistribution = "relative"\nfraction = 0.1\n', "uncertain.\"ghost.kc\": override 'ghost.kc': no instance 'ghost'"),
    ('[uncertain]\nseed = -1\n[uncertain."coupling.kc"]\ndistribution = "relative"\nfraction = 0.1\n', "uncertain.seed: expected a non-negative integer"),
    ('[uncertain]\nmethod = "halton"\n[uncertain."coupling.kc"]\ndistribution = "relative"\nfraction = 0.1\n', "uncertain.method: unknown method 'halton'"),
])
def test_bad_uncertain_input_is_exit_2_naming_the_key(tmp_path, demo_fmus, capsys, body, message):
    path = _file(tmp_path, body)
    assert main(["sweep", str(path), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err
    assert "Traceback" not in err


def test_parse_names_every_problem():
    with pytest.raises(InputError) as e:
        parse({"a.x": {"distribution": "normal", "mean": "big", "std": -1.0}}, "f.toml")
    assert any("uncertain.\"a.x\".mean: expected a finite number" in p for p in e.value.problems)
