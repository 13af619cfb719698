"""`flapcosim report paper --ensemble N`: every case run N times over the uncertain inputs of
scenarios/paper/uncertain.toml, the cells and claims judged over the members.

Member k of every case uses row k of one unit sample (flapcosim.sweeps.uncertain), so members pair across
cases by their index: a claim is checked on member k's cases together, a cell against member k's
ideal.  The members are sweep points (flapcosim.sweeps.points.run_point), run on local processes or a Dask
cluster, into DIR/ensemble/<case>/m<k>/, and `--resume` reuses those already done with the same
resolved scenario.  SIGINT / SIGTERM stop the members in flight at their macro step (sweeps/points.py) and
the report with them (exit 130 / 143).  The nominal runs (`ours`) are the report's own, unchanged.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..cosim import interrupt
from ..cosim.errors import InputError, Interrupted, SimulationError
from ..cosim.results import read_header

HOLDS, FAILS = 0.9, 0.1  # the verdict thresholds on the share of members in which a claim holds
PREFIXES = (8, 16, 32)  # convergence: the verdicts over the first N members (Sobol prefixes are designs too)
FOLDER = "ensemble"


def uncertain_file() -> Path:
    from .cases import scenario_dir

    return scenario_dir() / "uncertain.toml"


@dataclass
class Ensemble:
    n: int
    seed: int
    method: str
    file: Path
    keys: list[str]
    wall_time: float
    failed: list[str]  # "case m003: message"
    cells: list[list[float]] = field(default_factory=list)  # per report cell, per member (NaN: not run)
    claims: dict = field(default_factory=dict)  # claim text -> per member: True / False / None (not run)
    bands: dict = field(default_factory=dict)  # (case, signal) -> (t, p05, p95), for the figures
    cell_index: dict = field(default_factory=dict)  # paper_data.Cell -> its row in `cells`


def load_uncertain(path: Path, seed: int | None):
    from ..cosim.scenario_files import read_toml
    from ..sweeps.uncertain import parse

    path = Path(path).resolve()
    if not path.is_file():
        raise InputError(f"--uncertain {path}: no such file")
    data = read_toml(path)
    unknown = [k for k in data if k != "uncertain"]
    if unknown:
        raise InputError(*(f"{path}: {k}: unknown key (the file holds an [uncertain] table only)" for k in unknown))
    unc = parse(data.get("uncertain"), path)
    return unc if seed is None else dataclasses.replace(unc, seed=seed)


def member_jobs(names: list[str], unc, file: Path, n: int, out: Path, stop_time=None) -> tuple[list[dict], dict]:
    """The sweep jobs of n members of every case, and the FMU files they need (instance -> (path, sha))."""
    from .cases import case_path
    from ..cosim.overrides import apply_override
    from ..cosim.scenario import check
    from ..cosim.scenario_files import load_raw
    from ..sweeps.file import point_hash
    from ..cosim.system import describe
    from ..sweeps.uncertain import check_against, start_values

    rows = unc.unit(n)
    jobs, fmu_files, problems = [], {}, []
    for name in names:
        path = case_path(name)
        data = load_raw(path)
        if stop_time is not None:
            apply_override(data, "experiment.stop", stop_time)
        system = describe(check(data, path))
        problems += [p for p in check_against(unc, file, system) if p not in problems]
        sha = {inst: m.sha256 for inst, m in system.models.items()}
        fmu_files.update({inst: (m.path, m.sha256) for inst, m in system.models.items()})
        for k, row in enumerate(rows):
            values = unc.values(row, data, start_values(system), skip_missing=True)
            pdata = copy.deepcopy(data)
            for key, value in values.items():
                apply_override(pdata, key, value)
            sc = check(pdata, path)
            jobs.append({"id": f"{name}/m{k:03d}", "case": name, "member": k, "file": str(path), "data": pdata,
                         "params": values, "hash": point_hash(sc.resolved, sha), "metrics": [],
                         "out": str(out / FOLDER / name / f"m{k:03d}")})
    if problems:
        raise InputError(*problems)
    return jobs, fmu_files


def run_members(jobs: list[dict], fmu_files: dict, workers=None, scheduler=None, resume=False) -> dict:
    """Run the jobs (sweep points); return id -> summary row."""
    from ..cosim.progress import Progress
    from ..sweeps.points import reused_row

    rows = {}
    if resume:
        for job in jobs:
            row = reused_row(job)
            if row is not None:
                rows[job["id"]] = row
    todo = [j for j in jobs if j["id"] not in rows]
    where = scheduler or f"{workers or 'all'} workers"
    print(f"flapcosim report paper: {len(jobs)} ensemble member runs ({len(rows)} already done) on {where}",
          file=sys.stderr)
    if not todo:
        return rows
    if scheduler:
        from ..sweeps.dask_cluster import run_dask

        results = run_dask(scheduler, todo, fmu_files)
    else:
        results = _local(todo, workers)
    bar = Progress(len(todo), "ensemble", delay=0.0)
    try:
        for done, (i, row) in enumerate(results, 1):
            rows[todo[i]["id"]] = row
            bar.update(done, detail=f"{done}/{len(todo)} members")
    finally:
        bar.close()
    return rows


def _local(jobs: list[dict], workers):
    from ..sweeps.pool import JobFailed, run_jobs
    from ..sweeps.points import make_row, run_point

    for i, result in run_jobs(run_point, jobs, workers):
        yield i, make_row(jobs[i], {}, "failed", str(result), None) if isinstance(result, JobFailed) else result


def read_series(job: dict):
    """The paper_cases.Series of a member run from its folder."""
    from .cases import COLUMNS, Series

    pdir = Path(job["out"])
    meta = json.loads((pdir / "run.json").read_text())
    with open(pdir / "timeseries.csv") as f:
        columns = read_header(f.readline())
        flat = np.fromstring(f.read().replace("\n", ","), sep=",")  # 10x np.loadtxt's speed
    data = flat.reshape(-1, len(columns))
    inputs = meta["scenario"].get("inputs", {})
    drive = inputs.get("ema.position_command") or inputs.get("linkage.nut_velocity")
    r = {"name": job["case"], "wall_time": meta["wall_time_s"], "frequency": float(drive["frequency"]),
         "time": data[:, 0]}
    for c in COLUMNS:
        if c in columns:
            r[c] = data[:, columns.index(c)]
    return Series.from_run(r)


def judge(jobs: list[dict], rows: dict, n: int, cells: list, band_keys: list) -> tuple[list, dict, dict, list]:
    """Per member: the cells' values and the claims' verdicts; the figures' 5-95 % bands."""
    from . import claims as paper_claims
    from .figures import SIGNALS
    from .cases import MEASURES

    by_member: dict[int, list[dict]] = {}
    failed = []
    for job in jobs:
        row = rows.get(job["id"])
        if row is not None and row["status"] == "ok":
            by_member.setdefault(job["member"], []).append(job)
        else:
            failed.append(f"{job['case']} m{job['member']:03d}: {row['message'] if row else 'not run'}")
    values = [[math.nan] * n for _ in cells]
    verdicts = {c.text: [None] * n for c in paper_claims.CLAIMS}
    traces: dict = {key: [] for key in band_keys}
    for k in range(n):
        S = {job["case"]: read_series(job) for job in by_member.get(k, [])}
        for i, c in enumerate(cells):
            if c.case in S and (not c.ideal or c.ideal in S):
                values[i][k] = float(MEASURES[c.measure](S[c.case], S.get(c.ideal)))
        for rec in paper_claims.evaluate(S):
            verdicts[rec["claim"]][k] = rec["holds"]
        for case, sig in band_keys:
            if case in S:
                t, y = SIGNALS[sig][1](S[case])
                traces[(case, sig)].append((t, np.asarray(y, dtype=np.float32)))
    bands = {}
    for key, tr in traces.items():
        if len(tr) >= 2 and len({len(t) for t, _ in tr}) == 1:
            ys = np.stack([y for _, y in tr])
            bands[key] = (tr[0][0], np.percentile(ys, 5, axis=0), np.percentile(ys, 95, axis=0))
    return values, {k: v for k, v in verdicts.items() if any(x is not None for x in v)}, bands, failed


