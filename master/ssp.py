"""SSP 1.0 packages: `flapcosim export-ssp` writes one from a scenario; `read_ssp` reads one back.

An .ssp is a zip: SystemStructure.ssd (components with their connectors and units, connections,
parameter values, the default experiment) and the FMUs under resources/.  The step size is not in
core SSP: it goes into the annotations libcosim (`com.opensimulationplatform`, in
ssd:DefaultExperiment) and OMSimulator (`org.openmodelica`, in ssd:System) read.  Master signals have no SSP equivalent: a
constant signal becomes the start value of its input, a time-varying one is refused.

`read_ssp` turns a package (ours or another tool's) into scenario data for `scenario.check`:
the FMUs are extracted into the cache, parameter bindings on inputs become constant master inputs,
everything else becomes parameters.  The algorithm is Jacobi (what libcosim's fixed-step master does).
"""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from .errors import InputError

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
for _p, _uri in NS.items():
    ET.register_namespace(_p, _uri)  # libcosim matches the prefixes literally ("ssd:System")

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
SSD = "SystemStructure.ssd"
PARAMETER_SET = "parameters"


def _q(tag: str) -> str:
    prefix, _, name = tag.partition(":")
    return f"{{{NS[prefix]}}}{name}"


def _num(v) -> str:
    return repr(float(v))


# -- export ------------------------------------------------------------------------------

def _typed(parent, value, unit=None):
    """<ssv:Real value=...>, <ssv:Integer ...>, <ssv:Boolean ...>, <ssv:String ...>."""
    if isinstance(value, bool):
        ET.SubElement(parent, _q("ssv:Boolean"), value="true" if value else "false")
    elif isinstance(value, int):
        ET.SubElement(parent, _q("ssv:Integer"), value=str(value))
    elif isinstance(value, float):
        attrs = {"value": _num(value)}
        if unit:
            attrs["unit"] = unit
        ET.SubElement(parent, _q("ssv:Real"), attrs)
    else:
        ET.SubElement(parent, _q("ssv:String"), value=str(value))


