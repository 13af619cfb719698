"""Tables 6-8 "without the EMA" figures of [A24] from result folders (metrics: flapcosim.sweeps.metrics).

  fluctuation peak     max |y(t)| over the run (deg/s or deg/s^2)
  relative error       (peak - peak_ideal) / peak_ideal
  RMS error index      RMS(y - y_ideal) / RMS(y_ideal), y on the common output grid

Command (after `flapcosim run scenarios/linkage/<case>.toml --out runs/<case>` for each case):
    python benchmarks/linkage_tables.py runs/no_ema_ideal runs/no_ema_j1 runs/no_ema_j12 ...
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from flapcosim.sweeps.metrics import peak, rel_error, rms_index


def read_run(path: Path, instance: str = "linkage"):
    csv = Path(path) / "timeseries.csv" if Path(path).is_dir() else Path(path)
    data = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    deg = 180.0 / math.pi
    return data["time"], data[f"{instance}.shaft_speed"] * deg, data[f"{instance}.shaft_acceleration"] * deg


def table(ideal_dir, case_dirs) -> list[dict]:
    t0, w0, a0 = read_run(ideal_dir)
    rows = [{"case": Path(ideal_dir).name, "omega_peak": peak(t0, w0), "omega_rel_error": 0.0,
             "alpha_peak": peak(t0, a0), "alpha_rms_index": 0.0}]
    for d in case_dirs:
        t, w, a = read_run(d)
        if len(t) != len(t0) or np.max(np.abs(t - t0)) > 1e-9:
            raise ValueError(f"{d}: output grid differs from the ideal run's")
        rows.append({"case": Path(d).name, "omega_peak": peak(t, w),
                     "omega_rel_error": rel_error(peak(t, w), peak(t0, w0)),
                     "alpha_peak": peak(t, a), "alpha_rms_index": rms_index(t, a, a0)})
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 2:
        print(__doc__)
        return 2
    print(f"{'case':28s} {'omega peak':>12s} {'rel. err':>9s} {'alpha peak':>12s} {'RMS index':>10s}")
    for r in table(argv[0], argv[1:]):
        print(f"{r['case']:28s} {r['omega_peak']:10.3f}°/s {100 * r['omega_rel_error']:8.3f}% "
              f"{r['alpha_peak']:10.1f}°/s² {100 * r['alpha_rms_index']:9.3f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
