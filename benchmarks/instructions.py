"""Where a run's work goes per simulated second, in instructions (valgrind's callgrind): not
disturbed by the other jobs on the machine, unlike wall time.

    python benchmarks/instructions.py [SCENARIO] [--short 0.3] [--long 0.6]

Runs `flapcosim run SCENARIO --quiet` under callgrind to two stop times and prints, per simulated
second (the difference of the two runs over the difference of their stop times, so start-up and
loading drop out), the instructions of: all FMI calls (libffi's ffi_call, inclusive), within them
the linkage's and the EMA's compiled kernels (the `_aot` entry points) and the rest of the call path
(ctypes, pythonfmu's C++ wrapper, the adapters' Python); the CSV text (PyUnicode_Format, the "%"
operator, which nothing else uses per step; orjson's writer when timeseries.csv is written with it);
and the master's remaining Python.  A short run outside valgrind comes first, so that an FMU build
(after an edit of an FMU's sources) is not counted.  Needs valgrind; slow (about a minute per 0.3 s
simulated).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATTERNS = {
    "total": r"PROGRAM TOTALS",
    "all FMI calls": r"^\?\?\?:ffi_call ",
    "linkage step, compiled": r"_pycc_method_advance_or_keep ",
    "linkage outputs, compiled": r"_pycc_method_output_vector ",
    "EMA step, compiled": r"_pycc_method_advance \[",
    "CSV text (%)": r"Objects/unicodeobject.c:PyUnicode_Format ",
    "CSV text (orjson)": r"\[[^]]*orjson[^]]*\.so\]",
}


def profile(scenario: str, stop: float, tmp: str) -> dict:
    out = Path(tmp) / f"cg.{stop}"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-m",
                    "flapcosim", "run", scenario, "--out", str(Path(tmp) / "res"), "--quiet",
                    "--stop-time", str(stop)], check=True, stderr=subprocess.DEVNULL, env=os.environ)
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                          capture_output=True, text=True, check=True).stdout
    rows = [(int(m.group(1).replace(",", "")), m.group(2)) for m in
            (re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(.*)", line) for line in text.splitlines()) if m]
    return {k: max([v for v, name in rows if re.search(p, name)] or [0]) for k, p in PATTERNS.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios/paper/s54_ema_ideal.toml"))
    ap.add_argument("--short", type=float, default=0.3)
    ap.add_argument("--long", type=float, default=0.6)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        # first a short run outside valgrind: it builds the project's FMUs if their sources changed,
        # which would otherwise be counted in the first profiled run (and taken off the difference)
        subprocess.run([sys.executable, "-m", "flapcosim", "run", a.scenario, "--out", str(Path(tmp) / "warm"),
                        "--quiet", "--stop-time", "0.001"], check=True, env=os.environ)
        lo, hi = profile(a.scenario, a.short, tmp), profile(a.scenario, a.long, tmp)
    d = {k: (hi[k] - lo[k]) / (a.long - a.short) for k in PATTERNS}
    kernels = d["linkage step, compiled"] + d["linkage outputs, compiled"] + d["EMA step, compiled"]
    d["FMI call path without the kernels"] = d["all FMI calls"] - kernels
    csv = d["CSV text (%)"] + d["CSV text (orjson)"]
    d["master: the rest of its Python"] = d["total"] - d["all FMI calls"] - csv
    print(f"{Path(a.scenario).name}: instructions per simulated second (runs to {a.short} and {a.long} s)")
    for k, v in d.items():
        print(f"  {k:38s} {v / 1e6:9,.0f} M  {100 * v / d['total']:5.1f} %")


if __name__ == "__main__":
    main()
