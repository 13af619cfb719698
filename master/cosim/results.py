"""Results of a run: the time series in memory, and the files written next to them.

DIR/timeseries.csv  first column `time`, then one column per recorded variable
                    named `instance.variable`, SI values (fmpy.util.read_csv, pandas),
                    each the shortest text that reads back as the same double, bit
                    for bit.  Written as the run goes and flushed at least every
                    second, so a run that is killed keeps all but its last second.
DIR/run.json        the scenario as resolved, FMU files with SHA-256, tool
                    versions, algorithm, step, steps, the unit of every column,
                    wall time, real-time factor, status and message.  Written
                    atomically (a temporary file, then a rename): "running" when
                    the run starts, then ok | failed (failed_at: where) |
                    interrupted (stopped_at, signal) | terminated (stopped_at,
                    terminated_by: the FMU that ended it).
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import orjson


@dataclass
class RunResult:
    name: str
    columns: list[str]  # "time" first
    rows: list = field(default_factory=list)  # one numpy row per output point
    status: str = "ok"  # ok | failed | interrupted | terminated
    message: str = ""
    failed_at: float | None = None
    stopped_at: float | None = None  # interrupted or terminated: the time of the last row
    steps_done: int = 0
    steps_total: int = 0
    wall_time: float = 0.0
    info: dict = field(default_factory=dict)  # run.json extras: scenario, fmus, algorithm ...

    @property
    def data(self) -> np.ndarray:
        """The time series as a 2-D array (rows: output points, columns: `columns`)."""
        if not self.rows:
            return np.zeros((0, len(self.columns)))
        return np.vstack(self.rows)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, self.columns.index(column)]

    @property
    def ok(self) -> bool:
        """The run ended normally: at its stop time, or earlier because an FMU ended it (terminated)."""
        return self.status in ("ok", "terminated")

    def simulated_time(self) -> float:
        return float(self.rows[-1][0] - self.rows[0][0]) if len(self.rows) > 1 else 0.0


def tool_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("flapcosim", "fmpy", "pythonfmu", "numpy", "scipy", "numba"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def _meta(result: RunResult) -> dict:
    sim = result.simulated_time()
    return {
        "name": result.name,
        "status": result.status,
        "message": result.message,
        "failed_at": result.failed_at,
        "stopped_at": result.stopped_at,
        "steps_done": result.steps_done,
        "steps_total": result.steps_total,
        "wall_time_s": round(result.wall_time, 6),
        "real_time_factor": (sim / result.wall_time) if result.wall_time > 0 and sim > 0 else None,
        **result.info,
        "versions": tool_versions(),
    }


def _replace_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_meta(result: RunResult, out_dir: Path) -> None:
    _replace_atomically(Path(out_dir) / "run.json", json.dumps(_meta(result), indent=2, default=str) + "\n")


def make_dir(out_dir: Path) -> Path:
    """The results folder, created; InputError (exit 2) naming it if it cannot be created or written."""
    from .errors import InputError

    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / f".write-test.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise InputError(f"{out_dir}: cannot write the results folder: {e.strerror or e}") from None
    return out_dir


def csv_header(columns: list[str]) -> str:
    """The CSV header: a name with a comma (an element of an FMI 3.0 matrix, `inst.m[1,2]`) quoted (RFC 4180)."""
    return ",".join('"' + c.replace('"', '""') + '"' if "," in c or '"' in c else c for c in columns)


def read_header(line: str) -> list[str]:
    """The column names of a timeseries.csv header line (csv_header's)."""
    import csv

    return next(csv.reader([line.strip()]), [])


def csv_lines(block: np.ndarray) -> bytes:
    """The rows of `block` (2-D) as CSV lines, each value in the fewest digits that read back as the
    same double (as Python's repr chooses them; orjson writes the whole array several times faster
    than "%.17g" formats it, which was the costliest part of recording).  orjson writes no NaN or
    infinity: a block that holds one is written value by value with repr."""
    if block.shape[0] == 0:
        return b""
    block = np.ascontiguousarray(block, dtype=float)
    if np.isfinite(block).all():
        return orjson.dumps(block, option=orjson.OPT_SERIALIZE_NUMPY)[2:-2].replace(b"],[", b"\n") + b"\n"
    return "".join([",".join(map(repr, row)) + "\n" for row in block.tolist()]).encode()


def write(result: RunResult, out_dir: Path) -> None:
    """Write both files of a finished result at once (sweeps, or a run without a live writer)."""
    out_dir = make_dir(out_dir)
    with open(out_dir / "timeseries.csv", "wb") as f:
        f.write((csv_header(result.columns) + "\n").encode())
        f.write(csv_lines(result.data))
    write_meta(result, out_dir)


class LiveFiles:
    """timeseries.csv and run.json of a run in progress.

    `running` writes run.json ("running"), `start` the CSV header; `add` keeps a row,
    `tick` writes the rows kept once the last write is FLUSH_EVERY seconds old,
    formatted together (csv_lines) in one write of whole lines (the file never
    ends in half a row); `finish` writes the rest and the final run.json.  A
    failed write is an OSError.
    """

    FLUSH_EVERY = 1.0

    def __init__(self, out_dir: Path):
        self.dir = make_dir(out_dir)
        self.csv_path = self.dir / "timeseries.csv"
        self._f = None
        self._pending: list = []  # numpy rows not written yet
        self._due = 0.0

    def running(self, result: RunResult) -> None:
        write_meta(result, self.dir)

    def start(self, result: RunResult) -> None:
        self._f = open(self.csv_path, "wb", buffering=0)
        self._f.write((csv_header(result.columns) + "\n").encode())
        self._due = time.monotonic() + self.FLUSH_EVERY

    def add(self, row) -> None:
        self._pending.append(row)

    def tick(self, now: float) -> None:
        """`now`: time.monotonic()."""
        if now >= self._due:
            self._write()

    def flush(self) -> None:
        """Write the rows kept so far now."""
        if self._f is not None:
            self._write()

    def _write(self) -> None:
        if self._pending:
            self._f.write(csv_lines(np.vstack(self._pending)))
            self._pending.clear()
        self._due = time.monotonic() + self.FLUSH_EVERY

    def finish(self, result: RunResult) -> None:
        """The final files; a run that failed before its columns were known still gets them whole."""
        if self._f is None:
            write(result, self.dir)
            return
        try:
            self._write()
        finally:
            self._f.close()
            self._f = None
        write_meta(result, self.dir)
