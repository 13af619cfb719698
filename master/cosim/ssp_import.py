"""`flapcosim run FILE.ssp` and `check`: an SSP 1.0 package, or its unzipped folder, as scenario data.

What other tools write is read, not only what `export-ssp` writes:
- Nested ssd:Systems are flattened: instances are named `Sub.Element`, and a connection that runs
  through system connectors becomes one connection from the FMU output to the FMU input.
- Along that path every hop converts units (the connectors' units, SSP 1.0 5.3.4: from the SSD's
  ssd:Units or the FMU's UnitDefinitions; not with suppressUnitConversion) and applies its
  transformation: factor/offset for Real, a value map for Integer, Boolean and Enumeration.  The
  path's composition is what the scenario's connection gets (`factor`/`offset`, `map`).
- ParameterBindings of components and systems (inline ssv:ParameterSet or .ssv files, with an
  optional prefix and an .ssm ParameterMapping with its transformations) give start values; a value
  bound to a system connector reaches the FMU variables it is connected to.  Higher levels win
  over lower ones, later bindings over earlier ones (SSP 1.0 ParameterBinding).  A value for a Real
  input becomes a constant master input, any other a parameter.
- The step: `--step`, else a step-size annotation (libcosim's, OMSimulator's), else the smallest
  DefaultExperiment stepSize of the FMUs; run.json's `scenario.ssp.step_from` says which.
The algorithm is Jacobi (what libcosim's fixed-step master does).  What is not supported (signal
dictionaries, referenced SSDs/SSPs, model-exchange FMUs, inout connectors, ...) is an InputError
naming the element and its path in the SSD.
"""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from .errors import InputError
from .scenario import close
from .ssp import NS, SSD, q
from .ssp_flatten import Package

STEP_ANNOTATIONS = (  # (element to search from, path, attribute): libcosim >= 0.7, older OSP, OMSimulator
    ("ssd:DefaultExperiment", "ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']/"
     "osp:Algorithm/osp:FixedStepAlgorithm", "baseStepSize"),
    ("ssd:System", "ssd:Annotations/ssc:Annotation[@type='org.open-simulation-platform']/"
     "osp:SimulationInformation/osp:FixedStepMaster", "stepSize"),
    ("ssd:System", "ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/"
     "oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", "stepSize"),
)


def _extract(path: Path) -> Path:
    """The package unpacked once per content hash into the cache."""
    import os
    import shutil
    import tempfile
    import zlib

    from ..fmutools.project_fmus import cache_dir

    h = hashlib.sha256(path.read_bytes()).hexdigest()[:20]
    target = cache_dir() / "ssp" / h
    if not (target / SSD).is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".x-", dir=target.parent))
        try:
            with zipfile.ZipFile(path) as z:
                for name in z.namelist():
                    if name.startswith("/") or ".." in Path(name).parts:
                        raise InputError(f"{path}: unsafe member name {name!r}")
                z.extractall(tmp)
        except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, ValueError) as e:
            shutil.rmtree(tmp, ignore_errors=True)
            raise InputError(f"{path}: damaged SSP package: {e}") from None
        except InputError:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        try:
            os.rename(tmp, target)
        except OSError:  # another process won the race
            shutil.rmtree(tmp, ignore_errors=True)
    return target


def _step(root, file: Path) -> tuple[float, str] | None:
    for top, path, attr in STEP_ANNOTATIONS:
        el = root.find(f"{top}/{path}", NS)
        if el is not None and el.get(attr):
            try:
                return float(el.get(attr)), f"{SSD}: {path.rsplit('/', 1)[-1]} {attr}"
            except ValueError:
                raise InputError(f"{file}: {SSD}: {path.rsplit('/', 1)[-1]} {attr} {el.get(attr)!r} is not a number") \
                    from None
    return None


def _fmu_step(models: dict) -> tuple[float, str] | None:
    steps = [(m.default_step, f"DefaultExperiment stepSize of '{inst}' ({m.path.name})")
             for inst, m in models.items() if m.default_step is not None]
    return min(steps) if steps else None


