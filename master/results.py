"""Results of a run: the time series in memory, and the files written next to them.

DIR/timeseries.csv  first column `time`, then one column per recorded variable
                    named `instance.variable`, SI values (fmpy.util.read_csv, pandas).
DIR/run.json        the scenario as resolved, FMU files with SHA-256, tool
                    versions, algorithm, step, steps, the unit of every column,
                    wall time, real-time factor, status and message (where and
                    why a failed run stopped).
"""

from __future__ import annotations

import json
import platform
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class RunResult:
    name: str
    columns: list[str]  # "time" first
    rows: list = field(default_factory=list)  # one numpy row per output point
    status: str = "ok"  # ok | failed
    message: str = ""
    failed_at: float | None = None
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
        return self.status == "ok"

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


def write(result: RunResult, out_dir: Path) -> None:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = result.data
    header = ",".join(result.columns)
    np.savetxt(out_dir / "timeseries.csv", data, delimiter=",", header=header, comments="", fmt="%.17g")
    sim = result.simulated_time()
    meta = {
        "name": result.name,
        "status": result.status,
        "message": result.message,
        "failed_at": result.failed_at,
        "steps_done": result.steps_done,
        "steps_total": result.steps_total,
        "wall_time_s": round(result.wall_time, 6),
        "real_time_factor": (sim / result.wall_time) if result.wall_time > 0 and sim > 0 else None,
        **result.info,
        "versions": tool_versions(),
    }
    (out_dir / "run.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
