"""`flapcosim plot RESULT_DIR [VARIABLE ...] [--out FILE] [--against OTHER_DIR ...]`: a run's time series.

Reads DIR/timeseries.csv and DIR/run.json (units, instance names).  With no variables, every
recorded variable is plotted, one subplot per instance and unit, the unit on the y axis.  Runs
given with --against are overlaid (dashed) on the same axes: before/after, tool against tool.
The figure goes to --out (.png, .svg or .pdf), else to a window where a display exists, else to
DIR/plot.png.  matplotlib is imported here only, when a plot is made.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .errors import InputError
from .results import read_header
from .scenario import close, split_ref

FORMATS = (".png", ".svg", ".pdf")


class Run:
    """A results folder: its columns, data, units and instances."""

    def __init__(self, folder):
        self.dir = Path(folder)
        csv = self.dir / "timeseries.csv"
        if not csv.is_file():
            raise InputError(f"{self.dir}: no timeseries.csv (not a flapcosim results folder)")
        with open(csv) as f:
            self.columns = read_header(f.readline())
        if not self.columns or self.columns[0] != "time":
            raise InputError(f"{csv}: the first column is not 'time'")
        try:
            self.data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        except ValueError as e:
            raise InputError(f"{csv}: unreadable: {e}") from None
        meta = {}
        if (self.dir / "run.json").is_file():
            try:
                meta = json.loads((self.dir / "run.json").read_text())
            except json.JSONDecodeError as e:
                raise InputError(f"{self.dir / 'run.json'}: malformed JSON: {e}") from None
        self.units = meta.get("units") or {}  # older runs: no units
        self.instances = list(meta.get("fmus") or {})
        self.label = meta.get("name") or self.dir.name

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def check(self, names):
        for n in names:
            if n not in self.columns[1:]:
                raise InputError(f"{self.dir / 'timeseries.csv'}: no variable {n!r}{close(n, self.columns[1:])}")


def _groups(run: Run, names: list[str]) -> dict[tuple[str, str], list[str]]:
    """(instance, unit) -> variables, in the order of the columns."""
    out: dict[tuple[str, str], list[str]] = {}
    for n in names:
        inst = split_ref(n, run.instances)[0]
        out.setdefault((inst, run.units.get(n) or ""), []).append(n)
    return out


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def plot_runs(folder, variables=(), out_file=None, against=()) -> Path | None:
    """Plot a run (and others against it); the file written, or None when shown in a window."""
    run = Run(folder)
    names = list(variables) or run.columns[1:]
    run.check(names)
    others = [Run(d) for d in against]
    for o in others:
        o.check(names)
    if len({r.label for r in [run, *others]}) <= len(others):  # same scenario name: tell them by folder
        for r in [run, *others]:
            r.label = str(r.dir)
    if out_file is not None and Path(out_file).suffix.lower() not in FORMATS:
        raise InputError(f"flapcosim plot: --out {str(out_file)!r}: expected a file name ending in "
                         f"{', '.join(FORMATS)}")
    show = out_file is None and _has_display()
    if not show and out_file is None:
        out_file = run.dir / "plot.png"

    import matplotlib

    if not show:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(run, names)
    ncols = 1 if len(groups) <= 4 else 2
    nrows = -(-len(groups) // ncols)
    fig, axes = plt.subplots(nrows, ncols, sharex=True, squeeze=False,
                             figsize=(7.5 * ncols, 1.2 + 2.3 * nrows), layout="constrained")
    t = run.column("time")
    for ax, ((inst, unit), cols) in zip(axes.flat, groups.items()):
        for k, name in enumerate(cols):
            color = f"C{k % 10}"
            short = name[len(inst) + 1:]
            ax.plot(t, run.column(name), color=color, lw=1.2, label=short if not others else f"{short} ({run.label})")
            for j, o in enumerate(others):
                ax.plot(o.column("time"), o.column(name), color=color, lw=1.0, ls=("--", ":", "-.")[j % 3],
                        label=f"{short} ({o.label})")
        ax.set_title(inst, loc="left", fontsize=10)
        ax.set_ylabel(f"[{unit}]" if unit else "")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best", ncols=1 if len(cols) * (1 + len(others)) <= 6 else 2)
    for k, ax in enumerate(axes.flat):
        if k >= len(groups):
            ax.set_visible(False)
        elif k + ncols >= len(groups):  # the lowest plot of its column: time axis
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("time [s]")
    title = run.label if not others else f"{run.label} against {', '.join(o.label for o in others)}"
    fig.suptitle(title, fontsize=11)
    if show:
        plt.show()
        return None
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_file, dpi=110)
    plt.close(fig)
    return out_file


# -- CLI -------------------------------------------------------------------------------------

def add_arguments(parser) -> None:
    parser.add_argument("dir", metavar="RESULT_DIR", help="a results folder (timeseries.csv, run.json)")
    parser.add_argument("variables", nargs="*", metavar="VARIABLE", help="INSTANCE.VARIABLE (default: all)")
    parser.add_argument("--out", help="FILE.png, .svg or .pdf (default: a window, or RESULT_DIR/plot.png)")
    parser.add_argument("--against", nargs="+", action="extend", default=[], metavar="OTHER_DIR",
                        help="results folders to overlay")


def run(args) -> int:
    out = plot_runs(args.dir, args.variables, args.out, args.against)
    if out is not None:
        print(out)
    return 0
