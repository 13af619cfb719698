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

SIGINT or SIGTERM to the coordinator (interrupt.py) stops the sweep within
seconds, as on local workers: it tells every worker (`Client.run`) to pass the
signal on to the point processes of this sweep, whose runs stop at their
macro step and come back as "interrupted" rows with their files; points not
started are cancelled, or, if one starts all the same, come back as None
without running.  A point process that was signalled is ended afterwards (its
stop flag stays set).
"""

from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid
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

# The sweeps stopped by a signal (their tokens) and, per sweep, the point processes running one of its
# points: `_stop_points` reaches them from the worker's event loop, the tasks run in its threads.
_lock = threading.Lock()
_stopped: set[str] = set()
_running: dict[str, set] = {}


def _point_process(fmu_hashes: frozenset) -> subprocess.Popen:
    proc = getattr(_local, "proc", None)
    if proc is not None and proc.poll() is None and proc.fmu_hashes != fmu_hashes:
        _end(proc)
    if proc is None or proc.poll() is not None:
        log = tempfile.TemporaryFile(mode="w+")
        proc = subprocess.Popen([sys.executable, "-m", "flapcosim.sweeps.dask_cluster"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=log, text=True)
        proc.log, proc.fmu_hashes = log, fmu_hashes
        proc.stdout.readline()  # ready: from now on a signal asks it to stop (empty if it died on start)
        _local.proc = proc
    return proc


def _end(proc: subprocess.Popen) -> None:
    proc.stdin.close()  # it ends with os._exit at the end of its input
    proc.wait()
    _local.proc = None


def _stop_points(token: str, signum: int) -> int:
    """On a Dask worker (Client.run): stop the points of sweep `token`; returns how many were running."""
    with _lock:
        _stopped.add(token)
        procs = set(_running.get(token, ()))
    for proc in procs:
        try:
            proc.send_signal(signum)
        except ProcessLookupError:
            pass
    return len(procs)


def _last_line(log) -> str:
    log.flush()
    log.seek(0, os.SEEK_END)
    log.seek(max(0, log.tell() - 4000))
    lines = log.read().strip().splitlines()
    return lines[-1] if lines else "no output"


def run_point_remote(job: dict, fmus: list, token: str = "") -> tuple[dict, dict] | None:
    """On a Dask worker: run one point in the point process; return its summary row and files, or None
    if sweep `token` was stopped before the point started."""
    from .points import make_row

    if token in _stopped:
        return None
    job = copy.deepcopy(job)
    for inst, sha256, filename, blob in fmus:
        if inst in job["data"]["fmus"]:  # a report's ensemble sends one set of FMUs for cases with fewer
            job["data"]["fmus"][inst]["fmu"] = str(_materialise(sha256, filename, blob))
    with tempfile.TemporaryDirectory(prefix="flapcosim-point-") as tmp:
        job["out"] = str(Path(tmp) / "point")
        proc = _point_process(frozenset(sha256 for _, sha256, _, _ in fmus))
        with _lock:
            if token in _stopped:
                return None
            _running.setdefault(token, set()).add(proc)
        try:
            proc.stdin.write(json.dumps(job) + "\n")
            proc.stdin.flush()
            reply = proc.stdout.readline()
        except BrokenPipeError:
            reply = ""
        finally:
            with _lock:
                _running.get(token, set()).discard(proc)
        if reply:
            row = json.loads(reply)
        else:  # it died (a crash inside an FMU?): this point fails, the next one gets a new process
            code = proc.wait()
            row = make_row(job, {}, "failed", f"the point's process died (exit code {code}): {_last_line(proc.log)}",
                           None)
        if token in _stopped and proc.poll() is None:
            _end(proc)  # it may have been signalled: its stop flag is set for good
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


# after a signal: how long the points in flight have to come back (they stop at their macro step)
STOP_GRACE = 10.0


# a point the scheduler cancelled (not we) is submitted again this many times
MAX_RESUBMITS = 2


def _results(client, jobs: list[dict], fmu_files: dict):
    from distributed import wait
    from distributed.client import FuturesCancelledError

    from ..cosim import interrupt
    from .points import make_row

    token = uuid.uuid4().hex
    with client:
        # on every worker: a copy held by one worker only dies with it, and every point with the copy
        fmus = [[inst, sha, Path(path).name, client.scatter(Path(path).read_bytes(), hash=False, broadcast=True)]
                for inst, (path, sha) in fmu_files.items()]

        def submit(i: int, attempt: int = 0):
            job = jobs[i]
            key = f"flapcosim-{job['id']}-{job['hash']}-{token}" + (f"-again{attempt}" if attempt else "")
            return client.submit(run_point_remote, job, fmus, token, key=key)

        futures = {submit(i): i for i in range(len(jobs))}
        attempts = dict.fromkeys(range(len(jobs)), 0)
        pending, deadline = set(futures), None
        while pending:
            if deadline is None and interrupt.received() is not None:
                deadline = time.monotonic() + STOP_GRACE
                pending = _stop(client, token, interrupt.received(), pending)
            elif deadline is not None and time.monotonic() > deadline:  # a point stuck in an FMU call
                _give_up(client, token, pending)
                return
            try:
                done, pending = wait(pending, timeout=0.2, return_when="FIRST_COMPLETED")
            except TimeoutError:
                continue
            except FuturesCancelledError:  # distributed's wait raises when one is cancelled: sorted out below
                done = {f for f in pending if f.status != "pending"}
                pending = pending - done
            for fut in done:
                i = futures[fut]
                if fut.cancelled():
                    # not by us (ours left `pending` in _stop): the scheduler dropped it, e.g. "already
                    # forgotten" in the turmoil of a worker's death; the point runs again, twice at most
                    reason = getattr(fut._state.exception, "reason", "unknown")
                    if deadline is None and attempts[i] < MAX_RESUBMITS:
                        attempts[i] += 1
                        again = submit(i, attempts[i])
                        futures[again] = i
                        pending.add(again)
                    elif deadline is None:
                        yield i, make_row(jobs[i], {}, "failed", f"Dask task cancelled by the scheduler"
                                          f" ({reason}) {attempts[i] + 1} times", None)
                    continue
                try:
                    result = fut.result()
                except Exception as e:  # the task itself failed (e.g. KilledWorker): record it, the others go on
                    result = make_row(jobs[i], {}, "failed", f"Dask task: {type(e).__name__}: {e}", None), {}
                if result is None:  # stopped before it started: not run
                    continue
                row, files = result
                _write_point(Path(jobs[i]["out"]), files)
                yield i, row


def _give_up(client, token: str, pending: set) -> None:
    """The points that did not stop within STOP_GRACE: killed (not recorded) and cancelled."""
    try:
        client.run(_stop_points, token, signal.SIGKILL)
    except Exception:  # a worker that cannot be reached: its points end with the client
        pass
    client.cancel(list(pending))


def _stop(client, token: str, signum: int, pending: set) -> set:
    """Pass the signal on to the points of this sweep in flight; cancel the others.  Returns the
    futures still to wait for."""
    try:
        client.run(_stop_points, token, signum)
        running = {key for keys in client.processing().values() for key in keys}
    except Exception:  # a worker that cannot be reached: its points are given up with the client
        running = set()
    queued = [f for f in pending if f.key not in running]
    client.cancel(queued)
    return pending - set(queued)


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

    from ..cosim.interrupt import stop_on_signals

    reply = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # whatever an FMU prints goes to stderr, not into the replies
    code = 0
    # for its whole life: a signal from the Dask worker asks the point to stop at its macro step, and
    # one between points must not kill it (its point would read as a crash)
    with stop_on_signals():
        try:
            from .points import run_point

            reply.write("ready\n")
            reply.flush()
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