def build_ssd(sc, system) -> tuple[ET.Element, dict[str, Path]]:
    """The SystemStructure.ssd of a described scenario, and the FMU files it names (resources/...)."""
    problems = []
    start_values: dict[str, dict[str, object]] = {inst: dict(spec["parameters"]) for inst, spec in sc.fmus.items()}
    for mi in system.master_inputs:
        target = f"{mi.dst}.{mi.var.name}"
        if mi.spec.get("signal") != "constant":
            problems.append(f"{sc.file}: inputs.\"{target}\": a {mi.spec.get('signal')} signal cannot be expressed"
                            f" in SSP (only constant master inputs are exported, as start values)")
            continue
        start_values[mi.dst][mi.var.name] = float(mi.spec.get("value", 0.0))
    # the SSP masters that read the step size (libcosim, Ecos, OMSimulator) step Jacobi and hold inputs
    if sc.experiment.algorithm != "jacobi":
        problems.append(f"{sc.file}: experiment.algorithm: {sc.experiment.algorithm!r} cannot be expressed in SSP"
                        f" (SSP masters step Jacobi): use algorithm = \"jacobi\"")
    if sc.experiment.extrapolation:
        problems.append(f"{sc.file}: experiment.extrapolation: SSP masters hold inputs: use extrapolation = 0")
    if problems:
        raise InputError(*problems)

    root = ET.Element(_q("ssd:SystemStructureDescription"), version="1.0", name=sc.name,
                      generationTool="flapcosim")
    sys_el = ET.SubElement(root, _q("ssd:System"), name=sc.name)
    elements = ET.SubElement(sys_el, _q("ssd:Elements"))
    resources: dict[str, Path] = {}
    used_units: dict[str, tuple] = {}
    connected = {(c.src, c.src_var.name) for c in system.connections} | \
                {(c.dst, c.dst_var.name) for c in system.connections}
    for inst in system.order:
        m = system.models[inst]
        res = f"resources/{m.identifier}.fmu"
        if res in resources and resources[res] != m.path and m.sha256 != _sha(resources[res]):
            res = f"resources/{inst}_{m.identifier}.fmu"  # two different FMUs with one identifier
        resources[res] = m.path
        comp = ET.SubElement(elements, _q("ssd:Component"), name=inst, source=res,
                             type="application/x-fmu-sharedlibrary")
        conns = ET.SubElement(comp, _q("ssd:Connectors"))
        for v in m.variables.values():
            is_port = v.causality in ("input", "output")
            if not (is_port or (inst, v.name) in connected or v.name in start_values[inst]):
                continue
            kind = v.causality if v.causality in ("input", "output", "parameter") else "parameter"
            c = ET.SubElement(conns, _q("ssd:Connector"), name=v.name, kind=kind)
            if v.type == "Real":
                ET.SubElement(c, _q("ssc:Real"), {"unit": v.unit} if v.unit else {})
                if v.unit and v.unit in m.units:
                    used_units.setdefault(v.unit, m.units[v.unit])
            else:
                ET.SubElement(c, _q({"Integer": "ssc:Integer", "Boolean": "ssc:Boolean",
                                     "Enumeration": "ssc:Integer"}.get(v.type, "ssc:String")))
        if start_values[inst]:
            pb = ET.SubElement(ET.SubElement(comp, _q("ssd:ParameterBindings")), _q("ssd:ParameterBinding"))
            ps = ET.SubElement(ET.SubElement(pb, _q("ssd:ParameterValues")), _q("ssv:ParameterSet"),
                               version="1.0", name=PARAMETER_SET)
            params = ET.SubElement(ps, _q("ssv:Parameters"))
            for name, value in start_values[inst].items():
                v = m.variables[name]
                value = float(value) if v.type == "Real" else value
                _typed(ET.SubElement(params, _q("ssv:Parameter"), name=name), value,
                       v.unit if v.type == "Real" else None)
    cons = ET.SubElement(sys_el, _q("ssd:Connections"))
    for c in system.connections:
        ET.SubElement(cons, _q("ssd:Connection"), startElement=c.src, startConnector=c.src_var.name,
                      endElement=c.dst, endConnector=c.dst_var.name)
    exp = sc.experiment
    ann = ET.SubElement(sys_el, _q("ssd:Annotations"))
    oms = ET.SubElement(ET.SubElement(ann, _q("ssc:Annotation"), type="org.openmodelica"), _q("oms:Annotations"))
    ET.SubElement(ET.SubElement(oms, _q("oms:SimulationInformation")), _q("oms:FixedStepMaster"),
                  description="oms-ma", stepSize=_num(exp.step))
    if used_units:
        units = ET.SubElement(root, _q("ssd:Units"))
        for name, (exps, factor) in used_units.items():
            u = ET.SubElement(units, _q("ssc:Unit"), name=name)
            attrs = {b: str(e) for b, e in zip(BASE, exps) if e}
            if factor != 1.0:
                attrs["factor"] = _num(factor)
            ET.SubElement(u, _q("ssc:BaseUnit"), attrs)
    de = ET.SubElement(root, _q("ssd:DefaultExperiment"), startTime=_num(exp.start), stopTime=_num(exp.stop))
    osp = ET.SubElement(ET.SubElement(de, _q("ssd:Annotations")), _q("ssc:Annotation"),
                        type="com.opensimulationplatform")  # libcosim >= 0.7 reads it here, and only here
    ET.SubElement(ET.SubElement(osp, _q("osp:Algorithm")), _q("osp:FixedStepAlgorithm"), baseStepSize=_num(exp.step))
    return root, resources


def _sha(path: Path) -> str:
    from .fmi import sha256_of

    return sha256_of(path)


