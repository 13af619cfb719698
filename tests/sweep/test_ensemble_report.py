"""`flapcosim report paper --ensemble N`: members on a real Dask cluster and on local workers, resumed."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flapcosim.paper.cases import alpha_rms
from flapcosim.sweeps.uncertain import parse

from sweep_helpers import ROOT, flapcosim, one_point_per_worker, run_status, stopped_within, wait_for

UNCERTAIN = ROOT / "scenarios" / "paper" / "uncertain.toml"


@pytest.fixture(scope="module")
def paper_fmus(project_fmu):
    return project_fmu("EMA"), project_fmu("Linkage")


def _member_series(folder, case, k):
    from flapcosim.paper.ensemble import read_series

    return read_series({"case": case, "out": str(folder / "ensemble" / case / f"m{k:03d}")})


def test_ensemble_on_dask_pairs_members_and_resumes(tmp_path, dask_cluster, paper_fmus):
    out = tmp_path / "report"
    args = ["report", "paper", "--cases", "s54_ideal_drive_j1,s54_ideal_drive_j12", "--stop-time", "0.4",
            "--ensemble", "4", "--scheduler", dask_cluster["address"], "--workers", "2", "--no-figures",
            "--out", out]
    r = flapcosim(*args, timeout=900)
    assert r.returncode == 0, r.stderr
    assert "4 members; 0 of 0 claims hold in ≥ 90 % of members;" in r.stdout
    cells = json.loads((out / "paper_tables.json").read_text())
    assert len(cells) == 10  # Tables 6-8, one and two joints, without the EMA
    rms = next(c for c in cells if c["condition"] == "without EMA, 2 clearance joints" and "RMS" in c["quantity"])
    # the members ran on the cluster's workers and came back into DIR/ensemble/<case>/m<k>/; each cell
    # pairs member k of the case with member k of its ideal
    values = [alpha_rms(_member_series(out, "s54_ideal_drive_j12", k), _member_series(out, "s54_ideal_drive_ideal", k))
              for k in range(4)]
    assert rms["n"] == 4
    assert rms["ours_mean"] == pytest.approx(np.mean(values), rel=1e-5)
    assert rms["ours_std"] == pytest.approx(np.std(values, ddof=1), rel=1e-5)
    assert rms["ours_p05"] == pytest.approx(np.percentile(values, 5), rel=1e-5)
    assert rms["paper_in_band"] == (rms["ours_p05"] <= rms["paper"] <= rms["ours_p95"])
    assert len(set(np.round(values, 9))) == 4  # the uncertain inputs act
    # member k ran the sampled values of row k of the file's design
    unc = parse(__import__("tomllib").loads(UNCERTAIN.read_text())["uncertain"], UNCERTAIN)
    meta = json.loads((out / "ensemble" / "s54_ideal_drive_j12" / "m002" / "run.json").read_text())
    row = unc.unit(4)[2]
    p = meta["scenario"]["fmus"]["linkage"]["parameters"]
    lo, hi = unc.keys.index("linkage.joint1.initial_eccentricity"), unc.keys.index("linkage.joint1.clearance")
    assert p["joint1.initial_eccentricity"] == pytest.approx(row[lo], rel=1e-12)
    assert p["joint1.clearance"] == pytest.approx(1e-4 * (1 + 0.013 * (2 * row[hi] - 1)), rel=1e-12)
    assert p["joint3.clearance"] == 0.0  # an ideal joint stays ideal
    # the nominal cells are the report's own runs, as without --ensemble
    nominal = flapcosim("report", "paper", "--cases", "s54_ideal_drive_j12", "--stop-time", "0.4", "--workers", "1",
                        "--no-figures", "--out", tmp_path / "nominal", timeout=600)
    assert nominal.returncode == 0, nominal.stderr
    plain = json.loads((tmp_path / "nominal" / "paper_tables.json").read_text())
    assert [c["ours"] for c in plain] == [c["ours"] for c in cells if c["condition"].endswith("2 clearance joints")]
    # --resume: every member is reused (same resolved scenario and FMUs), the statistics are the same
    again = flapcosim(*args, "--resume", timeout=900)
    assert again.returncode == 0, again.stderr
    assert "12 ensemble member runs (12 already done)" in again.stderr
    assert json.loads((out / "paper_tables.json").read_text()) == cells


def test_ensemble_claims_on_local_workers(tmp_path, paper_fmus):
    """A claim judged member by member: its share of members, standard error and verdict."""
    out = tmp_path / "report"
    cases = "s53_backlash_0p05mm,s53_backlash_0p1mm,s53_backlash_0p5mm,s5_ideal_1e8"
    r = flapcosim("report", "paper", "--cases", cases, "--stop-time", "0.3", "--ensemble", "4", "--workers", "2", "--out", out, timeout=900)
    assert r.returncode == 0, r.stderr
    claims = json.loads((out / "paper_claims.json").read_text())
    assert [c["claim"][:9] for c in claims] == ["Sec. 5.3:"]
    c = claims[0]
    assert c["n"] == 4 and c["holds_fraction"] in (0.0, 0.25, 0.5, 0.75, 1.0)
    f = c["holds_fraction"]
    assert c["holds_fraction_se"] == pytest.approx(np.sqrt(f * (1 - f) / 4), abs=1e-4)
    assert c["verdict"] == ("holds" if f >= 0.9 else "fails" if f <= 0.1 else "undecided")
    assert f"holds in {round(4 * f)} of 4 members" in c["evidence"]
    report = (out / "report.md").read_text()
    assert "## Ensemble convergence" in report and "| N = 4 |" in report
    assert (out / "figures" / "fig18_backlash_alpha.png").is_file()


def test_ensemble_bad_input_is_exit_2(tmp_path):
    bad = tmp_path / "u.toml"
    bad.write_text('[uncertain."linkage.joint1.clearance"]\ndistribution = "relative"\nfraction = 2.0\n')
    r = flapcosim("report", "paper", "--cases", "s54_ideal_drive_j1", "--ensemble", "2", "--uncertain", bad,
                  "--out", tmp_path / "r")
    assert r.returncode == 2
    assert f'{bad}: uncertain."linkage.joint1.clearance": fraction must be in (0, 1)' in r.stderr
    r = flapcosim("report", "paper", "--cases", "s54_ideal_drive_j1", "--seed", "3", "--out", tmp_path / "r")
    assert r.returncode == 2 and "--seed applies to --ensemble N only" in r.stderr


def test_a_signalled_ensemble_report_on_dask_keeps_finished_members_and_resumes(tmp_path, dask_cluster, paper_fmus):
    """SIGTERM while members run on the cluster: stopped within seconds, 143, the finished members kept,
    the others interrupted at their macro step (not failed), no report; --resume runs only those."""
    out = tmp_path / "report"
    # 4 members of the ideal linkage: runs of about 3 s on the cluster's 2 workers (6 s simulated at RTF ~2),
    # so that the signal finds two of them running
    args = [sys.executable, "-m", "flapcosim", "report", "paper", "--cases", "s54_ideal_drive_ideal", "--stop-time",
            "6", "--ensemble", "4", "--scheduler", dask_cluster["address"], "--workers", "1", "--no-figures",
            "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    members = [out / "ensemble" / "s54_ideal_drive_ideal" / f"m{k:03d}" / "run.json" for k in range(4)]
    wait_for(lambda: sum(run_status(m) == "ok" for m in members) == 2, proc, 300, "two members")
    wait_for(lambda: one_point_per_worker(dask_cluster["address"]), proc, 60, "the other two, one per worker")
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    err = stopped_within(proc, 8)
    assert proc.returncode == 143, err
    # the third member started when the first ended, and may have ended too before the signal
    finished = sum(run_status(m) == "ok" for m in members)
    assert finished in (2, 3)
    assert err.strip().splitlines()[-1] == (f"flapcosim: report interrupted by SIGTERM: {finished} of 4 ensemble member "
                                            f"runs finished (kept in {out / 'ensemble'}; --resume continues)")
    assert "failed" not in err and "died" not in err
    assert sorted(run_status(m) for m in members) == ["interrupted"] * (4 - finished) + ["ok"] * finished
    assert not (out / "report.md").exists()
    kept = {m: m.stat().st_mtime_ns for m in members if run_status(m) == "ok"}

    again = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"4 ensemble member runs ({finished} already done)" in again.stderr
    assert {m: m.stat().st_mtime_ns for m in kept} == kept  # none ran twice
    assert all(run_status(m) == "ok" for m in members) and (out / "report.md").is_file()
