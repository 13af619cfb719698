"""The co-simulation error study (`flapcosim report cosim-error`, also part of a full `report paper`)
on two communication steps: its files, the default scheme against the issue's targets, the coupling
orders, and the section the paper report shows."""

import json

import pytest

from flapcosim.paper import cosim_error


@pytest.fixture(scope="module")
def study(tmp_path_factory, project_fmu):
    project_fmu("EMA"), project_fmu("Linkage")
    out = tmp_path_factory.mktemp("cosim_error")
    return out, cosim_error.run_study(out, workers=2, steps=(2e-4, 1e-4))


def _by_scheme(records):
    return {(r["algorithm"], r["extrapolation"], r["step"]): r for r in records if r["run"] == "cosim"}


def test_files(study):
    out, records = study
    saved = json.loads((out / "cosim_error.json").read_text())
    assert json.dumps(saved) == json.dumps(records)  # (NaN where a metric does not apply)
    assert len(records) == 1 + 4 * 2  # the rtol 1e-9 reference against the 1e-8 one, 4 schemes x 2 steps
    assert (out / "figures" / "cosim_error.png").stat().st_size > 10_000
    assert (out / "report.md").read_text().count("| gauss-seidel |") == 4


def test_the_default_meets_the_targets_and_extrapolation_is_second_order(study):
    _, records = study
    mono = records[0]
    assert mono["algorithm"] == "monolithic" and mono["theta_wave"] < 1e-6  # the reference has converged
    rec = _by_scheme(records)
    d = rec[cosim_error.DEFAULT]
    assert d["ok"] and d["theta_peak"] < 0.005 and d["alpha_peak"] < 0.05
    wave = {k: r["theta_wave"] for k, r in rec.items() if r["ok"]}
    # Gauss-Seidel: hold is first order in the shaft angle, extrapolation (with the EMA's sampled
    # inputs at their sampling instant) second order and 10x more accurate at the default step
    hold = wave[("gauss-seidel", 0, 2e-4)] / wave[("gauss-seidel", 0, 1e-4)]
    extrapolated = wave[("gauss-seidel", 1, 2e-4)] / wave[("gauss-seidel", 1, 1e-4)]
    assert 1.7 < hold < 2.3
    assert extrapolated > 3.5
    assert wave[("gauss-seidel", 1, 1e-4)] < 0.1 * wave[("gauss-seidel", 0, 1e-4)]


def test_the_paper_reports_section(study):
    _, records = study
    lines = cosim_error.summary_lines(records, "cosim-error")
    rows = [ln for ln in lines if ln.startswith("| jacobi") or ln.startswith("| gauss-seidel")]
    assert len(rows) == 4 and sum("(default)" in ln for ln in rows) == 1
    assert "| gauss-seidel (default) | 1 |" in lines[[i for i, ln in enumerate(lines) if "(default)" in ln][0]]
    assert lines[-1] == "![co-simulation error](cosim-error/figures/cosim_error.png)"


def test_in_the_paper_reports_pool_the_study_gives_the_same_records(study, tmp_path):
    """`report paper` queues the study's runs behind its cases in one pool, draws the figures once the
    cases are back, and takes its run of the case for the study's run at the default setting."""
    from flapcosim.paper.report import run_cases

    _, records = study
    drawn = []
    S, studied = run_cases([cosim_error.CASE], tmp_path, 2, progress=False, study=cosim_error.specs((2e-4, 1e-4)),
                           when_cases_done=lambda series: drawn.append(sorted(series)))
    assert drawn == [[cosim_error.CASE]]
    assert studied[("cosim", *cosim_error.DEFAULT)]["wall"] == S[cosim_error.CASE].wall_time  # not run again
    ours = cosim_error.write_study(tmp_path / "cosim-error", studied, 1.0, with_cases=True)

    def without_walls(rs):
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]

    assert json.dumps(without_walls(ours)) == json.dumps(without_walls(records))
    assert "in the paper report's pool" in (tmp_path / "cosim-error" / "report.md").read_text()
