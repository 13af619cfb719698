"""The package's layers, read from the source: every import statement of every module of master/,
those inside functions (the CLI's and verbs' lazy imports) included.

- The generic core (flapcosim.cosim) and the FMU tooling under it (flapcosim.fmutools) import
  none of the paper, sweep or interop packages; fmutools imports nothing of the core either.
- No module imports itself through other modules: the import graph has no cycle.

A string that names a module of the package counts as an import of it too: the CLI imports its
verbs' modules by name (cli.MODULE_VERBS, importlib), the isolation parent rebuilds a child's
exception from its module's name.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "master"  # installed as `flapcosim`
HIGHER = ("flapcosim.paper", "flapcosim.sweeps", "flapcosim.interop", "flapcosim.calibrate", "flapcosim.life")


def _module_names() -> dict[str, Path]:
    names = {}
    for f in PACKAGE.rglob("*.py"):
        parts = ("flapcosim",) + f.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = f
    return names


MODULES = _module_names()


def _imports(name: str, path: Path) -> set[str]:
    """The flapcosim modules `name` imports anywhere in its text (top level or in a function)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module
            # `from P import m` imports module P.m when m is one, else a name of P
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in MODULES:
            targets = [node.value]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:  # `import flapcosim.cosim.fmi as f` -> that module
                t = t.rpartition(".")[0]
            if t and t != name and t.startswith("flapcosim"):
                found.add(t)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _parents(name: str) -> set[str]:
    """Importing flapcosim.a.b runs flapcosim/__init__ and flapcosim/a/__init__ first."""
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def test_the_graph_is_read():
    # the parser sees what we know is there, lazy imports included: a silent parser cannot pass
    assert "flapcosim.cosim.runner" in GRAPH["flapcosim.cosim.run_command"]  # inside run()
    assert "flapcosim.fmutools.project_fmus" in GRAPH["flapcosim.cosim.system"]
    assert "flapcosim.sweeps.pool" in GRAPH["flapcosim.paper.report"]  # inside a function
    assert "flapcosim.paper.report" in GRAPH["flapcosim.cli"]  # by name, in MODULE_VERBS
    assert len(MODULES) > 40


def test_core_imports_no_paper_sweep_or_interop_package():
    bad = [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith(("flapcosim.cosim", "flapcosim.fmutools"))
           for t in ts if t.startswith(HIGHER)]
    bad += [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith("flapcosim.fmutools")
            for t in ts if t.startswith("flapcosim.cosim")]
    assert not bad, "\n".join(bad)


def test_studies_are_not_imported_by_sweeps_or_paper():
    # calibrate is a study on cosim, sweeps and paper: none of them imports it
    bad = [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith(("flapcosim.sweeps", "flapcosim.paper"))
           for t in ts if t.startswith("flapcosim.calibrate")]
    assert "flapcosim.sweeps.points" in GRAPH["flapcosim.calibrate.evaluate"]  # the graph sees it
    assert not bad, "\n".join(bad)


def test_the_life_study_stands_beside_the_paper():
    # life (`flapcosim life`) builds on cosim and sweeps; only the CLI imports it (and the duty study
    # its generic multi-scale loop), and it not the paper
    assert "flapcosim.sweeps.pool" in GRAPH["flapcosim.life.life_command"]
    bad = [f"{m} imports {t}" for m, ts in GRAPH.items() if not m.startswith(("flapcosim.life", "flapcosim.cli"))
           for t in ts if t.startswith("flapcosim.life")
           and not (m.startswith("flapcosim.duty") and t == "flapcosim.life.multiscale")]
    bad += [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith("flapcosim.life")
            for t in ts if t.startswith(("flapcosim.paper", "flapcosim.interop"))]
    assert not bad, "\n".join(bad)


def test_the_duty_study_stands_beside_the_paper():
    # duty (`flapcosim duty`) builds on cosim, the EMA's thermal network and life's multi-scale loop;
    # only the CLI imports it
    assert "flapcosim.life.multiscale" in GRAPH["flapcosim.duty.heating"]
    assert "flapcosim.cosim.runner" in GRAPH["flapcosim.duty.cycles"]
    bad = [f"{m} imports {t}" for m, ts in GRAPH.items() if not m.startswith(("flapcosim.duty", "flapcosim.cli"))
           for t in ts if t.startswith("flapcosim.duty")]
    bad += [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith("flapcosim.duty")
            for t in ts if t.startswith(("flapcosim.paper", "flapcosim.interop", "flapcosim.sweeps", "flapcosim.calibrate"))]
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    # a cycle: a module reachable from itself.  Package __init__ modules hold no imports here,
    # so the edges are the modules' own statements.
    assert all(not GRAPH[p] for m in MODULES for p in _parents(m)), "a package __init__ imports: check it too"
    cycles = set()

    def visit(node, path):
        for nxt in sorted(GRAPH[node]):
            if nxt in path:
                cycle = path[path.index(nxt):]
                i = cycle.index(min(cycle))
                cycles.add(" -> ".join(cycle[i:] + cycle[:i] + [min(cycle)]))
            elif nxt not in done:
                visit(nxt, path + [nxt])
        done.add(node)

    done: set[str] = set()
    for start in sorted(GRAPH):
        if start not in done:
            visit(start, [start])
    assert not cycles, "import cycles:\n" + "\n".join(sorted(cycles))


def _fmpy_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "fmpy")
        elif isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").split(".")[0] == "fmpy":
            found.add(node.module)
    return found


def test_only_the_slaves_talk_fmi():
    # fmpy's FMI bindings and solvers are called from cosim/slaves/ only: the algorithm never knows
    # which kind of slave it steps (interop's validate reads model descriptions and fmpy's checks)
    fmi_api = ("fmpy.fmi1", "fmpy.fmi2", "fmpy.fmi3", "fmpy.sundials", "fmpy.simulation")
    bad = [f"{m} imports {t}" for m, p in MODULES.items() if not m.startswith("flapcosim.cosim.slaves")
           for t in _fmpy_imports(p) if t.startswith(fmi_api) or t == "fmpy" and m.startswith("flapcosim.cosim")]
    assert not bad, "\n".join(bad)
    # and the slaves import of the core only its errors and the core affinity: never the algorithm
    allowed = ("flapcosim.cosim.slaves", "flapcosim.cosim.errors", "flapcosim.cosim.affinity", "flapcosim.fmutools")
    bad = [f"{m} imports {t}" for m, ts in GRAPH.items() if m.startswith("flapcosim.cosim.slaves")
           for t in ts if not t.startswith(allowed)]
    assert not bad, "\n".join(bad)
    assert "flapcosim.cosim.slaves.fmi2" in GRAPH["flapcosim.cosim.slaves.isolation"]  # the parser sees them
