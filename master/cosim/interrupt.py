"""SIGINT and SIGTERM as requests to stop at the end of the current macro step.

pythonfmu FMUs run Python inside this process, in its main thread: Python's own
SIGINT handler would raise KeyboardInterrupt wherever the interpreter happens to
be, most often inside an FMU's fmi2DoStep or fmi2SetReal, which then reports a
fault that never happened.  While `stop_on_signals()` is active a signal only
sets a flag; the step loop (runner.py) and the job loops (pool.py, sweep.py,
report.py) look at it between steps and stop cleanly.

Forked pool workers inherit the handlers and the flag; the coordinating process
forwards a signal to its workers (pool.py), since a SIGTERM from a scheduler
reaches only the process it names.  A second signal to the process that first
installed the handlers ends it at once (a step that never returns cannot be
waited for); the results files are then as of their last flush (results.py).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_received: int | None = None
_depth = 0
_owner_pid: int | None = None


def received() -> int | None:
    """The signal number that asked this process to stop, or None."""
    return _received


def exit_code(signum: int) -> int:
    return 128 + signum  # the shell's convention: 130 for SIGINT, 143 for SIGTERM


def name(signum: int) -> str:
    return signal.Signals(signum).name


def _handler(signum, frame):
    global _received
    if _received is not None and os.getpid() == _owner_pid:
        sys.stderr.write(f"flapcosim: {name(signum)} again: stopping at once\n")
        sys.stderr.flush()
        os._exit(exit_code(signum))
    _received = signum


@contextmanager
def stop_on_signals():
    """Within: SIGINT/SIGTERM set the flag instead of raising or killing.  Nests; the outermost
    level clears the flag and restores the previous handlers.  Outside the main thread (a Dask
    worker's thread) signals cannot be caught there, and nothing changes."""
    global _depth, _received, _owner_pid
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    outer = _depth == 0
    if outer:
        _received, _owner_pid = None, os.getpid()
        previous = {s: signal.signal(s, _handler) for s in SIGNALS}
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if outer:
            for s, h in previous.items():
                signal.signal(s, h)
            _received = None
