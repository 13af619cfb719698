"""Child process: run a coupled system in libcosim (libcosimpy) and write the outputs to a JSON file.

    python run_libcosim.py SPEC.json OUT.json

SPEC: {"step": s, "steps": n, "fmus": {instance: path}, "connections": [["a.x", "b.u"], ...],
"initial": {"inst.var": value}, "record": ["inst.var", ...]}, or {"ssp": path, "step": ..., ...}
to load an SSP package with `CosimExecution.from_ssp_file` instead.  OUT: {"time": [...], "inst.var": [...]},
one row per step after the step (libcosim's last-value observer; outputs only: it reports inputs one
exchange late).  libcosim logs to stdout, so the results go to a file.  The process frame (and its
os._exit) is third_party_child.py's.
"""

from third_party_child import main, record


def run(spec: dict) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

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

    def step(n):
        if not ex.step():
            raise RuntimeError(f"libcosim: step {n} failed")
        return (n + 1) * spec["step"]

    def read(name):
        i, vr = ref(name)
        return obs.last_real_values(i, [vr])[0]

    return record(spec, step, read)


if __name__ == "__main__":
    main("run_libcosim", run)
