"""The one metrics module: reductions of recorded time series, used by every report and sweep.

Definitions (the paper gives none; these follow the parameter sheet, A26):

amplitude(y)          half the peak-to-peak value of y over the window:
                      (max y - min y) / 2.  The window is [t_end - last, t_end]
                      when `last` is given (e.g. the last two cycles), else the
                      whole record.
peak(y)               the fluctuation peak: max |y| over the window.
rel_error(a, a_ideal) (a - a_ideal) / a_ideal, for peaks or amplitudes against
                      the ideal (no-clearance) run.
rms_index(y, y_ideal) RMS(y - y_ideal) / RMS(y_ideal) over the window, both on
                      the same output grid: the RMS error index.
rms(y), mean(y), final(y), minimum(y), maximum(y): as named, over the window.

Sampled quantities (the paper's ADAMS output and the rig's encoder report sampled values; the
window and rate are not given, sheet A26 / section 11.8; docs/paper-results.md):

interval_rate(t, y, T)   the mean rate of change of y over [t - T/2, t + T/2]:
                         (y(t + T/2) - y(t - T/2)) / T on the record's grid.  Applied to the
                         shaft speed it is the angular acceleration an instrument sampling at
                         1/T reports: the exact mean of the instantaneous acceleration over
                         each interval (no aliasing of impact spikes between samples).
pulse_count(t, y, y_ref, level)  how many times |y - y_ref| rises above `level` (pulses).
fluctuation(t, y, y_ref) RMS(y - y_ref) over the window (the size of the deviation).

Every function takes numpy arrays; `t` is the time column of the same record.
`REDUCTIONS` maps the names a sweep file may use to functions f(t, y, **kw).
"""

from __future__ import annotations

import numpy as np


def window(t, y, last: float | None = None, start: float | None = None):
    """The part of (t, y) a metric looks at: the last `last` seconds, or from `start` on."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if last is not None:
        start = t[-1] - last
    if start is None:
        return t, y
    keep = t >= start - 1e-12 * max(1.0, abs(start))
    if not keep.any():
        raise ValueError(f"the window from t = {start:g} s is empty (the record ends at {t[-1]:g} s)")
    return t[keep], y[keep]


def amplitude(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(0.5 * (w.max() - w.min()))


def peak(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(np.max(np.abs(w)))


def rms(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(np.sqrt(np.mean(w**2)))


def mean(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(np.mean(w))


def final(t, y, last=None, start=None) -> float:
    return float(np.asarray(y, float)[-1])


def minimum(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(w.min())


def maximum(t, y, last=None, start=None) -> float:
    _, w = window(t, y, last, start)
    return float(w.max())


def rel_error(value: float, ideal: float) -> float:
    return float((value - ideal) / ideal)


def rms_index(t, y, y_ideal, last=None, start=None) -> float:
    _, a = window(t, y, last, start)
    _, b = window(t, y_ideal, last, start)
    if a.shape != b.shape:
        raise ValueError("rms_index needs both records on the same output grid")
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


def interval_rate(t, y, interval: float):
    """(t_c, rate): the mean slope of y over windows of `interval` centred on the grid points.

    The grid must be uniform and `interval` an even multiple of its spacing."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = (t[-1] - t[0]) / (len(t) - 1)
    if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise ValueError("interval_rate needs a uniform output grid")
    k = int(round(interval / (2.0 * dt)))
    if k < 1 or abs(2 * k * dt - interval) > 1e-6 * interval:
        raise ValueError(f"interval {interval:g} s is not an even multiple of the output step {dt:g} s")
    return t[k:-k], (y[2 * k:] - y[:-2 * k]) / (t[2 * k:] - t[:-2 * k])


def pulse_count(t, y, y_ref, level: float, last=None, start=None) -> int:
    _, a = window(t, y, last, start)
    _, b = window(t, y_ref, last, start)
    above = np.abs(a - b) > level
    return int(np.count_nonzero(above[1:] & ~above[:-1]) + int(above[0]))


def fluctuation(t, y, y_ref, last=None, start=None) -> float:
    _, a = window(t, y, last, start)
    _, b = window(t, y_ref, last, start)
    return float(np.sqrt(np.mean((a - b) ** 2)))


# the reductions of a single recorded variable a sweep file may name
REDUCTIONS = {
    "amplitude": amplitude,
    "peak": peak,
    "rms": rms,
    "mean": mean,
    "final": final,
    "min": minimum,
    "max": maximum,
}