def run_ensemble(names: list[str], out: Path, n: int, seed: int | None, uncertain: Path | None, workers=None,
                 scheduler=None, resume=False, stop_time=None) -> Ensemble:
    from .figures import FIGURES
    from .data import CELLS

    if n < 1:
        raise InputError(f"flapcosim report: --ensemble must be >= 1, got {n}")
    path = Path(uncertain) if uncertain else uncertain_file()
    unc = load_uncertain(path, seed)
    t0 = time.perf_counter()
    jobs, fmu_files = member_jobs(names, unc, path.resolve(), n, out, stop_time)
    rows = run_members(jobs, fmu_files, workers, scheduler, resume)
    sig = interrupt.received()
    if sig is not None:  # the members in flight stopped at their macro step; --resume runs them again
        finished = sum(r["status"] != "interrupted" for r in rows.values())
        raise Interrupted(f"report interrupted by {interrupt.name(sig)}: {finished} of {len(jobs)} ensemble member "
                          f"runs finished (kept in {out / FOLDER}; --resume continues)", sig)
    cells = [c for c in CELLS if c.case in names and (not c.ideal or c.ideal in names)]
    band_keys = sorted({(c, s) for _, _, cases, sigs, _ in FIGURES for c in cases for s in sigs if c in names})
    values, claims, bands, failed = judge(jobs, rows, n, cells, band_keys)
    if len(failed) == len(jobs):
        raise SimulationError("every ensemble member failed: " + "; ".join(failed[:3]))
    return Ensemble(n, unc.seed, unc.method, path, unc.keys, time.perf_counter() - t0, failed, values, claims,
                    bands, {c: i for i, c in enumerate(cells)})


