"""One core for a master thread and the processes of its isolated instances (isolation.py calls
`one_core.take()` before an instance process starts and `one_core.give_back()` when it is freed)."""

from __future__ import annotations

import fcntl
import os
import tempfile
import threading


class OneCore(threading.local):
    """While isolated instances live, this thread and their processes share one core.

    A round trip between the master and an instance's process is two hand-overs; between
    processes on different cores each one wakes the other core (about 100 us on this VM, against
    3 us on one core: benchmarks/bench_isolation.py).  The master and its instances never run at
    the same time (every request waits for its reply), so one core loses them nothing.  The core
    is set once, before the first instance's process starts (it inherits it), and the thread's
    own affinity comes back when the last instance is freed.  Several runs on one machine (sweep
    workers, other users' runs) each take a core of their own while there are free ones: a run
    holds a core by a lock on its file in TMPDIR/flapcosim-cores (the kernel drops the lock when
    the process ends); when every core is held, it takes the one its thread is running on."""

    def __init__(self):
        self.users = 0
        self.saved: set[int] | None = None
        self.lock: int | None = None

    def take(self) -> None:
        self.users += 1
        if self.users > 1 or not hasattr(os, "sched_setaffinity"):
            return
        cpus = os.sched_getaffinity(0)
        if len(cpus) < 2:
            return  # one core already: nothing to choose
        import ctypes

        here = ctypes.CDLL(None).sched_getcpu()
        core = here if here in cpus else min(cpus)
        for c in sorted(cpus, key=lambda c: (c != here, c)):  # this core first, if no other run holds it
            self.lock = _lock_core(c)
            if self.lock is not None:
                core = c
                break
        self.saved = cpus
        os.sched_setaffinity(0, {core})

    def give_back(self) -> None:
        self.users -= 1
        if self.users:
            return
        if self.saved is not None:
            os.sched_setaffinity(0, self.saved)
        if self.lock is not None:
            os.close(self.lock)  # the lock goes with it
        self.saved = self.lock = None


one_core = OneCore()


def _lock_core(cpu: int) -> int | None:
    """An open file whose lock says that a run holds `cpu`, or None if another holds it (or no lock
    can be had: the temporary folder is not writable)."""
    try:
        folder = os.path.join(tempfile.gettempdir(), "flapcosim-cores")
        os.makedirs(folder, exist_ok=True)
        fd = os.open(os.path.join(folder, f"cpu{cpu}"), os.O_RDONLY | os.O_CREAT, 0o666)  # flock needs no more
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd
