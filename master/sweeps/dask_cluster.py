"""The Dask backend of `flapcosim sweep --scheduler tcp://HOST:PORT`.

Each point is one Dask task.  What a worker needs:
- flapcosim installed (the task function is this module's `run_point_remote`);
- the FMUs: their bytes are scattered to every worker once per sweep, and each
  worker writes them into its own cache (FLAPCOSIM_CACHE/received/<sha256>/),
  so workers need neither the sources nor a pythonfmu build, and a point runs
  the very FMU files the coordinator checked (same SHA-256).

A Dask worker never loads an FMU itself: the points run in a child process
(`python -m flapcosim.sweeps.dask_cluster`, one per worker thread, reused for the points
of the same FMUs) that ends with os._exit, because pythonfmu FMUs can crash at
interpreter teardown and a forked copy of a multi-threaded Dask worker is not
safe.  A child that dies fails its point; the next point starts a new one.
The point's files (timeseries.csv, run.json) and summary row come back with the
task's result; the coordinator writes them into DIR/points/<id>/.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from ..cosim.errors import InputError


def _materialise(sha256: str, filename: str, blob: bytes) -> Path:
    """The FMU on this worker's disk, written once per content hash."""
    from ..fmutools.project_fmus import cache_dir

    target = cache_dir() / "received" / sha256[:20] / filename
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f".{filename}.{os.getpid()}")
        tmp.write_bytes(blob)
        os.replace(tmp, target)
    return target


# One point process per Dask worker thread, kept for the next point of the same FMUs: their
# modules and numba's kernels stay loaded, as in a local pool worker.  Other FMUs (another
# sweep, a rebuilt FMU) get a new process: a pythonfmu FMU's Python modules, once imported
# under their name, would be reused by a newer FMU of the same name.
_local = threading.local()


def _point_process(fmu_hashes: frozenset) -> subprocess.Popen:
    proc = getattr(_local, "proc", None)
    if proc is not None and proc.poll() is None and proc.fmu_hashes != fmu_hashes:
        proc.stdin.close()  # it ends with os._exit at the end of its input
        proc.wait()
    if proc is None or proc.poll() is not None:
        log = tempfile.TemporaryFile(mode="w+")
        proc = subprocess.Popen([sys.executable, "-m", "flapcosim.sweeps.dask_cluster"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=log, text=True)
        proc.log, proc.fmu_hashes = log, fmu_hashes
        _local.proc = proc
    return proc


def _last_line(log) -> str:
    log.flush()
    log.seek(0, os.SEEK_END)
    log.seek(max(0, log.tell() - 4000))
    lines = log.read().strip().splitlines()
    return lines[-1] if lines else "no output"


def run_point_remote(job: dict, fmus: list) -> tuple[dict, dict]:
    """On a Dask worker: run one point in the point process; return its summary row and files."""
    from .points import make_row

    job = copy.deepcopy(job)
    for inst, sha256, filename, blob in fmus:
        if inst in job["data"]["fmus"]:  # a report's ensemble sends one set of FMUs for cases with fewer
            job["data"]["fmus"][inst]["fmu"] = str(_materialise(sha256, filename, blob))
    with tempfile.TemporaryDirectory(prefix="flapcosim-point-") as tmp:
        job["out"] = str(Path(tmp) / "point")
        proc = _point_process(frozenset(sha256 for _, sha256, _, _ in fmus))
        try:
            proc.stdin.write(json.dumps(job) + "\n")
            proc.stdin.flush()
            reply = proc.stdout.readline()
        except BrokenPipeError:
            reply = ""
        if reply:
            row = json.loads(reply)
        else:  # it died (a crash inside an FMU?): this point fails, the next one gets a new process
            code = proc.wait()
            row = make_row(job, {}, "failed", f"the point's process died (exit code {code}): {_last_line(proc.log)}",
                           None)
        out = Path(job["out"])
        files = {f.name: f.read_bytes() for f in out.iterdir()} if out.is_dir() else {}
    return row, files


def _reachable(address: str) -> None:
    """Fail at once on a refused tcp:// address (Dask's client would retry until its timeout)."""
    import socket
    from urllib.parse import urlsplit

    u = urlsplit(address)
    if u.scheme != "tcp" or not u.hostname or not u.port:
        raise InputError(f"--scheduler {address}: expected tcp://HOST:PORT")
    try:
        socket.create_connection((u.hostname, u.port), timeout=10).close()
    except OSError as e:
        raise InputError(f"--scheduler {address}: cannot connect: {e.strerror or e}") from None


def run_dask(address: str, jobs: list[dict], fmu_files: dict):
    """Connect to the cluster at `address` (InputError if it cannot), then submit every job;
    returns an iterator of (index, row) as points finish."""
    from distributed import Client

    _reachable(address)
    try:
        client = Client(address, timeout=15)
    except (OSError, TimeoutError) as e:
        raise InputError(f"--scheduler {address}: cannot connect: {e}") from None
    return _results(client, jobs, fmu_files)


def _results(client, jobs: list[dict], fmu_files: dict):
    from distributed import as_completed

    from .points import make_row

    with client:
        # on every worker: a copy held by one worker only dies with it, and every point with the copy
        fmus = [[inst, sha, Path(path).name, client.scatter(Path(path).read_bytes(), hash=False, broadcast=True)]
                for inst, (path, sha) in fmu_files.items()]
        futures = {client.submit(run_point_remote, job, fmus, key=f"flapcosim-{job['id']}-{job['hash']}-{os.getpid()}"): i
                   for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                row, files = fut.result()
            except Exception as e:  # the task itself failed (e.g. KilledWorker): record it, the others go on
                row, files = make_row(jobs[i], {}, "failed", f"Dask task: {type(e).__name__}: {e}", None), {}
            _write_point(Path(jobs[i]["out"]), files)
            yield i, row


def _write_point(out: Path, files: dict) -> None:
    """A point's files, each whole (temporary file, then rename), run.json last: --resume trusts a
    point whose run.json says ok, so its time series must be complete by then."""
    out.mkdir(parents=True, exist_ok=True)
    for name in sorted(files, key=lambda n: n == "run.json"):
        tmp = out / f".{name}.tmp"
        tmp.write_bytes(files[name])
        os.replace(tmp, out / name)


def _serve() -> None:
    """`python -m flapcosim.sweeps.dask_cluster`: run the jobs read from stdin (one JSON line each), reply
    with each summary row on stdout; end with os._exit when stdin closes (the Dask worker ended)."""
    import traceback

    reply = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # whatever an FMU prints goes to stderr, not into the replies
    code = 0
    try:
        from .points import run_point

        for line in sys.stdin:
            reply.write(json.dumps(run_point(json.loads(line))) + "\n")
            reply.flush()
    except BaseException:  # reported on stderr, whose last line the task records; the exit code says it failed
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    _serve()
