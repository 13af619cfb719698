"""The frame of the child processes that run a system in a third-party master (run_ecos.py,
run_libcosim.py): read SPEC.json, record the spec's outputs once per step, write OUT.json.

A failure is one line on stderr and exit code 1.  The process ends with os._exit: the native
libraries' and pythonfmu's teardown can crash after the work is done.
"""

import json
import os
import sys


def record(spec: dict, step, read) -> dict:
    """{"time": [...], "inst.var": [...]}: `step(n)` takes step n and returns the time after it,
    `read(name)` is the value of a recorded variable then."""
    out = {"time": []}
    out.update({name: [] for name in spec["record"]})
    for n in range(spec["steps"]):
        out["time"].append(step(n))
        for name in spec["record"]:
            out[name].append(read(name))
    return out


def main(prog: str, run) -> None:
    """`python PROG SPEC.json OUT.json`: OUT.json gets run(spec)."""
    code = 0
    try:
        spec = json.load(open(sys.argv[1]))
        out = run(spec)
        with open(sys.argv[2], "w") as f:
            json.dump(out, f)
    except Exception as e:  # report, then leave without teardown
        print(f"{prog}: {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
