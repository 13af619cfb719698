"""Progress on stderr: a one-line bar on a terminal, a plain line every 10 s otherwise.

A run in CI or under a scheduler (stderr a file or a pipe) gets lines such as
`paper: t=1.25 s of 3 s (41.7 %), real-time factor 0.31, eta 5.6 s`.
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, label: str = "", enabled: bool = True, delay: float = 2.0,
                 span: tuple[float, float] | None = None, line_every: float = 10.0):
        self.total = max(total, 1)
        self.label = label
        self.tty = sys.stderr.isatty()
        self.enabled = enabled
        self.span = span  # (start, stop) of a simulation: the line shows the time and the real-time factor
        self.start = time.monotonic()
        self.delay = delay if self.tty else line_every
        self.interval = 0.1 if self.tty else line_every
        self._last = self.start if not self.tty else 0.0
        self._shown = False

    def update(self, done: int, now: float | None = None, detail: str = ""):
        """`now`: time.monotonic(), when the caller has it already."""
        if not self.enabled:
            return
        now = time.monotonic() if now is None else now
        if now - self.start < self.delay or now - self._last < self.interval:
            return
        self._last = now
        frac = done / self.total
        elapsed = now - self.start
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        if self.span is not None:
            t0, t1 = self.span
            t = t0 + frac * (t1 - t0)
            detail = f"t={t:.4g} s of {t1:g} s"
            rtf = f", real-time factor {(t - t0) / elapsed:.3g}"
        else:
            rtf = ""
        if self.tty:
            bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
            sys.stderr.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {detail} eta {eta:5.0f} s ")
            self._shown = True
        else:
            sys.stderr.write(f"{self.label}: {detail} ({100 * frac:.1f} %){rtf}, eta {eta:.3g} s\n")
        sys.stderr.flush()

    def close(self):
        if self._shown:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._shown = False