def read_ssp(path: Path, step: float | None = None) -> dict:
    """Scenario data (as `scenario.check` takes it) from an SSP package or its unzipped folder."""
    path = Path(path)
    if path.is_dir():
        pkg = path
    elif not path.is_file():
        raise InputError(f"{path}: no such SSP package")
    elif not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an SSP package (not a zip archive)")
    else:
        pkg = _extract(path)
    try:
        root = ET.parse(pkg / SSD).getroot()
    except FileNotFoundError:
        raise InputError(f"{path}: no {SSD} in the package") from None
    except ET.ParseError as e:
        raise InputError(f"{path}: {SSD}: malformed XML: {e}") from None
    if root.tag != q("ssd:SystemStructureDescription"):
        raise InputError(f"{path}: {SSD}: root is {root.tag}, not ssd:SystemStructureDescription (SSP 1.0)")
    sys_el = root.find("ssd:System", NS)
    if sys_el is None:
        raise InputError(f"{path}: {SSD}: no ssd:System")
    p = Package(pkg, root, sys_el.get("name") or "", f"{path}: {SSD}")
    p.system(sys_el, "", f"{path}: {SSD}: System '{p.root_name}'")
    if p.problems:
        raise InputError(*p.problems)

    bound = p.values()
    fmus = {inst: {"fmu": str(m.path), "parameters": {}} for inst, m in p.models.items()}
    for inst, m in p.models.items():
        if m.interface == "me":  # a Model Exchange component (implementation, or an FMU with ME only)
            fmus[inst]["interface"] = "me"
    connections, inputs, connected = [], {}, set()
    for node in [n for n in p.edges if n[0] == "c"]:  # in the SSD's order
        hops = p.upstream(node)
        if hops[0][0][0] == "c":  # from an FMU output
            connected.add(node)
            try:
                connections.append(_connection(p, hops[0][0], node, hops))
            except InputError as e:
                p.problems.extend(e.problems)
    for inst, m in p.models.items():
        for v in m.variables.values():
            node = ("c", inst, v.name)
            hops = [] if node in connected else p.upstream(node)
            origin = hops[0][0] if hops else node
            # a value bound to the variable itself, or to the system connector it is connected to
            src = next((n for n in (origin, node) if n in bound), None)
            if node in connected or src is None:
                continue
            try:
                value = _bound_value(p, bound[src], node, v, hops if src == origin else [])
            except InputError as e:
                p.problems.extend(e.problems)
                continue
            if v.causality == "input" and v.type == "Real":
                inputs[f"{inst}.{v.name}"] = {"signal": "constant", "value": float(value)}
            else:
                fmus[inst]["parameters"][v.name] = value  # wrong names and types: system.describe

    experiment, ssp_info = {"algorithm": "jacobi"}, {"package": str(path)}
    found = (step, "--step") if step is not None else _step(root, path) or _fmu_step(p.models)
    if found is None:
        p.problems.append(f"{path}: {SSD}: no step size: neither a step-size annotation (libcosim's"
                          f" FixedStepAlgorithm baseStepSize, OMSimulator's FixedStepMaster stepSize) nor a"
                          f" DefaultExperiment stepSize in an FMU: pass --step")
    else:
        experiment["step"], ssp_info["step_from"] = found
    de = root.find("ssd:DefaultExperiment", NS)
    for attr, key in (("startTime", "start"), ("stopTime", "stop")):
        if de is not None and de.get(attr) is not None:
            try:
                experiment[key] = float(de.get(attr))
            except ValueError:
                p.problems.append(f"{path}: {SSD}: DefaultExperiment {attr} {de.get(attr)!r} is not a number")
    if p.problems:
        raise InputError(*p.problems)
    if p.ignored:
        ssp_info["ignored_parameters"] = p.ignored
    data = {"name": root.get("name") or path.stem, "experiment": experiment, "fmus": fmus,
            "connections": connections, "ssp": ssp_info}
    if inputs:
        data["inputs"] = inputs
    return data


def _bound_value(p: Package, bound: tuple, node: tuple, v, hops):
    """The start value a variable gets from a binding, carried over `hops` from a system connector."""
    value, unit, vtype, file_units, where = bound
    if v.type == "Real" and vtype in ("Real", "Integer"):
        a, b, u = p.carry(None, unit, hops, "Real", file_units)
        a, b, _ = p.convert((a, b, u), p.port(node, where)[2], node, False, where, None if hops else file_units)
        return a * value + b
    value = p.carry(value, unit, hops, v.type)
    if v.type == "Enumeration" and isinstance(value, str):
        if value not in (v.items or {}):
            raise InputError(f"{where}: {value!r} is not an item of '{node[1]}.{v.name}'{close(value, v.items or {})}")
        value = v.items[value]
    return value


def _connection(p: Package, origin: tuple, sink: tuple, hops) -> dict:
    """The scenario connection for an FMU output reaching the input `sink` over `hops`."""
    src_var = p.models[origin[1]].variables[origin[2]]
    v = p.models[sink[1]].variables[sink[2]]
    where = hops[-1][4]
    if src_var.causality == "calculatedParameter":
        raise InputError(f"{where}: connections from calculatedParameters are not supported")
    c = {"from": f"{origin[1]}.{origin[2]}", "to": f"{sink[1]}.{sink[2]}"}
    if src_var.type == "Real":
        a, b, _ = p.carry(None, p.port(origin, where)[2], hops, "Real")
        if (a, b) != (1.0, 0.0) or src_var.unit != v.unit:
            c["factor"], c["offset"] = a, b
        return c
    if src_var.type == "Enumeration" and any(h[2] and h[2][0] == "Enumeration" for h in hops):
        names = {val: name for name, val in (src_var.items or {}).items()}
        pairs = []
        for x, name in names.items():
            out = p.carry(name, None, hops, "Enumeration")
            if out not in (v.items or {}):
                raise InputError(f"{where}: item {out!r} (from '{c['from']}' = {name}) is not an item of"
                                 f" '{c['to']}'{close(str(out), v.items or {})}")
            pairs.append([x, v.items[out]])
    else:
        domain = {True, False} if src_var.type == "Boolean" else {k for h in hops if h[2] for k in h[2][1]}
        pairs = [[x, p.carry(x, None, hops, src_var.type)] for x in sorted(domain)]
    pairs = [pair for pair in pairs if pair[0] != pair[1]]
    if pairs:
        c["map"] = pairs
    return c
