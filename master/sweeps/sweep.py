"""`flapcosim sweep`: run every point of a sweep file, on local processes or a Dask cluster.

DIR/summary.csv      one row per point: id, its parameter values, each metric,
                     status, message, wall time [s]; rewritten (atomically) as
                     points finish, at most every second, so a killed sweep
                     leaves the rows done ("not run" for the others)
DIR/points/<id>/     the point's timeseries.csv and run.json; run.json holds
                     `sweep_point` (id, parameters, metrics, hash of the resolved
                     scenario and the FMUs), which --resume compares
DIR/plots/*.png      with --plot

A point that fails is recorded with its error and the others go on; the exit
code is 1 if any point failed.  SIGINT or SIGTERM stops the points in flight at
their current macro step (status "interrupted"), on local workers (pool.py) and
on a Dask cluster (dask_cluster.py) alike, writes the summary with every finished
point and exits 130 / 143; --resume then runs what is left.  The file format is in file.py and
docs/sweeps.md.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time
from pathlib import Path

from ..cosim.errors import InputError, one_line
from .points import make_jobs, make_row, reused_row, run_point


def add_arguments(p) -> None:
    p.add_argument("file", help="a sweep file: a scenario with a [sweep] table")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the points on this Dask distributed cluster")
    p.add_argument("--out", metavar="DIR", help="results folder (default results/<name>)")
    p.add_argument("--resume", action="store_true", help="skip points already done with the same resolved scenario")
    p.add_argument("--plot", action="store_true", help="plot each metric against the parameters (DIR/plots)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")


# -- the summary ----------------------------------------------------------------------------------------

def cell(v) -> str:
    """A CSV cell: floats as repr (they read back exactly), booleans and arrays as TOML/JSON."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return repr(v) if isinstance(v, float) else str(v)


def write_summary(path: Path, sweep, rows: dict) -> None:
    from .file import RESERVED_COLUMNS

    header = ["id", *sweep.keys, *(m.name for m in sweep.metrics), *RESERVED_COLUMNS[1:]]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for p in sweep.points:
            row = rows.get(p.id) or {"id": p.id, **p.params, "status": "not run"}
            if isinstance(row.get("wall_time_s"), float):
                row = {**row, "wall_time_s": round(row["wall_time_s"], 3)}
            w.writerow([cell(row.get(k)) for k in header])
    os.replace(tmp, path)  # a reader (or a kill) never meets half a summary


# -- the command ----------------------------------------------------------------------------------------

def _local(jobs: list[dict], workers: int | None):
    from .pool import JobFailed, run_jobs

    # always in worker processes, even one: a point that crashes fails its row, the sweep goes on
    for i, result in run_jobs(run_point, jobs, workers, in_process=False):
        if isinstance(result, JobFailed):
            result = make_row(jobs[i], {}, "failed", str(result), None)
        yield i, result


def run(a) -> int:
    from ..cosim.interrupt import stop_on_signals

    with stop_on_signals():  # before the workers fork: they inherit it
        return _run(a)


def _run(a) -> int:
    from ..cosim import interrupt
    from ..cosim.errors import Interrupted
    from ..cosim.progress import Progress
    from .file import load_sweep

    if a.workers is not None and a.workers < 1:
        raise InputError(f"--workers: expected a positive number, got {a.workers}")
    if a.workers is not None and a.scheduler:
        raise InputError("--workers applies to local runs; with --scheduler the Dask cluster's workers run the points")
    sweep = load_sweep(a.file)
    out = Path(a.out) if a.out else Path("results") / sweep.name
    jobs = make_jobs(sweep, out)
    rows = {}
    if a.resume:
        for job in jobs:
            row = reused_row(job)
            if row is not None:
                rows[job["id"]] = row
    reused = len(rows)
    todo = [j for j in jobs if j["id"] not in rows]

    if not todo:
        results = iter(())
    elif a.scheduler:
        from .dask_cluster import run_dask

        results = run_dask(a.scheduler, todo, sweep.fmu_files)  # connects now: bad input before any summary
    else:
        results = _local(todo, a.workers)
    bar = Progress(len(todo), f"sweep {sweep.name}", enabled=not a.quiet, delay=0.0)
    written = time.monotonic()
    try:
        for done, (i, row) in enumerate(results, 1):
            rows[todo[i]["id"]] = row
            bar.update(done, detail=f"{done}/{len(todo)} points")
            if time.monotonic() - written >= 1.0:
                write_summary(out / "summary.csv", sweep, rows)
                written = time.monotonic()
    finally:
        bar.close()
        write_summary(out / "summary.csv", sweep, rows)

    sig = interrupt.received()
    if sig is not None:
        finished = sum(r["status"] != "interrupted" for r in rows.values())
        raise Interrupted(f"sweep interrupted by {interrupt.name(sig)}: {finished} of {len(jobs)} points finished "
                          f"(summary in {out / 'summary.csv'}); --resume runs the rest", sig)
    failed = [r for r in rows.values() if r["status"] != "ok"]
    for r in failed:
        print(f"flapcosim: sweep point {r['id']} failed: {one_line(str(r['message']))}", file=sys.stderr)
    if a.plot:
        from .plots import plot_sweep

        plot_sweep(sweep, rows, out / "plots")
    if not a.quiet:
        again = f" ({reused} already done)" if a.resume else ""
        print(f"{sweep.name}: {len(jobs)} points{again}: {len(jobs) - len(failed)} ok, {len(failed)} failed;"
              f" summary in {out / 'summary.csv'}")
    return 1 if failed else 0
