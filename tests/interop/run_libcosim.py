"""Child process: run a coupled system in libcosim (libcosimpy) and write the outputs to a JSON file.

    python run_libcosim.py SPEC.json OUT.json

SPEC: {"step": s, "steps": n, "fmus": {instance: path}, "connections": [["a.x", "b.u"], ...],
"initial": {"inst.var": value}, "record": ["inst.var", ...]}, or {"ssp": path, "step": ..., ...}
to load an SSP package with `CosimExecution.from_ssp_file` instead.  OUT: {"time": [...], "inst.var": [...]},
one row per step after the step (libcosim's last-value observer; outputs only: it reports inputs one
exchange late).  libcosim logs to stdout, so the results go to a file; the process ends with os._exit
because libcosim's and pythonfmu's teardown can crash after the work is done.
"""

import json
import os
import sys


def main(spec_file, out_file):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    spec = json.load(open(spec_file))
    if "ssp" in spec:
        ex = CosimExecution.from_ssp_file(ssp_path=spec["ssp"])
    else:
        ex = CosimExecution.from_step_size(step_size=int(round(spec["step"] * 1e9)))  # nanoseconds
        for inst, path in spec["fmus"].items():
            ex.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=inst))
    index = {inst: ex.slave_index_from_instance_name(inst) for inst in spec.get("instances", spec.get("fmus", {}))}
    refs = {}
    for inst, i in index.items():
        for v in ex.slave_variables(i):
            refs[f"{inst}.{v.name.decode()}"] = (i, v.reference)

    def ref(name):
        if name not in refs:
            raise KeyError(f"libcosim: no variable {name}")
        return refs[name]

    for name, value in spec.get("initial", {}).items():
        i, vr = ref(name)
        if not ex.real_initial_value(i, vr, float(value)):
            raise RuntimeError(f"libcosim: cannot set the initial value of {name}")
    for src, dst in spec.get("connections", []):
        if ex.connect_real_variables(*ref(src), *ref(dst)) != 0:  # a C status here, not a bool
            raise RuntimeError(f"libcosim: cannot connect {src} -> {dst}")
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    out = {"time": []}
    out.update({name: [] for name in spec["record"]})
    for n in range(spec["steps"]):
        if not ex.step():
            raise RuntimeError(f"libcosim: step {n} failed")
        out["time"].append((n + 1) * spec["step"])
        for name in spec["record"]:
            i, vr = ref(name)
            out[name].append(obs.last_real_values(i, [vr])[0])
    with open(out_file, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    code = 0
    try:
        main(sys.argv[1], sys.argv[2])
    except Exception as e:  # report, then leave without teardown
        print(f"run_libcosim: {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
