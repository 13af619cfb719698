"""`flapcosim sweep --plot`: each metric against the swept parameters (matplotlib, Agg).

- one swept parameter, or a zip sweep: the metric against the (first) parameter;
- a grid over two parameters: a heat map of the metric;
- a grid over more: the metric against each parameter (a panel each), every point a dot.

Failed points are left out (a gap in a line, a blank cell in a heat map).
Files: DIR/plots/<metric>.png.
"""

from __future__ import annotations

import math
from pathlib import Path


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _value(row: dict | None, metric: str) -> float:
    if row is None or row.get("status") != "ok" or not _number(row.get(metric)):
        return math.nan
    return float(row[metric])


def plot_sweep(sweep, rows: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out.mkdir(parents=True, exist_ok=True)
    keys = [k for k in sweep.keys if all(_number(p.params[k]) for p in sweep.points)]
    files = []
    for m in sweep.metrics:
        y = np.array([_value(rows.get(p.id), m.name) for p in sweep.points])
        fig, ax = plt.subplots(figsize=(6, 4.5))
        if sweep.mode == "grid" and len(sweep.keys) == 2 and len(keys) == 2:
            a, b = keys
            xs = sorted({p.params[a] for p in sweep.points})
            ys = sorted({p.params[b] for p in sweep.points})
            grid = np.full((len(ys), len(xs)), np.nan)
            for p, v in zip(sweep.points, y):
                grid[ys.index(p.params[b]), xs.index(p.params[a])] = v
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
            ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            fig.colorbar(im, ax=ax, label=m.name)
        elif keys and (sweep.mode == "zip" or len(sweep.keys) == 1):
            x = np.array([p.params[keys[0]] for p in sweep.points], float)
            order = np.argsort(x, kind="stable")
            ax.plot(x[order], y[order], "o-")
            ax.set_xlabel(keys[0] + (f" (zipped with {', '.join(keys[1:])})" if len(keys) > 1 else ""))
            ax.set_ylabel(m.name)
        elif keys:  # one panel per parameter, each with its own scale
            plt.close(fig)
            fig, axes = plt.subplots(1, len(keys), figsize=(3.2 * len(keys), 3.6), sharey=True, squeeze=False)
            for ax, k in zip(axes[0], keys):
                ax.plot([p.params[k] for p in sweep.points], y, "o")
                ax.set_xlabel(k)
            ax = axes[0][0]
            ax.set_ylabel(m.name)
        else:
            plt.close(fig)
            continue  # no numeric parameter to plot against
        fig.suptitle(f"{sweep.name}: {m.expression}", fontsize=9)
        fig.tight_layout()
        path = out / f"{m.name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        files.append(path)
    return files
