"""Child process: run a coupled system in Ecos (ecospy) and write the outputs to a JSON file.

    python run_ecos.py SPEC.json OUT.json

SPEC as for run_libcosim.py ({"step", "steps", "fmus", "connections", "initial", "record"}, or
"ssp" with "instances").  Initial values go in as a named parameter set, which Ecos applies during
initialisation (unnamed sets are silently ignored).  One row per step, read after the step.
Ends with os._exit: teardown of the native libraries can crash after the work is done.
"""

import json
import os
import sys


def main(spec_file, out_file):
    from ecospy import EcosSimulation, EcosSimulationStructure

    spec = json.load(open(spec_file))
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
    out = {"time": []}
    out.update({name: [] for name in spec["record"]})
    for _ in range(spec["steps"]):
        out["time"].append(sim.step(1))
        for name in spec["record"]:
            out[name].append(sim.get_real(ident(name)))
    with open(out_file, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    code = 0
    try:
        main(sys.argv[1], sys.argv[2])
    except Exception as e:  # report, then leave without teardown
        print(f"run_ecos: {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