def export(sc, out: Path) -> Path:
    from .system import describe

    system = describe(sc)
    root, resources = build_ssd(sc, system)
    ET.indent(root)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD, ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for res, path in resources.items():
            z.write(path, res)
    tmp.replace(out)
    return out


# -- import ------------------------------------------------------------------------------

def _extract(path: Path) -> Path:
    """The package unpacked once per content hash into the cache."""
    import os
    import shutil
    import tempfile
    import zlib

    from .project_fmus import cache_dir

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


def _value(el, where: str):
    for kind, conv in (("Real", float), ("Integer", int), ("Boolean", lambda s: s.strip().lower() in ("true", "1")),
                       ("String", str)):
        t = el.find(f"ssv:{kind}", NS)
        if t is not None:
            if t.get("value") is None:
                raise InputError(f"{where}: ssv:{kind} without a value")
            try:
                return conv(t.get("value"))
            except ValueError:
                raise InputError(f"{where}: ssv:{kind} value {t.get('value')!r} is not a {kind}") from None
    raise InputError(f"{where}: unsupported parameter type (Real, Integer, Boolean, String are supported)")


def _parameter_sets(comp, pkg: Path, where: str) -> dict:
    values = {}
    for i, pb in enumerate(comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)):
        w = f"{where}/ParameterBinding[{i}]"
        if pb.get("prefix"):
            raise InputError(f"{w}: prefix is not supported")
        if pb.find("ssd:ParameterMapping", NS) is not None:
            raise InputError(f"{w}: ParameterMapping is not supported")
        src = pb.get("source")
        if src:
            f = (pkg / src).resolve()
            if not f.is_file() or pkg.resolve() not in f.parents:
                raise InputError(f"{w}: source {src!r} is not a file in the package")
            try:
                ps = ET.parse(f).getroot()
            except ET.ParseError as e:
                raise InputError(f"{w}: {src}: malformed XML: {e}") from None
        else:
            ps = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if ps is None:
                raise InputError(f"{w}: neither a source nor inline ssv:ParameterSet")
        for p in ps.findall("ssv:Parameters/ssv:Parameter", NS):
            values[p.get("name")] = _value(p, f"{w}/Parameter '{p.get('name')}'")
    return values


STEP_ANNOTATIONS = (  # (element to search from, path, attribute): libcosim >= 0.7, older OSP, OMSimulator
    ("ssd:DefaultExperiment", "ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']/"
     "osp:Algorithm/osp:FixedStepAlgorithm", "baseStepSize"),
    ("ssd:System", "ssd:Annotations/ssc:Annotation[@type='org.open-simulation-platform']/"
     "osp:SimulationInformation/osp:FixedStepMaster", "stepSize"),
    ("ssd:System", "ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/"
     "oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", "stepSize"),
)


def _step(root, file: Path) -> float | None:
    for top, path, attr in STEP_ANNOTATIONS:
        el = root.find(f"{top}/{path}", NS)
        if el is not None and el.get(attr):
            try:
                return float(el.get(attr))
            except ValueError:
                raise InputError(f"{file}: {SSD}: {path.rsplit('/', 1)[-1]} {attr} {el.get(attr)!r} is not a number") \
                    from None
    return None


