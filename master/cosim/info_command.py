"""`flapcosim info FMU`: an FMU's variables, capabilities and sampled inputs."""

from __future__ import annotations

from pathlib import Path


def add_arguments(p) -> None:
    p.add_argument("fmu")


def run(a) -> int:
    from .slaves.fmi2 import read_model

    m = read_model(Path(a.fmu))
    print(f"{m.path}\n  model {m.model_name} (identifier {m.identifier}), FMI {m.fmi_version}, "
          f"{m.generation_tool or 'unknown tool'}")
    names = {"cs": "co-simulation", "me": "Model Exchange"}
    print("  interfaces: " + ", ".join(names[k] + (" (used by default)" if k == m.interface and len(m.interfaces) > 1
                                                   else "") for k in m.interfaces)
          + (f"; {m.n_states} continuous states, {m.n_indicators} event indicators" if "me" in m.interfaces else ""))
    print("  capabilities: " + ", ".join(f"{k}={'yes' if v else 'no'}" for k, v in m.capabilities.items()))
    if m.sampled_inputs:
        print("  sampled at each step's start (held at t_n under extrapolation): " + ", ".join(m.sampled_inputs))
    if m.arrays:
        print("  arrays (one variable per element, row-major): " + ", ".join(
            f"{name}[{','.join(map(str, shape))}]" for name, shape in m.arrays.items()))
    rows = [("name", "causality", "variability", "type", "unit", "start", "description")]
    for v in m.variables.values():
        rows.append((v.name, v.causality, v.variability, v.fmi_type or v.type, v.unit or "",
                     "" if v.start is None else str(v.start), v.description or ""))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    for r in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(r[:6], widths)) + "  " + r[6])
    return 0
