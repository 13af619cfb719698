"""How big a run is before it starts: macro steps, output rows, the size of timeseries.csv.

`flapcosim check` prints the estimate; `flapcosim run` refuses a run of more than
MAX_STEPS macro steps, or one whose timeseries.csv would not fit on the disk,
unless given --force.  The CSV estimate assumes BYTES_PER_VALUE per value: the
shortest round-trip text of a double is at most 24 characters with its comma
(17 significant digits, a sign, a point, an exponent), and takes 16-19 in the
project's results (the demo's and the paper cases' timeseries.csv).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

MAX_STEPS = 10**9
BYTES_PER_VALUE = 20


@dataclass
class Estimate:
    steps: int
    rows: int
    columns: int
    csv_bytes: int

    def describe(self) -> str:
        return f"{self.steps:,} macro steps, {self.rows:,} output rows of {self.columns} columns, " \
               f"timeseries.csv about {human_bytes(self.csv_bytes)}"


def human_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    return ""


def estimate(system) -> Estimate:
    exp = system.scenario.experiment
    steps = exp.n_steps
    rows = steps // exp.output_every + 1 + (steps % exp.output_every != 0)
    columns = len(system.recorded) + 1
    header = sum(len(inst) + len(v.name) + 2 for inst, v in system.recorded) + 5
    return Estimate(steps, rows, columns, header + rows * columns * BYTES_PER_VALUE)


def free_bytes(folder: Path) -> int:
    """Free space where `folder` is (or would be created)."""
    p = Path(folder).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return shutil.disk_usage(p).free


def oversized(system, out_dir: Path | None) -> str | None:
    """Why `run` refuses this run without --force, or None."""
    e = estimate(system)
    if e.steps > MAX_STEPS:
        return f"{e.steps:.3g} macro steps, more than the limit of {MAX_STEPS:.0e}"
    if out_dir is not None:
        free = free_bytes(out_dir)
        if e.csv_bytes > free:
            return f"timeseries.csv would take about {human_bytes(e.csv_bytes)}, " \
                   f"more than the {human_bytes(free)} free for {out_dir}"
    return None


def refuse_oversized(system, out_dir: Path | None) -> None:
    why = oversized(system, out_dir)
    if why:
        f = system.scenario.file
        raise InputError(f"{f}: run refused: {why}; --force runs it anyway")