def read_ssp(path: Path) -> dict:
    """Scenario data (as `scenario.check` takes it) from an SSP package."""
    from .fmi import read_model

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such SSP package")
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an SSP package (not a zip archive)")
    pkg = _extract(path)
    try:
        root = ET.parse(pkg / SSD).getroot()
    except FileNotFoundError:
        raise InputError(f"{path}: no {SSD} in the package") from None
    except ET.ParseError as e:
        raise InputError(f"{path}: {SSD}: malformed XML: {e}") from None
    if root.tag != _q("ssd:SystemStructureDescription"):
        raise InputError(f"{path}: {SSD}: root is {root.tag}, not ssd:SystemStructureDescription (SSP 1.0)")
    sys_el = root.find("ssd:System", NS)
    if sys_el is None:
        raise InputError(f"{path}: {SSD}: no ssd:System")
    where = f"{path}: {SSD}: System '{sys_el.get('name')}'"

    fmus, inputs, problems = {}, {}, []
    for comp in sys_el.findall("ssd:Elements/*", NS):
        name = comp.get("name")
        w = f"{where}/Component '{name}'"
        if comp.tag != _q("ssd:Component"):
            problems.append(f"{where}: element {comp.tag.split('}')[-1]} '{name}' is not supported"
                            f" (only FMU components, no sub-systems)")
            continue
        ctype = comp.get("type", "application/x-fmu-sharedlibrary")
        if ctype != "application/x-fmu-sharedlibrary":
            problems.append(f"{w}: type {ctype!r} is not supported (FMUs only)")
            continue
        src = comp.get("source", "")
        fmu = (pkg / src).resolve()
        if not src or not fmu.is_file() or pkg.resolve() not in fmu.parents:
            problems.append(f"{w}: source {src!r} is not an FMU in the package")
            continue
        try:
            info = read_model(fmu)
            values = _parameter_sets(comp, pkg, w)
        except InputError as e:
            problems.extend(e.problems)
            continue
        params = {}
        for var, value in values.items():
            v = info.variables.get(var)
            if v is not None and v.causality == "input" and v.type == "Real":
                inputs[f"{name}.{var}"] = {"signal": "constant", "value": float(value)}
            else:
                params[var] = value  # unknown names are reported by system.describe
        fmus[name] = {"fmu": str(fmu), "parameters": params}

    connections = []
    for i, c in enumerate(sys_el.findall("ssd:Connections/ssd:Connection", NS)):
        a, b = c.get("startElement"), c.get("endElement")
        if not a or not b:
            problems.append(f"{where}/Connection[{i}]: connections to the system's own connectors are not supported")
            continue
        if c.find("ssc:LinearTransformation", NS) is not None or c.find("ssc:MapTransformation", NS) is not None:
            problems.append(f"{where}/Connection[{i}]: transformations are not supported")
            continue
        connections.append({"from": f"{a}.{c.get('startConnector')}", "to": f"{b}.{c.get('endConnector')}"})

    experiment = {"algorithm": "jacobi"}
    step = _step(root, path)
    if step is None:
        problems.append(f"{path}: {SSD}: no step size (a com.opensimulationplatform FixedStepAlgorithm"
                        f" baseStepSize or an OMSimulator FixedStepMaster stepSize annotation)")
    else:
        experiment["step"] = step
    de = root.find("ssd:DefaultExperiment", NS)
    for attr, key in (("startTime", "start"), ("stopTime", "stop")):
        if de is not None and de.get(attr) is not None:
            try:
                experiment[key] = float(de.get(attr))
            except ValueError:
                problems.append(f"{path}: {SSD}: DefaultExperiment {attr} {de.get(attr)!r} is not a number")
    if problems:
        raise InputError(*problems)
    data = {"name": root.get("name") or path.stem, "experiment": experiment, "fmus": fmus,
            "connections": connections}
    if inputs:
        data["inputs"] = inputs
    return data


# -- CLI -------------------------------------------------------------------------------------

def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="scenario file (TOML)")
    parser.add_argument("--out", required=True, help="the .ssp file to write")
    parser.add_argument("--set", action="append", metavar="INSTANCE.VARIABLE=VALUE", help="override a parameter")


def run(args) -> int:
    from .cli import _parse_set
    from .scenario import load

    if not args.out.endswith(".ssp"):
        raise InputError(f"flapcosim export-ssp: --out {args.out!r}: expected a file name ending in .ssp")
    sc = load(args.scenario, _parse_set(args.set))
    out = export(sc, Path(args.out))
    print(out)
    return 0