# -- statistics ------------------------------------------------------------------------------------

def cell_stats(ens: Ensemble, cell, paper: float) -> dict:
    """ours_mean, ours_std, ours_p05, ours_p95, n, paper_in_band, ours_mean_se of one cell."""
    v = np.array([x for x in ens.cells[ens.cell_index[cell]] if math.isfinite(x)])
    if v.size == 0:
        return {"n": 0}
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    p05, p95 = (float(x) for x in np.percentile(v, [5, 95]))
    return {"ours_mean": round(float(v.mean()), 6), "ours_std": round(std, 6), "ours_p05": round(p05, 6),
            "ours_p95": round(p95, 6), "n": int(v.size), "paper_in_band": bool(p05 <= paper <= p95),
            "ours_mean_se": round(std / math.sqrt(v.size), 6)}


def verdict(fraction: float) -> str:
    return "holds" if fraction >= HOLDS else "fails" if fraction <= FAILS else "undecided"


def claim_stats(ens: Ensemble, text: str, members: int | None = None) -> dict:
    """holds_fraction, its standard error, n and the verdict over the (first `members`) members."""
    v = [x for x in ens.claims.get(text, [])[:members] if x is not None]
    if not v:
        return {"n": 0}
    f = sum(v) / len(v)
    return {"holds_fraction": round(f, 4), "holds_fraction_se": round(math.sqrt(f * (1 - f) / len(v)), 4),
            "n": len(v), "verdict": verdict(f)}


def convergence_lines(ens: Ensemble, claims: list[dict]) -> list[str]:
    """report.md: each claim's fraction ± standard error over the first 8 / 16 / 32 / N members."""
    sizes = [p for p in PREFIXES if p < ens.n] + [ens.n]
    lines = ["", "## Ensemble convergence", "",
             f"{ens.n} members ({ens.method}, seed {ens.seed}, {ens.file.name}; {len(ens.keys)} uncertain inputs), "
             f"run in {ens.wall_time:.1f} s wall; {len(ens.failed)} member runs failed.  A claim's fraction over the "
             "first N members ± its standard error sqrt(f(1-f)/N); the verdict: holds at >= 0.9, fails at <= 0.1. "
             "A Sobol design's first 2^m members are a design of their own.", "",
             "| claim | " + " | ".join(f"N = {s}" for s in sizes) + " |", "|---|" + "---|" * len(sizes)]
    for c in claims:
        cells = []
        for s in sizes:
            st = claim_stats(ens, c["claim"], s)
            cells.append(f"{st['holds_fraction']:.2f} ± {st['holds_fraction_se']:.2f} {st['verdict']}"
                         if st["n"] else "")
        lines.append(f"| {c['claim']} | " + " | ".join(cells) + " |")
    if ens.failed:
        lines += ["", "Failed member runs: " + "; ".join(ens.failed[:20]) + (" ..." if len(ens.failed) > 20 else "")]
    return lines


def summary(ens: Ensemble, cells: list[dict], claims: list[dict]) -> str:
    k = sum(c.get("verdict") == "holds" for c in claims)
    p = sum(bool(r.get("paper_in_band")) for r in cells)
    return (f"{ens.n} members; {k} of {len(claims)} claims hold in ≥ 90 % of members; "
            f"{p} of {len(cells)} paper values inside the 5–95 % band")
