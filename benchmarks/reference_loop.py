"""A fixed reference loop, printed with every benchmark so figures compare across machines.

Machines of this kind differ by about 3x in speed from one session to the next: a figure
means something only next to this loop's time measured in the same run.  The loop is plain
Python arithmetic (what the FMU adapters and the master spend their time on) and never
changes.
"""

import time


def reference_loop_seconds(repeat: int = 3) -> float:
    """Best of `repeat` runs of 2e6 iterations of float arithmetic in the interpreter."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        x = 0.0
        for i in range(2_000_000):
            x = x * 0.999 + i * 1e-6
        best = min(best, time.perf_counter() - t0)
    return best


def print_reference_loop() -> float:
    s = reference_loop_seconds()
    print(f"reference loop (benchmarks/reference_loop.py): {s:.3f} s")
    return s


if __name__ == "__main__":
    print_reference_loop()
