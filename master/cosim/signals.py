"""Signals the master drives into unconnected inputs: constant, step, ramp, sine, table.

Each signal is a pure function of time.  With extrapolation 0 the master holds
s(t_n) over the step; with extrapolation 1 it holds s(t_n + h/2), the
second-order choice for FMUs that hold their inputs.
"""

from __future__ import annotations

import math

import numpy as np

# signal -> (required fields, optional fields with defaults)
SIGNAL_FIELDS = {
    "constant": ("value",),
    "step": ("time", "initial", "final"),
    "ramp": ("time", "duration", "initial", "final"),
    "sine": ("amplitude", "frequency", "phase", "offset"),
    "table": ("time", "value"),
}
REQUIRED = {
    "constant": {"value"},
    "step": {"time", "final"},
    "ramp": {"time", "duration", "final"},
    "sine": {"amplitude", "frequency"},
    "table": {"time", "value"},
}


class SignalError(ValueError):
    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(message)


def _num(spec, key, default=None) -> float:
    v = spec.get(key, default)
    if v is None:
        raise SignalError(key, "missing (required for this signal)")
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SignalError(key, f"expected a finite number, got {v!r}")
    return float(v)


def make_signal(spec: dict):
    """A callable s(t) for a signal table; SignalError naming the bad field."""
    import difflib

    kind = spec.get("signal")
    if kind not in SIGNAL_FIELDS:
        m = difflib.get_close_matches(str(kind), SIGNAL_FIELDS, n=1)
        hint = f" (did you mean {m[0]!r}?)" if m else ""
        raise SignalError("signal", f"unknown signal {kind!r}: use one of {', '.join(SIGNAL_FIELDS)}{hint}")
    for k in spec:
        if k != "signal" and k not in SIGNAL_FIELDS[kind]:
            m = difflib.get_close_matches(k, SIGNAL_FIELDS[kind], n=1)
            hint = f" (did you mean {m[0]!r}?)" if m else ""
            raise SignalError(k, f"not a field of a {kind} signal (fields: {', '.join(SIGNAL_FIELDS[kind])}){hint}")
    for k in REQUIRED[kind]:
        if k not in spec:
            raise SignalError(k, f"missing (required for a {kind} signal)")

    if kind == "constant":
        value = _num(spec, "value")
        return lambda t: value
    if kind == "step":
        t0, a, b = _num(spec, "time"), _num(spec, "initial", 0.0), _num(spec, "final")
        return lambda t: b if t >= t0 else a
    if kind == "ramp":
        t0, d = _num(spec, "time"), _num(spec, "duration")
        a, b = _num(spec, "initial", 0.0), _num(spec, "final")
        if d <= 0:
            raise SignalError("duration", f"must be positive, got {d!r}")
        return lambda t: a if t <= t0 else (b if t >= t0 + d else a + (b - a) * (t - t0) / d)
    if kind == "sine":
        amp, f = _num(spec, "amplitude"), _num(spec, "frequency")
        ph, off = _num(spec, "phase", 0.0), _num(spec, "offset", 0.0)
        w = 2.0 * math.pi * f
        return lambda t: off + amp * math.sin(w * t + ph)
    # table: piecewise linear, held beyond the ends
    ts, vs = spec["time"], spec["value"]
    for k, arr in (("time", ts), ("value", vs)):
        if not isinstance(arr, list) or not arr or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in arr):
            raise SignalError(k, "expected a non-empty array of numbers")
    if len(ts) != len(vs):
        raise SignalError("value", f"has {len(vs)} entries but time has {len(ts)}")
    if any(b < a for a, b in zip(ts, ts[1:])):
        raise SignalError("time", "must be non-decreasing")
    tt, vv = np.asarray(ts, float), np.asarray(vs, float)
    return lambda t: float(np.interp(t, tt, vv))


def breakpoints(spec: dict) -> list[float]:
    """The times where a signal (checked by make_signal) has a corner or a jump: an adaptive step lands on them."""
    kind = spec["signal"]
    if kind == "step":
        return [float(spec["time"])]
    if kind == "ramp":
        return [float(spec["time"]), float(spec["time"]) + float(spec["duration"])]
    if kind == "table":
        return sorted({float(t) for t in spec["time"]})
    return []
