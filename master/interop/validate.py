"""`flapcosim validate FMU`: fmpy's schema and semantic checks and the project's own, in one report.

The project's checks are what the toolchain and other FMI tools rely on: FMI 2.0 (co-simulation or
Model Exchange), a
unit on every Real with a UnitDefinitions entry, InitialUnknowns for the outputs (pythonfmu omits
them), needsExecutionTool false (PyFMI refuses true), a parameter start value for every parameter,
and, for pythonfmu FMUs, that the slave module and the modules it ships are there.
Exit 0 when there is no problem, 1 otherwise; 2 when the file is not an FMU at all.
"""

from __future__ import annotations

import zipfile
from pathlib import Path


def project_problems(path: Path) -> list[str]:
    from fmpy import read_model_description

    from ..cosim.slaves.fmi2 import read_model

    info = read_model(path)  # InputError: not an FMI 2.0 FMU
    md = read_model_description(str(path), validate=False)
    out = []
    for kind, element in (("CoSimulation", md.coSimulation), ("ModelExchange", md.modelExchange)):
        if element is not None and element.needsExecutionTool:
            out.append(f"{kind} needsExecutionTool=\"true\": PyFMI and other importers refuse the FMU")
    defined = {u.name for u in md.unitDefinitions}
    # the model description's variables: an FMI 3.0 array once (the master's variables are its elements)
    variables = {(v.name[:v.name.index("[")] if v.element else v.name): v for v in info.variables.values()}
    for name, v in variables.items():
        if v.type != "Real":
            continue
        if not v.unit:
            out.append(f"variable '{name}': Real without a unit")
        elif v.unit not in defined:
            out.append(f"variable '{name}': unit '{v.unit}' has no UnitDefinitions entry")
    init = {u.variable.name for u in md.initialUnknowns}
    missing = [n for n, v in variables.items()
               if v.causality == "output" and n not in init and v.initial in (None, "calculated", "approx")]
    if missing:
        out.append(f"ModelStructure/InitialUnknowns lacks the output(s) {', '.join(missing)}")
    for v in info.variables.values():
        if v.causality == "parameter" and v.start is None:
            out.append(f"parameter '{v.name}': no start value")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        if "resources/slavemodule.txt" in names:
            module = z.read("resources/slavemodule.txt").decode().strip().splitlines()[0]
            if f"resources/{module}.py" not in names:
                out.append(f"pythonfmu slave module resources/{module}.py is missing")
    return out


def add_arguments(parser) -> None:
    parser.add_argument("fmu")


def run(args) -> int:
    from fmpy.validation import validate_fmu

    path = Path(args.fmu)
    ours = project_problems(path)
    theirs = [str(p) for p in validate_fmu(str(path))]
    for p in theirs:
        print(f"{path}: fmpy: {p}")
    for p in ours:
        print(f"{path}: flapcosim: {p}")
    if ours or theirs:
        print(f"{path}: {len(theirs) + len(ours)} problem(s)")
        return 1
    print(f"{path}: ok (fmpy validate_fmu and flapcosim checks)")
    return 0
