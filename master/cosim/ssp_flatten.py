"""The structure of an SSD flattened: FMU instances `Sub.Element`, connections resolved through
system connectors with their unit conversions and transformations, parameter bindings resolved to
the connectors and variables they name.  `ssp_import.read_ssp` turns it into scenario data.

A value travelling along a connection is carried hop by hop.  A Real is carried as an affine map
of the source's value, (a, b, unit): value = a * x + b, in `unit`; each hop first converts it into
the unit of the connector it reaches (when both units are known and the connection does not
suppress unit conversion), then applies the hop's transformation.  A discrete value is mapped.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

from .errors import InputError
from .scenario import close
from .ssp import NS
from .system import unit_conversion

FMU_TYPE = "application/x-fmu-sharedlibrary"
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
SOURCE_KINDS = {"output", "calculatedParameter"}  # of an FMU variable; inside a system: its inputs
NOT_TYPES = ("ConnectorGeometry", "Annotations")  # the other children of an ssd:Connector
# SSP 2.0's connector types (as FMI 3.0's), read as SSP 1.0's where the rest of the package is SSP 1.0
SSP2_TYPES = {"Float64": "Real", "Float32": "Real", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer",
              "UInt16": "Integer", "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer"}
# ssd:Component implementation -> the interface read_model picks (None: co-simulation where the FMU has it)
IMPLEMENTATIONS = {"any": None, "CoSimulation": "cs", "ModelExchange": "me"}


def _local(el) -> str:
    return el.tag.rsplit("}", 1)[-1]


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _units(el, where: str) -> dict[str, tuple]:
    """ssd:Units / ssv:Units -> name -> (exponents, factor, offset)."""
    out = {}
    for u in el.findall("*/ssc:Unit", NS):
        b = u.find("ssc:BaseUnit", NS)
        b = b.attrib if b is not None else {}
        try:
            exps = tuple(int(b.get(k, 0)) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"))
            out[u.get("name")] = (exps, float(b.get("factor", 1.0)), float(b.get("offset", 0.0)))
        except ValueError:
            raise InputError(f"{where}: Units/Unit {u.get('name')!r}: BaseUnit exponents must be integers, "
                             f"factor and offset numbers") from None
    return out


def _transformation(el, where: str):
    """The transformation element of a Connection or MappingEntry: ("linear", factor, offset),
    ("Boolean" | "Integer" | "Enumeration", {source: target}) or None."""
    for t in el:
        kind = _local(t)
        if kind == "LinearTransformation":
            try:
                return "linear", float(t.get("factor", 1.0)), float(t.get("offset", 0.0))
            except ValueError:
                raise InputError(f"{where}: LinearTransformation: factor and offset must be numbers") from None
        if kind.endswith("MappingTransformation") and kind[:-len("MappingTransformation")] in TYPES:
            vtype = kind[:-len("MappingTransformation")]
            conv = {"Boolean": lambda s: s.strip().lower() in ("true", "1"), "Integer": int}.get(vtype, str)
            try:
                return vtype, {conv(m.get("source")): conv(m.get("target")) for m in t if _local(m) == "MapEntry"}
            except (TypeError, ValueError):
                raise InputError(f"{where}: {kind}: a MapEntry source or target is not a {vtype}") from None
    return None


class Package:
    """One SSD read into flat instances, connections and start values."""

    def __init__(self, pkg: Path, root, root_name: str, where: str):
        self.pkg, self.root_name = pkg, root_name
        self.units = _units(root, where)
        self.problems: list[str] = []
        self.models = {}  # instance -> ModelInfo
        self.declared = {}  # ("c", inst, var) | ("s", system, connector) -> (kind, type, unit)
        self.elements: dict[str, dict[str, str]] = {}  # system path -> element name -> "c" | "s"
        self.edges = {}  # sink node -> (source node, transformation, suppress, where)
        self.bindings = []  # (depth, scope path, scope kind "c" | "s", ParameterBinding, where)
        self.ignored: list[str] = []  # bound names that match no connector or variable (SSP: ignored)

    # -- the structure ------------------------------------------------------------------
    def system(self, el, path: str, where: str):
        self.elements[path] = {}
        if el.find("ssd:SignalDictionaries", NS) is not None:
            self.problems.append(f"{where}/SignalDictionaries: SSP signal dictionaries are not supported:"
                                 f" connect the connectors directly")
        self.connectors(el, ("s", path), where)
        for e in el.findall("ssd:Elements/*", NS):
            name, kind = e.get("name"), _local(e)
            w = f"{where}/{kind} '{name}'"
            if kind == "System":
                self.elements[path][name] = "s"
                self.system(e, _join(path, name), w)
            elif kind == "Component":
                self.elements[path][name] = "c"
                self.component(e, _join(path, name), w)
            else:
                self.problems.append(f"{w}: {kind} is not supported (FMU components and systems only):"
                                     f" connect the connectors directly")
        depth = len(path.split(".")) if path else 0
        for pb in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            self.bindings.append((depth, path, "s", pb, f"{where}/ParameterBinding"))
        for i, c in enumerate(el.findall("ssd:Connections/ssd:Connection", NS)):
            try:
                self.connection(c, path, f"{where}/Connection[{i}]")
            except InputError as e:
                self.problems.extend(e.problems)

    def connectors(self, el, node: tuple, where: str):
        for c in el.findall("ssd:Connectors/ssd:Connector", NS):
            kind, name = c.get("kind"), c.get("name")
            if kind not in ("input", "output", "parameter", "calculatedParameter"):
                self.problems.append(f"{where}/Connector '{name}': kind {kind!r} is not supported"
                                     f" (input, output, parameter, calculatedParameter)")
                continue
            t = next((x for x in c if _local(x) not in NOT_TYPES), None)
            type_ = None if t is None else SSP2_TYPES.get(_local(t), _local(t))
            if t is not None and type_ not in TYPES[:-1]:  # Binary, or SSP 2.0's Clock, Binary ...
                self.problems.append(f"{where}/Connector '{name}': type {_local(t)} is not supported (Real, Integer,"
                                     f" Boolean, String, Enumeration; SSP 2.0's Float64, Float32, Int8 ... UInt64)")
                continue
            self.declared[(*node, name)] = (kind, type_, None if t is None else t.get("unit"))

    def component(self, el, inst: str, where: str):
        from .slaves.fmi2 import read_model

        ctype = el.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            what = {"application/x-ssp-definition": "a referenced SSD", "application/x-ssp-package": "a nested SSP"}
            self.problems.append(f"{where}: type {ctype!r} ({what.get(ctype, 'not an FMU')}) is not supported:"
                                 f" put its system into this SSD as an ssd:System")
            return
        implementation = el.get("implementation", "any")
        if implementation not in IMPLEMENTATIONS:
            self.problems.append(f"{where}: implementation {implementation!r} is not one of"
                                 f" {', '.join(IMPLEMENTATIONS)}")
            return
        try:
            fmu = self.file(el.get("source", ""), where, "an FMU")
            self.models[inst] = read_model(fmu, IMPLEMENTATIONS[implementation])
        except InputError as e:
            self.problems.extend(p if p.startswith(where) else f"{where}: {p}" for p in e.problems)
            return
        self.connectors(el, ("c", inst), where)
        depth = len(inst.split("."))
        for pb in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            self.bindings.append((depth, inst, "c", pb, f"{where}/ParameterBinding"))

    def file(self, src: str, where: str, what: str) -> Path:
        """A file the SSD names: relative to it, inside the package (no URI schemes, no way out)."""
        f = (self.pkg / src).resolve()
        if not src or ":" in src.split("/")[0] or not f.is_file() or self.pkg.resolve() not in f.parents:
            raise InputError(f"{where}: source {src!r} is not {what} in the package")
        return f

    def port(self, node: tuple, where: str) -> tuple[str, str | None, str | None]:
        """(kind, type, unit) of a connector; an FMU's from its variable, the SSD's unit first."""
        if node[0] == "s":
            if node not in self.declared:
                raise InputError(f"{where}: system '{node[1] or self.root_name}' has no connector {node[2]!r}"
                                 f"{close(node[2], [n[2] for n in self.declared if n[:2] == node[:2]])}")
            return self.declared[node]
        m = self.models.get(node[1])
        if m is None:
            raise InputError()  # its FMU failed to load: reported there
        v = m.variables.get(node[2])
        if v is None:
            raise InputError(f"{where}: component '{node[1]}' has no variable {node[2]!r}{close(node[2], m.variables)}")
        unit = (self.declared.get(node) or (None, None, None))[2] or v.unit
        return v.causality, v.type, unit

    def connection(self, c, path: str, where: str):
        ends = []
        for side in ("start", "end"):
            elem, conn = c.get(f"{side}Element"), c.get(f"{side}Connector")
            if elem is None:
                node, inner = ("s", path, conn), True
            elif elem in self.elements[path]:
                node, inner = (self.elements[path][elem], _join(path, elem), conn), False
            else:
                raise InputError(f"{where}: {side}Element {elem!r} is not an element of this system"
                                 f"{close(elem, self.elements[path])}")
            kind = self.port(node, where)[0]
            # an FMU's or sub-system's outputs are sources; a system's own inputs are sources inside it
            ends.append((node, (kind in SOURCE_KINDS) != inner))
        (a, a_src), (b, b_src) = ends
        if a_src == b_src:
            raise InputError(f"{where}: connects two {'sources' if a_src else 'sinks'} ({a[2]!r}, {b[2]!r})")
        src, dst = (a, b) if a_src else (b, a)
        if dst in self.edges:
            raise InputError(f"{where}: '{dst[2]}' already has a source ({self.edges[dst][3]})")
        suppress = c.get("suppressUnitConversion", "false").strip().lower() in ("true", "1")
        self.edges[dst] = (src, _transformation(c, where), suppress, where)

    # -- units ---------------------------------------------------------------------------
    def unit(self, name: str, node: tuple | None, extra=None):
        for table in (extra or {}, self.units, self.models[node[1]].units if node and node[0] == "c" else {}):
            if name in table:
                return table[name]
        return next((m.units[name] for m in self.models.values() if name in m.units), None)

    def convert(self, state, unit, node, suppress, where, extra=None):
        """A Real (a, b, u) -- value = a * x + b in unit u -- taken into `unit` (None: keeps u)."""
        a, b, u = state
        if unit is None:
            return state
        if u is not None and u != unit and not suppress:
            ua, ub = self.unit(u, None, extra), self.unit(unit, node, extra)
            if ua is not None and ub is not None:
                conv = unit_conversion(ua, ub)
                if conv is None:
                    raise InputError(f"{where}: units of different dimensions: [{u}] -> [{unit}]")
                a, b = conv[0] * a, conv[0] * b + conv[1]
        return a, b, unit

    @staticmethod
    def transform(state, tr, vtype: str, where: str):
        """`state` (a Real (a, b, u), or a discrete value) through one transformation."""
        if tr is None:
            return state
        if tr[0] == "linear":
            if vtype != "Real":
                raise InputError(f"{where}: LinearTransformation on {vtype} connectors (Real ones only)")
            a, b, u = state
            return tr[1] * a, tr[1] * b + tr[2], u
        ok = tr[0] == vtype or (tr[0] == "Integer" and vtype == "Enumeration")
        if not ok:
            raise InputError(f"{where}: {tr[0]}MappingTransformation on {vtype} connectors")
        return tr[1].get(state, state)

    # -- values along connections --------------------------------------------------------
    def upstream(self, sink: tuple) -> list:
        """The hops from the origin to `sink`, origin first."""
        hops, node = [], sink
        while node in self.edges and len(hops) <= len(self.edges):
            src, tr, suppress, where = self.edges[node]
            hops.append((src, node, tr, suppress, where))
            node = src
        return hops[::-1]

    def carry(self, value, unit, hops, vtype: str, extra=None):
        """A value (Real: (a, b, unit); discrete: the value) carried over the hops."""
        state = (1.0, 0.0, unit) if vtype == "Real" and value is None else value
        for src, dst, tr, suppress, where in hops:
            if vtype == "Real":
                state = self.convert(state, self.port(dst, where)[2], dst, suppress, where, extra)
            state = self.transform(state, tr, vtype, where)
            extra = None  # a parameter file's units apply to its own values only
        return state

    # -- parameters -----------------------------------------------------------------------
    def parameter_set(self, pb, where: str):
        """[(name, value, unit, type)] of a binding, and the units of its file."""
        if pb.get("type", "application/x-ssp-parameter-set") != "application/x-ssp-parameter-set":
            raise InputError(f"{where}: type {pb.get('type')!r} is not supported (SSP parameter sets, .ssv)")
        if pb.get("sourceBase", "SSD") != "SSD":
            raise InputError(f"{where}: sourceBase {pb.get('sourceBase')!r} is not supported: put the file into the"
                             f" package and name it relative to the SSD")
        if pb.get("source"):
            ps = self.xml(pb.get("source"), where, "a parameter set")
        else:
            ps = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if ps is None:
                raise InputError(f"{where}: neither a source nor an inline ssv:ParameterSet")
        out = []
        for p in ps.findall("ssv:Parameters/ssv:Parameter", NS):
            t = next((x for x in p if _local(x) != "Annotations"), None)
            w = f"{where}/Parameter '{p.get('name')}'"
            if t is None or _local(t) not in TYPES[:-1]:
                raise InputError(f"{w}: type {None if t is None else _local(t)} is not supported (SSP 1.0's Real,"
                                 f" Integer, Boolean, String, Enumeration)")
            kind, text = _local(t), t.get("value")
            conv = {"Real": float, "Integer": int, "Boolean": lambda s: s.strip().lower() in ("true", "1")}
            try:
                out.append((p.get("name"), conv.get(kind, str)(text), t.get("unit"), kind))
            except (TypeError, ValueError):
                raise InputError(f"{w}: ssv:{kind} value {text!r} is not a {kind}") from None
        return out, _units(ps, where)

    def mapping(self, pb, where: str) -> dict[str, list]:
        """source name -> [(target name, transformation, suppress)] of a binding's ParameterMapping."""
        pm = pb.find("ssd:ParameterMapping", NS)
        if pm is None:
            return {}
        w = f"{where}/ParameterMapping"
        if pm.get("type", "application/x-ssp-parameter-mapping") != "application/x-ssp-parameter-mapping":
            raise InputError(f"{w}: type {pm.get('type')!r} is not supported (SSP parameter mappings, .ssm)")
        m = self.xml(pm.get("source"), w, "a parameter mapping") if pm.get("source") else \
            pm.find("ssm:ParameterMapping", NS)
        out: dict[str, list] = {}
        for i, e in enumerate(m.findall("ssm:MappingEntry", NS) if m is not None else ()):
            we = f"{w}/MappingEntry[{i}]"
            suppress = e.get("suppressUnitConversion", "false").strip().lower() in ("true", "1")
            out.setdefault(e.get("source"), []).append((e.get("target"), _transformation(e, we), suppress, we))
        return out

    def xml(self, src: str, where: str, what: str):
        f = self.file(src, where, what)
        try:
            return ET.parse(f).getroot()
        except ET.ParseError as e:
            raise InputError(f"{where}: {src}: malformed XML: {e}") from None

    def resolve(self, name: str, scope: str, kind: str) -> tuple | None:
        """The node a binding's (hierarchical) parameter name names; None if none."""
        if kind == "c":
            return ("c", scope, name) if scope in self.models and name in self.models[scope].variables else None
        if ("s", scope, name) in self.declared:
            return "s", scope, name
        for elem in sorted(self.elements[scope], key=len, reverse=True):
            if name.startswith(f"{elem}."):
                return self.resolve(name[len(elem) + 1:], _join(scope, elem), self.elements[scope][elem])
        return None

    def values(self) -> dict[tuple, tuple]:
        """node -> (value, unit, type, units of its file, where): lower levels first, so higher ones win."""
        out = {}
        for depth, scope, kind, pb, where in sorted(self.bindings, key=lambda b: -b[0]):
            try:
                params, file_units = self.parameter_set(pb, where)
                mapping = self.mapping(pb, where)
                prefix = pb.get("prefix") or ""
                for name, value, unit, vtype in params:
                    w = f"{where}/Parameter '{name}'"
                    for target, tr, suppress, wm in mapping.get(prefix + name, [(prefix + name, None, False, w)]):
                        node = self.resolve(target, scope, kind)
                        if node is None:  # "ignored if no matching variable is found" (SSP 1.0)
                            self.ignored.append(f"{wm.split(': ', 2)[-1]}: {target}")
                            continue
                        ntype = self.port(node, wm)[1] or vtype
                        if tr is None and not suppress:
                            out[node] = (value, unit, vtype, file_units, w)
                        elif ntype == "Real" and vtype in ("Real", "Integer"):  # the target's unit, then tr
                            a, b, u = self.convert((1.0, 0.0, unit), self.port(node, wm)[2], node, suppress,
                                                   wm, file_units)
                            a, b, u = self.transform((a, b, u), tr, "Real", wm)
                            out[node] = (a * value + b, u, "Real", None, wm)
                        else:
                            out[node] = (self.transform(value, tr, ntype, wm), unit, vtype, None, wm)
            except InputError as e:
                self.problems.extend(e.problems)
        return out
