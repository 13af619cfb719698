"""`flapcosim compare`: the CI reference sweep against its stored reference, JUnit XML, failures."""

import json
from xml.etree import ElementTree as ET

import pytest

from sweep_helpers import REFERENCE, SCENARIOS, flapcosim

REF = REFERENCE / "ci_reference.json"


@pytest.fixture(scope="module")
def ci_sweep(tmp_path_factory, demo_fmus):
    """The short reference sweep CI runs (scenarios/sweeps/ci_reference.toml)."""
    out = tmp_path_factory.mktemp("ci") / "out"
    proc = flapcosim("sweep", SCENARIOS / "sweeps" / "ci_reference.toml", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def _junit(path):
    root = ET.parse(path).getroot()
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    return root, suite, cases


def test_the_ci_reference_sweep_matches_its_stored_reference(ci_sweep, tmp_path):
    proc = flapcosim("compare", ci_sweep, "--against", REF, "--junit", tmp_path / "junit.xml")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "15 metrics compared, 0 out of tolerance" in proc.stdout
    root, suite, cases = _junit(tmp_path / "junit.xml")
    assert root.tag == "testsuites" and suite.get("name") == "ci_reference"
    assert suite.get("tests") == "15" and suite.get("failures") == "0" and suite.get("errors") == "0"
    assert len(cases) == 15 and not any(c.find("failure") is not None for c in cases)
    assert {(c.get("classname"), c.get("name")) for c in cases} >= {("ci_reference.p000", "x1_amplitude"),
                                                                     ("ci_reference.p002", "x2_final")}


def _perturbed(tmp_path, edit) -> str:
    ref = json.loads(REF.read_text())
    edit(ref)
    path = tmp_path / "ref.json"
    path.write_text(json.dumps(ref))
    return path


def test_a_perturbed_reference_fails_with_exit_1(ci_sweep, tmp_path):
    def edit(ref):  # 1e-6 relative: far outside the reference's rtol 1e-9
        ref["points"][1]["metrics"]["x1_amplitude"] *= 1 + 1e-6

    path = _perturbed(tmp_path, edit)
    proc = flapcosim("compare", ci_sweep, "--against", path, "--junit", tmp_path / "junit.xml")
    assert proc.returncode == 1
    assert "FAIL p001 x1_amplitude: " in proc.stderr and "relative difference 1e-06 > rtol 1e-09" in proc.stderr
    _, suite, cases = _junit(tmp_path / "junit.xml")
    assert suite.get("tests") == "15" and suite.get("failures") == "1"
    failed = [c for c in cases if c.find("failure") is not None]
    assert [(c.get("classname"), c.get("name")) for c in failed] == [("ci_reference.p001", "x1_amplitude")]
    # a looser tolerance on the command line accepts it; a per-metric tolerance does too
    assert flapcosim("compare", ci_sweep, "--against", path, "--rtol", "1e-5").returncode == 0

    def loose(ref):
        m = ref["points"][1]["metrics"]
        m["x1_amplitude"] = {"value": m["x1_amplitude"] * (1 + 1e-6), "rtol": 1e-5}

    assert flapcosim("compare", ci_sweep, "--against", _perturbed(tmp_path, loose)).returncode == 0


def test_missing_points_metrics_and_changed_parameters_fail(ci_sweep, tmp_path):
    def edit(ref):
        ref["points"].append({"id": "p099", "metrics": {"x1_amplitude": 1.0}})
        ref["points"][0]["metrics"]["no_such_metric"] = 1.0
        ref["points"][2]["parameters"]["coupling.kc"] = 41.0

    proc = flapcosim("compare", ci_sweep, "--against", _perturbed(tmp_path, edit), "--junit", tmp_path / "j.xml")
    assert proc.returncode == 1
    assert "p099 x1_amplitude: no such point in the results" in proc.stderr
    assert "p000 no_such_metric: no value" in proc.stderr
    assert "parameter coupling.kc is 40.0, the reference's is 41.0" in proc.stderr
    _, suite, _ = _junit(tmp_path / "j.xml")
    assert suite.get("tests") == "17" and suite.get("failures") == str(1 + 1 + 5)


def test_a_report_s_metric_records_compare_the_same_way(tmp_path):
    records = {"points": [{"id": "table4_2hz", "metrics": {"amplitude_mm": 9.70, "rms_index": 0.012}},
                          {"id": "table4_4hz", "status": "failed", "message": "diverged", "metrics": {}}]}
    (tmp_path / "metrics.json").write_text(json.dumps(records))
    ref = {"name": "report", "rtol": 1e-3, "points": [
        {"id": "table4_2hz", "metrics": {"amplitude_mm": 9.705, "rms_index": {"value": 0.0125, "atol": 1e-3}}},
        {"id": "table4_4hz", "metrics": {"amplitude_mm": 7.9}}]}
    (tmp_path / "ref.json").write_text(json.dumps(ref))
    proc = flapcosim("compare", tmp_path / "metrics.json", "--against", tmp_path / "ref.json")
    assert proc.returncode == 1
    assert "FAIL table4_4hz amplitude_mm: the point failed: diverged" in proc.stderr
    assert "3 metrics compared, 1 out of tolerance" in proc.stdout


@pytest.mark.parametrize("text, message", [
    ("{", "malformed JSON"),
    ('{"points": {}}', "points: expected"),
    ('{"points": [{"id": "p000", "metrics": {"x": "big"}}]}', "points[0].metrics.x: value: expected a number"),
])
def test_a_bad_reference_exits_2(ci_sweep, tmp_path, text, message):
    (tmp_path / "ref.json").write_text(text)
    proc = flapcosim("compare", ci_sweep, "--against", tmp_path / "ref.json")
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_a_report_s_flat_records_compare_and_make_a_reference(tmp_path):
    # the shape of `flapcosim report paper`'s paper_tables.json: text fields name a cell, numbers are its values
    cells = [{"table": "Table 4", "quantity": "EMA displacement amplitude (mm)", "condition": "2 Hz, no load",
              "paper": 9.681, "ours": 9.7032, "rel_diff": 0.00229},
             {"table": "Table 4", "quantity": "EMA displacement amplitude (mm)", "condition": "4 Hz, no load",
              "paper": 7.909, "ours": 7.941, "rel_diff": 0.004}]
    (tmp_path / "paper_tables.json").write_text(json.dumps(cells))
    ref = tmp_path / "ref.json"
    assert flapcosim("compare", tmp_path / "paper_tables.json", "--against", ref, "--write").returncode == 0
    stored = json.loads(ref.read_text())
    assert [p["id"] for p in stored["points"]] == ["Table 4 | EMA displacement amplitude (mm) | 2 Hz, no load",
                                                    "Table 4 | EMA displacement amplitude (mm) | 4 Hz, no load"]
    assert stored["points"][1]["metrics"] == {"paper": 7.909, "ours": 7.941, "rel_diff": 0.004}
    assert flapcosim("compare", tmp_path / "paper_tables.json", "--against", ref).returncode == 0
    cells[1]["ours"] = 7.95
    (tmp_path / "paper_tables.json").write_text(json.dumps(cells))
    proc = flapcosim("compare", tmp_path / "paper_tables.json", "--against", ref)
    assert proc.returncode == 1
    assert "FAIL Table 4 | EMA displacement amplitude (mm) | 4 Hz, no load ours: 7.95 against the reference 7.941" in proc.stderr
