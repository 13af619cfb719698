"""One point of a sweep: its job, its run in a worker process (a forked local worker, or a child
of a Dask worker), its summary row, and the row of a point already done (`--resume`).

The local pool (sweep.py), the Dask backend (dask_cluster.py) and the paper's ensemble run points
through these functions, so that a point gives the same row wherever it runs.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..cosim.errors import FlapcosimError
from ..cosim.results import read_header

def compute_metrics(metric_specs, columns: list[str], data) -> tuple[dict, str]:
    """Each metric of a recorded run; the first metric that cannot be computed gives the error message."""
    from .file import parse_metric

    values = {}
    for name, expression in metric_specs:
        m = parse_metric(name, expression, f"sweep.metrics.{name}")
        try:
            values[name] = m(columns, data)
        except ValueError as e:  # e.g. an empty window: the point fails, the sweep goes on
            return values, f"metric {name}: {e}"
    return values, ""


def run_point(job: dict) -> dict:
    """Run one point into job["out"] and return its summary row.

    A job may carry files: job["input_files"] = {KEY: {"name": N, "text": T, "source": S}} writes T into
    a folder of its own for the run and gives the override KEY (INSTANCE.VARIABLE) its path;
    job["output_files"] = {KEY: N} gives KEY the path job["out"]/N.  The files travel with the job,
    so that it runs the same on a local worker and on a Dask worker of another machine."""
    import tempfile

    if not job.get("input_files"):
        return _run_point(job, _with_files(job, None))
    with tempfile.TemporaryDirectory(prefix="flapcosim-inputs-") as tmp:
        return _run_point(job, _with_files(job, Path(tmp)))


def _with_files(job: dict, folder: Path | None) -> dict:
    import copy

    from ..cosim.overrides import apply_override

    ins, outs = job.get("input_files") or {}, job.get("output_files") or {}
    if not ins and not outs:
        return job["data"]
    data = copy.deepcopy(job["data"])
    for key, f in ins.items():
        path = folder / f["name"]
        path.write_text(f["text"])
        apply_override(data, key, str(path))
    if outs:
        Path(job["out"]).mkdir(parents=True, exist_ok=True)
    for key, name in outs.items():
        apply_override(data, key, str(Path(job["out"]) / name))
    return data


def _run_point(job: dict, data: dict) -> dict:
    from ..cosim.results import RunResult, write
    from ..cosim.runner import run_scenario
    from ..cosim.scenario import check

    sc = check(data, Path(job["file"]))
    t0 = time.perf_counter()
    try:
        res = run_scenario(sc)
    except FlapcosimError as e:  # a value the FMU rejects when it is set: this point fails, the others go on
        res = RunResult(sc.name, ["time"], status="failed", message=str(e), wall_time=time.perf_counter() - t0)
        res.info["scenario"] = sc.resolved
    values, message = {}, res.message
    if res.ok:
        values, message = compute_metrics(job["metrics"], res.columns, res.data)
    status = "interrupted" if res.status == "interrupted" else "ok" if res.ok and not message else "failed"
    res.info["sweep_point"] = {"id": job["id"], "parameters": job["params"], "hash": job["hash"],
                               "metrics": values}
    if job.get("input_files"):  # the run's own copies are gone: where their texts came from
        res.info["input_files"] = {k: f.get("source", f["name"]) for k, f in job["input_files"].items()}
    write(res, Path(job["out"]))
    return make_row(job, values, status, message, res.wall_time)


def make_row(job: dict, values: dict, status: str, message: str, wall: float | None) -> dict:
    return {"id": job["id"], **job["params"], **values, "status": status, "message": message,
            "wall_time_s": wall}


def make_jobs(sweep, out: Path) -> list[dict]:
    metric_specs = [(m.name, m.expression) for m in sweep.metrics]
    return [{"id": p.id, "file": str(sweep.file), "data": p.data, "params": p.params, "hash": p.hash,
             "metrics": metric_specs, "out": str(out / "points" / p.id)} for p in sweep.points]


# -- resume -----------------------------------------------------------------------------------------------

def read_timeseries(path: Path):
    import numpy as np

    with open(path) as f:
        columns = read_header(f.readline())
    return columns, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def reused_row(job: dict) -> dict | None:
    """The row of a point already done with the same hash, its metrics recomputed from its time series."""
    pdir = Path(job["out"])
    try:
        meta = json.loads((pdir / "run.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    if meta.get("status") not in ("ok", "terminated") or (meta.get("sweep_point") or {}).get("hash") != job["hash"]:
        return None
    if not (pdir / "timeseries.csv").is_file():
        return None
    values, message = compute_metrics(job["metrics"], *read_timeseries(pdir / "timeseries.csv"))
    return make_row(job, values, "failed" if message else "ok", message, meta.get("wall_time_s"))
