"""The live CSV writer (results.LiveFiles) against the per-row "%.17g" text it replaced, same rows.

    python benchmarks/bench_csv.py [RUN_DIR] [--repeat N]

RUN_DIR: a results folder whose timeseries.csv gives the rows (default: a run of
scenarios/paper/table4_2hz.toml into a temporary folder, 15 001 rows of 11 values).  Both writers
write the same rows, alternating, best and all of --repeat; then both files are read back and
compared double for double.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flapcosim.cosim import results

HERE = Path(__file__).resolve().parent


def write_percent_17g(path: Path, columns, rows) -> None:
    """The writer before: each row formatted with "%.17g" as it came, the lines joined once a second."""
    fmt = ",".join(["%.17g"] * len(columns)) + "\n"
    pending, due = [",".join(columns) + "\n"], time.monotonic() + 1.0
    with open(path, "wb", buffering=0) as f:
        for r in rows:
            pending.append(fmt % tuple(r.tolist()))
            now = time.monotonic()
            if now >= due:
                f.write("".join(pending).encode())
                pending.clear()
                due = now + 1.0
        f.write("".join(pending).encode())


def write_live(path: Path, columns, rows) -> None:
    res = results.RunResult("bench", list(columns))
    live = results.LiveFiles(path.parent)
    live.start(res)
    for r in rows:
        live.add(r)
        live.tick(time.monotonic())
    live.finish(res)


def main():
    sys.path.insert(0, str(HERE))
    from reference_loop import print_reference_loop

    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir", nargs="?")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    print_reference_loop()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(a.run_dir) if a.run_dir else Path(tmp) / "source"
        if not a.run_dir:
            from flapcosim.cosim.runner import run_file
            run_file(HERE.parent / "scenarios/paper/table4_2hz.toml", src)
        columns = (src / "timeseries.csv").open().readline().strip().split(",")
        data = np.loadtxt(src / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
        rows = [r.copy() for r in data]
        old_p, new_p = Path(tmp) / "old" / "timeseries.csv", Path(tmp) / "new" / "timeseries.csv"
        old_p.parent.mkdir()
        t_old, t_new = [], []
        for _ in range(a.repeat):
            t = time.perf_counter()
            write_percent_17g(old_p, columns, rows)
            t_old.append(time.perf_counter() - t)
            t = time.perf_counter()
            write_live(new_p, columns, rows)
            t_new.append(time.perf_counter() - t)
        x = np.loadtxt(old_p, delimiter=",", skiprows=1, ndmin=2)
        y = np.loadtxt(new_p, delimiter=",", skiprows=1, ndmin=2)
        same = x.shape == y.shape and bool((x.view(np.int64) == y.view(np.int64)).all())
        n = len(rows)
        print(f"{n} rows of {len(columns)} values, {a.repeat} pairs alternating")
        print(f'"%.17g" per row: best {min(t_old):.3f} s ({1e6 * min(t_old) / n:.1f} us/row); all '
              + ", ".join(f"{t:.3f}" for t in t_old))
        print(f"LiveFiles:       best {min(t_new):.3f} s ({1e6 * min(t_new) / n:.1f} us/row); all "
              + ", ".join(f"{t:.3f}" for t in t_new))
        print(f"ratio of the bests {min(t_old) / min(t_new):.2f}; pairs "
              + ", ".join(f"{o / w:.2f}" for o, w in zip(t_old, t_new)))
        print(f"the same doubles, bit for bit: {same}; sizes {old_p.stat().st_size} and {new_p.stat().st_size} bytes")


if __name__ == "__main__":
    main()
