"""Child process: run a coupled system in Ecos (ecospy) and write the outputs to a JSON file.

    python run_ecos.py SPEC.json OUT.json

SPEC as for run_libcosim.py ({"step", "steps", "fmus", "connections", "initial", "record"}, or
"ssp" with "instances").  Initial values go in as a named parameter set, which Ecos applies during
initialisation (unnamed sets are silently ignored).  One row per step, read after the step.
The process frame (and its os._exit) is third_party_child.py's.
"""

from third_party_child import main, record


def run(spec: dict) -> dict:
    from ecospy import EcosSimulation, EcosSimulationStructure

    h = spec["step"]
    ident = lambda name: "::".join(name.split(".", 1))  # noqa: E731 - ecos names "instance::variable"
    if "ssp" in spec:
        sim = EcosSimulation(step_size=h, ssp_path=spec["ssp"])
        parameter_set = spec.get("parameter_set")
    else:
        ss = EcosSimulationStructure()
        for inst, path in spec["fmus"].items():
            ss.add_model(inst, path)
        for src, dst in spec.get("connections", []):
            ss.make_real_connection(ident(src), ident(dst))
        parameter_set = None
        if spec.get("initial"):
            parameter_set = "initial"
            ss.add_parameter_set(parameter_set, {ident(k): float(v) for k, v in spec["initial"].items()})
        sim = EcosSimulation(step_size=h, structure=ss)
    if not sim.init(0.0, parameter_set):
        raise RuntimeError("ecos: init failed")
    return record(spec, lambda n: sim.step(1), lambda name: sim.get_real(ident(name)))


if __name__ == "__main__":
    main("run_ecos", run)
