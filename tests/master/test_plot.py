"""`flapcosim plot` and `flapcosim run --plot`: the files they write, and bad variables."""

import json
import subprocess
import sys

import pytest

from flapcosim.cli import main
from two_mass_helpers import COUPLING

SCENARIO = """
name = "{name}"
[experiment]
stop = 0.5
step = 1e-3
[fmus.mass]
fmu = "OscillatorMass"
parameters = {{ x0 = {x0} }}
""" + COUPLING


@pytest.fixture(scope="module")
def runs(tmp_path_factory, oscillator):
    d = tmp_path_factory.mktemp("plot")
    out = {}
    for name, x0 in (("before", 1.0), ("after", 0.8)):
        (d / f"{name}.toml").write_text(SCENARIO.format(name=name, x0=x0))
        out[name] = d / name
        args = ["run", str(d / f"{name}.toml"), "--out", str(out[name]), "--quiet"]
        assert main(args + (["--plot"] if name == "before" else [])) == 0
    return out


def is_png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_plot_writes_dir_plot_png_and_run_json_has_units(runs):
    assert is_png(runs["before"] / "plot.png") and (runs["before"] / "plot.png").stat().st_size > 10_000
    units = json.loads((runs["before"] / "run.json").read_text())["units"]
    assert units == {"mass.x": "m", "mass.v": "m/s", "coupling.force": "N", "coupling.x": "m", "coupling.v": "m/s"}


def test_plot_writes_the_file_it_prints(runs, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["plot", str(runs["after"])]) == 0  # no display: DIR/plot.png
    assert capsys.readouterr().out.strip() == str(runs["after"] / "plot.png") and is_png(runs["after"] / "plot.png")
    for suffix, magic in ((".svg", b"<?xml"), (".pdf", b"%PDF")):
        out = tmp_path / f"cmp{suffix}"
        assert main(["plot", str(runs["before"]), "mass.x", "coupling.force", "--out", str(out),
                     "--against", str(runs["after"])]) == 0
        assert capsys.readouterr().out.strip() == str(out) and out.read_bytes().startswith(magic)
    svg = (tmp_path / "cmp.svg").read_text()
    assert "before against after" in svg and "x (after)" in svg and "[N]" in svg


@pytest.mark.parametrize("args, fragment", [
    (["mass.xx"], "no variable 'mass.xx' (did you mean 'mass.x'"),
    (["--out", "plot.jpg"], "expected a file name ending in .png, .svg, .pdf"),
])
def test_bad_plot_requests_are_exit_2(runs, capsys, args, fragment):
    assert main(["plot", str(runs["before"]), *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_an_against_folder_without_results_is_exit_2(runs, tmp_path, capsys):
    assert main(["plot", str(runs["before"]), "--against", str(tmp_path)]) == 2
    assert f"{tmp_path}: no timeseries.csv" in capsys.readouterr().err


def test_matplotlib_is_imported_only_for_a_plot():
    code = "import sys, flapcosim.cli as c; c.build_parser(); print('matplotlib' in sys.modules)"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.stdout.strip() == "False", p.stderr


def test_dotted_instance_names_are_grouped_by_instance(runs, tmp_path, capsys):
    # an SSP package's flattened instances are named Sub.Element: the variable is what follows
    text = SCENARIO.format(name="nested", x0=1.0).replace("fmus.mass", 'fmus."Plant.mass"').replace(
        '"mass.', '"Plant.mass.')
    (tmp_path / "nested.toml").write_text(text)
    assert main(["run", str(tmp_path / "nested.toml"), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    assert main(["plot", str(tmp_path / "run"), "Plant.mass.x", "Plant.mass.v", "--out", str(tmp_path / "p.svg")]) == 0
    svg = (tmp_path / "p.svg").read_text()
    assert "<!-- Plant.mass -->" in svg and "<!-- x -->" in svg and "<!-- [m/s] -->" in svg
