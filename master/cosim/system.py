"""The system of a scenario: FMU instances, their variables, connections, master inputs.

`describe` reads every FMU's model description and checks the scenario against
it (variables, causalities, types, units, one source per input), collecting
every problem before raising.  `instantiate` then creates the slaves and applies
start values in the two FMI phases.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..fmutools import project_fmus
from .errors import InputError, SimulationError
from .slaves.base import Slave, open_slave
from .slaves.fmi2 import ModelInfo, Variable, read_model
from .scenario import Scenario, close, is_fmu_path, key_path, split_ref
from .signals import make_signal


@dataclass
class Connection:
    src: str  # instance
    src_var: Variable
    dst: str
    dst_var: Variable
    where: str  # key path in the scenario, for messages
    factor: float = 1.0  # Real: the input gets factor * output + offset
    offset: float = 0.0
    mapping: dict | None = None  # Integer, Enumeration, Boolean: output value -> input value (others pass)

    @property
    def label(self) -> str:
        return f"{self.src}.{self.src_var.name} -> {self.dst}.{self.dst_var.name}"

    @property
    def linear(self) -> bool:
        return self.factor != 1.0 or self.offset != 0.0

    def apply(self, value):
        """The value the input gets for the output's `value`."""
        if self.mapping is not None:
            return self.mapping.get(value, value)
        return self.factor * value + self.offset if self.linear else value


class TransformedPort:
    """A slave's Real inputs written as factor * value + offset (connection transformations).

    `values` is the slave's slice of the master's U vector, in the units of the outputs they come
    from; the FMU gets the transformed copy.  Master signals in the same slice have factor 1, offset 0.
    """

    def __init__(self, slave: Slave, vrs: list[int], values: np.ndarray, factor, offset):
        self.values = values
        self.factor = np.asarray(factor, float)
        self.offset = np.asarray(offset, float)
        self._out = np.empty(len(vrs))
        self._port = slave.real_port(vrs, self._out)

    def write(self):
        np.multiply(self.values, self.factor, out=self._out)
        self._out += self.offset
        self._port.write()


@dataclass
class MasterInput:
    dst: str
    var: Variable
    signal: object  # callable t -> value
    spec: dict


@dataclass
class System:
    scenario: Scenario
    models: dict[str, ModelInfo]
    connections: list[Connection]
    master_inputs: list[MasterInput]
    recorded: list[tuple[str, Variable]]
    order: list[str]
    sampled: dict[str, set]  # instance -> inputs it samples at the step's start (held at t_n)
    slaves: dict[str, Slave] = field(default_factory=dict)
    # one line each, said once per run by the CLI ("flapcosim: note: ..." / "warning: ...") and kept in run.json
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def warn(self, text: str) -> None:
        if text not in self.warnings:
            self.warnings.append(text)

    def free(self):
        for s in self.slaves.values():
            s.free()
        self.slaves.clear()


def resolve_fmu(ref: str, where: str) -> Path:
    """A path to an FMU file for a scenario's `fmu = ...` (project FMUs are built on demand)."""
    if is_fmu_path(ref):
        return Path(ref)
    if ref not in project_fmus.REGISTRY:
        raise InputError(f"{where}: {ref!r} is neither a project FMU ({', '.join(project_fmus.REGISTRY)})"
                         f" nor a path to an .fmu file{close(ref, project_fmus.REGISTRY)}")
    if not project_fmus.available(project_fmus.REGISTRY[ref]):
        raise InputError(f"{where}: project FMU {ref!r} has no sources in this installation")
    try:
        return project_fmus.ensure(ref)
    except project_fmus.fmubuild.BuildError as e:
        raise InputError(f"{where}: {e}") from None


def effective_initial(v: Variable) -> str | None:
    """FMI 2.0 default of the `initial` attribute (spec table in 2.2.7)."""
    if v.initial:
        return v.initial
    if v.variability == "constant" or v.causality == "parameter":
        return "exact"
    if v.causality in ("output", "local", "calculatedParameter"):
        return "calculated"
    return None


def settable_before_init(v: Variable) -> bool:
    return v.variability != "constant" and effective_initial(v) in ("exact", "approx")


def _array_elements(name: str, shape: tuple[int, ...], value, where: str, problems: list) -> dict:
    """A whole array's value (a list, nested row by row for more dimensions) as {element name: value}."""
    import math

    from .slaves.fmi2 import element_names

    flat = list(value) if isinstance(value, (list, tuple)) else None
    while flat is not None and any(isinstance(x, (list, tuple)) for x in flat):
        flat = [y for x in flat for y in (x if isinstance(x, (list, tuple)) else [x])]
    if flat is None or len(flat) != math.prod(shape):
        problems.append(f"{where}: the array '{name}' has shape {list(shape)}: expected a list of"
                        f" {math.prod(shape)} values, got {value!r}")
        return {}
    return dict(zip(element_names(name, shape), flat))


def type_problem(v: Variable, value) -> str | None:
    ok = {
        "Real": isinstance(value, (int, float)) and not isinstance(value, bool),
        "Integer": isinstance(value, int) and not isinstance(value, bool),
        "Enumeration": isinstance(value, int) and not isinstance(value, bool),
        "Boolean": isinstance(value, bool),
        "String": isinstance(value, str),
    }.get(v.type, False)
    if ok:
        return None
    return f"{v.type} variable, got {type(value).__name__} {value!r}"


def units_compatible(a: ModelInfo, va: Variable, b: ModelInfo, vb: Variable, same_dimension=False) -> bool:
    """Equal units (or undefined ones); with `same_dimension`, any two units of one dimension."""
    if not va.unit or not vb.unit or va.unit == vb.unit:
        return True
    ua, ub = a.units.get(va.unit), b.units.get(vb.unit)
    if ua is None or ub is None:  # names differ and at least one is undefined: cannot tell, accept
        return True
    if same_dimension:
        return ua[0] == ub[0]
    return ua[0] == ub[0] and abs(ua[1] - ub[1]) <= 1e-12 * abs(ua[1]) and ua[2] == ub[2]


def unit_conversion(src: tuple, dst: tuple) -> tuple[float, float] | None:
    """(factor, offset) taking a value in unit `src` to unit `dst` (each (exponents, factor, offset)),
    None if their dimensions differ.  SI value = factor * value + offset (FMI 2.0 and SSP 1.0 BaseUnit)."""
    if tuple(src[0]) != tuple(dst[0]):
        return None
    if src[1:] == dst[1:]:
        return 1.0, 0.0
    return src[1] / dst[1], (src[2] - dst[2]) / dst[1]


def _transform_problem(tr: dict, sv: Variable) -> str | None:
    """What is wrong with a connection's factor/offset/map for an output of sv's type."""
    if "map" in tr:
        if sv.type not in ("Integer", "Enumeration", "Boolean"):
            return f"map: a {sv.type} connection takes factor and offset, not map"
        want = bool if sv.type == "Boolean" else int
        for k, v in tr["map"]:
            if not (type(k) is want and type(v) is want):
                return f"map: expected pairs of {'booleans' if want is bool else 'integers'} for a {sv.type}" \
                       f" connection, got [{k!r}, {v!r}]"
    elif sv.type != "Real":
        return f"factor/offset: apply to Real connections, '{sv.name}' is {sv.type} (use map)"
    return None


def missing_capabilities(exp, models: dict[str, ModelInfo]) -> dict[str, list[tuple[str, str]]]:
    """instance -> [(capability, the experiment key that needs it)] the FMU does not declare."""
    needs = []
    if exp.adaptive:
        why = 'experiment.step_control = "adaptive" needs'
        needs += [("canGetAndSetFMUstate", f"{why} (a rejected step is rolled back)"),
                  ("canHandleVariableCommunicationStepSize", why)]
    if exp.iterations > 1:
        needs.append(("canGetAndSetFMUstate",
                      f"experiment.iterations = {exp.iterations} needs (every pass restarts from the saved state)"))
    out = {}
    for inst, m in models.items():
        seen, miss = set(), []
        for cap, why in needs:
            if not m.capabilities.get(cap) and cap not in seen:
                seen.add(cap)
                miss.append((cap, why))
        if miss:
            out[inst] = miss
    return out


def describe(sc: Scenario) -> System:
    problems: list[str] = []
    f = sc.file

    models: dict[str, ModelInfo] = {}
    project = list(dict.fromkeys(spec["fmu"] for spec in sc.fmus.values() if spec.get("fmu") in project_fmus.REGISTRY
                                 and project_fmus.available(project_fmus.REGISTRY[spec["fmu"]])))
    try:
        built = dict(zip(project, project_fmus.ensure_all(project)))  # the stale ones built side by side
    except project_fmus.fmubuild.BuildError:
        built = {}  # resolve_fmu says why, with the instance's key
    for inst, spec in sc.fmus.items():
        where = f"{f}: {key_path('fmus', inst, 'fmu')}"
        try:
            models[inst] = read_model(built.get(spec["fmu"]) or resolve_fmu(spec["fmu"], where), spec.get("interface"))
        except InputError as e:
            problems.extend(p if p.startswith(str(f)) else f"{where}: {p}" for p in e.problems)
            continue
        if models[inst].interface == "cs":
            for key in spec.get("solver") or {}:
                problems.append(f"{f}: {key_path('fmus', inst, key)}: applies to Model Exchange instances only"
                                f" ('{inst}' is co-simulation)")

    notes = [_replaced_note(sc, inst, rec) for inst, rec in sc.replaced.items()]
    if sc.interfaces is not None:
        from .interface import contract_problems, read_contract

        if not sc.interfaces.is_file():
            problems.append(f"{f}: interfaces: no such file {sc.interfaces}")
        else:
            try:
                problems.extend(contract_problems(sc, models, read_contract(sc.interfaces)))
            except InputError as e:
                problems.extend(e.problems)

    def dropped(ref: str, what: str) -> bool:
        """An [outputs] entry or master input naming a variable that the replacing FMU lacks: a note, not an error."""
        inst, var = split_ref(ref, sc.fmus)
        if inst in sc.replaced and inst in models and var not in models[inst].variables:
            notes.append(f"{f}: {what}: {models[inst].path.name} has no variable {var!r}: dropped")
            return True
        return False

    for inst, missing in missing_capabilities(sc.experiment, models).items():
        for cap, why in missing:
            problems.append(f"{f}: {key_path('fmus', inst, 'fmu')}: instance '{inst}' lacks {cap}, which {why}")

    def lookup(ref: str, where: str) -> tuple[str, Variable] | None:
        inst, var = split_ref(ref, sc.fmus)
        if inst not in sc.fmus:
            problems.append(f"{where}: unknown instance {inst!r}{close(inst, sc.fmus)}")
            return None
        if inst not in models:
            return None  # its FMU failed to load, already reported
        vars_ = models[inst].variables
        if var not in vars_:
            problems.append(f"{where}: instance '{inst}' has no variable {var!r}{close(var, vars_)}")
            return None
        return inst, vars_[var]

    sampled: dict[str, set] = {}
    for inst, spec in sc.fmus.items():
        if inst not in models:
            continue
        vars_ = models[inst].variables
        params = {}
        for name, value in spec["parameters"].items():  # a whole FMI 3.0 array stands for its elements
            if name not in vars_ and name in models[inst].arrays:
                params.update(_array_elements(name, models[inst].arrays[name], value,
                                              f"{f}: {key_path('fmus', inst, 'parameters', name)}", problems))
            else:
                params[name] = value
        spec["parameters"] = params
        for name, value in params.items():
            where = f"{f}: {key_path('fmus', inst, 'parameters', name)}"
            v = vars_.get(name)
            if v is None:
                problems.append(f"{where}: instance '{inst}' has no variable {name!r}{close(name, vars_)}")
                continue
            if v.structural:
                problems.append(f"{where}: a structural parameter (it sizes {v.structural}): the master uses"
                                f" its start value {v.start}")
                continue
            if not settable_before_init(v):
                problems.append(f"{where}: cannot be set (causality {v.causality}, variability {v.variability},"
                                f" initial {effective_initial(v)})")
                continue
            tp = type_problem(v, value)
            if tp:
                problems.append(f"{where}: wrong type: {tp}")
        declared = spec["sampled_inputs"]
        sampled[inst] = set(models[inst].sampled_inputs if declared is None else declared)
        for name in declared or ():
            where = f"{f}: {key_path('fmus', inst, 'sampled_inputs')}"
            v = vars_.get(name)
            if v is None:
                problems.append(f"{where}: instance '{inst}' has no variable {name!r}{close(name, vars_)}")
            elif v.causality != "input" or v.type != "Real":
                problems.append(f"{where}: '{inst}.{name}' is not a Real input")

    connections: list[Connection] = []
    sources: dict[tuple[str, str], str] = {}
    for i, (src, dst) in enumerate(sc.connections):
        where = f"{f}: connections[{i}]"
        tr = sc.transforms[i] if i < len(sc.transforms) else {}
        a = lookup(src, f"{where}.from")
        b = lookup(dst, f"{where}.to")
        if a is None or b is None:
            continue
        (si, sv), (di, dv) = a, b
        ok = True
        if sv.causality != "output":
            problems.append(f"{where}.from: '{src}' is {'an' if sv.causality[0] in 'aeiou' else 'a'} {sv.causality},"
                            f" not an output")
            ok = False
        if dv.causality != "input":
            problems.append(f"{where}.to: '{dst}' is {'an' if dv.causality[0] in 'aeiou' else 'a'} {dv.causality},"
                            f" not an input")
            ok = False
        if ok and sv.type != dv.type and not ({sv.type, dv.type} <= {"Integer", "Enumeration"}):
            problems.append(f"{where}: type mismatch: '{src}' is {sv.type}, '{dst}' is {dv.type}")
            ok = False
        if ok and sv.type == "String":
            problems.append(f"{where}: String connections are not supported")
            ok = False
        if ok and tr and (tp := _transform_problem(tr, sv)):
            problems.append(f"{where}.{tp}")
            ok = False
        # with factor/offset the scenario converts units itself: only the dimension must agree
        if ok and not units_compatible(models[si], sv, models[di], dv, same_dimension=bool(tr)):
            hint = " (give factor and offset to convert)" if not tr and units_compatible(
                models[si], sv, models[di], dv, same_dimension=True) else ""
            problems.append(f"{where}: incompatible units: '{src}' [{sv.unit}] -> '{dst}' [{dv.unit}]{hint}")
            ok = False
        key = (di, dv.name)
        if key in sources:
            problems.append(f"{where}.to: input '{dst}' already has a source ({sources[key]})")
            ok = False
        sources[key] = f"connections[{i}] from '{src}'"
        if ok:
            mapping = {k: v for k, v in tr["map"]} if "map" in tr else None
            connections.append(Connection(si, sv, di, dv, where, float(tr.get("factor", 1.0)),
                                          float(tr.get("offset", 0.0)), mapping))

    master_inputs: list[MasterInput] = []
    dropped_inputs = [t for t in sc.inputs if dropped(t, key_path("inputs", t))]
    for target, spec in sc.inputs.items():
        where = f"{f}: {key_path('inputs', target)}"
        if target in dropped_inputs:
            continue
        t = lookup(target, where)
        if t is None:
            continue
        inst, v = t
        if v.causality != "input":
            problems.append(f"{where}: '{target}' is a {v.causality}, not an input")
            continue
        if v.type != "Real":
            problems.append(f"{where}: signals drive Real inputs; '{target}' is {v.type}")
            continue
        key = (inst, v.name)
        if key in sources:
            problems.append(f"{where}: input '{target}' already has a source ({sources[key]})")
            continue
        sources[key] = "a master signal"
        master_inputs.append(MasterInput(inst, v, make_signal(spec), spec))

    recorded: list[tuple[str, Variable]] = []
    dropped_outputs = []
    if sc.outputs is None:
        for inst, m in models.items():
            recorded.extend((inst, v) for v in m.variables.values() if v.causality == "output")
    else:
        dropped_outputs = [ref for i, ref in enumerate(sc.outputs) if dropped(ref, f"outputs.variables[{i}]")]
        for i, ref in enumerate(sc.outputs):
            if ref in dropped_outputs:
                continue
            t = lookup(ref, f"{f}: outputs.variables[{i}]")
            if t is not None:
                if t[1].type == "String":
                    problems.append(f"{f}: outputs.variables[{i}]: String variables cannot be recorded")
                else:
                    recorded.append(t)

    if problems:
        raise InputError(*problems, notes=notes)
    order = sc.experiment.order or list(sc.fmus)
    sc = _without(sc, dropped_inputs, dropped_outputs)
    return System(sc, models, connections, master_inputs, recorded, order, sampled, notes=notes)


def _replaced_note(sc: Scenario, inst: str, rec: dict) -> str:
    """What a replacement left out of the base's [fmus.X] (scenario_files._replace_fmus)."""
    dropped = [f"{len(rec['parameters'])} parameters ({', '.join(rec['parameters'])})"] if rec.get("parameters") else []
    dropped += ["sampled_inputs"] if "sampled_inputs" in rec else []
    tail = f": the base's {' and '.join(dropped)} not applied" if dropped else ""
    return (f"{sc.file}: {key_path('fmus', inst, 'fmu')}: {Path(sc.fmus[inst]['fmu']).name} replaces {rec['fmu']!r}"
            f" of {rec.get('file', 'the base')}{tail}")


def _without(sc: Scenario, inputs: list[str], outputs: list[str]) -> Scenario:
    """`sc` without the master inputs and outputs dropped for a replacing FMU (its resolved dict too, which
    run.json keeps); `sc` itself when nothing was dropped."""
    if not inputs and not outputs:
        return sc
    resolved = copy.deepcopy(sc.resolved)
    for t in inputs:
        resolved.get("inputs", {}).pop(t, None)
    if outputs and isinstance(resolved.get("outputs"), dict):
        resolved["outputs"]["variables"] = [r for r in resolved["outputs"]["variables"] if r not in outputs]
    return dataclasses.replace(sc, inputs={k: v for k, v in sc.inputs.items() if k not in inputs},
                               outputs=None if sc.outputs is None else [r for r in sc.outputs if r not in outputs],
                               resolved=resolved)


def instantiate(system: System, log=None) -> None:
    """Create every slave, set up the experiment and apply parameter start values.

    Leaves the slaves in the instantiated phase: the master enters
    initialisation mode itself, where inputs get their values.
    """
    exp = system.scenario.experiment
    for inst in system.order:
        spec = system.scenario.fmus[inst]
        if spec["isolation"] == "process":
            from .slaves.isolation import IsolatedSlave

            s = IsolatedSlave(inst, system.models[inst], log, exp.call_timeout, spec.get("solver"))
        else:
            s = open_slave(inst, system.models[inst], log, spec.get("solver"))
        system.slaves[inst] = s
        s.setup_experiment(exp.start, exp.stop)
        for name, value in system.scenario.fmus[inst]["parameters"].items():
            try:
                s.set_value(system.models[inst].variables[name], value)
            except SimulationError as e:
                where = key_path("fmus", inst, "parameters", name)
                raise InputError(f"{system.scenario.file}: {where}: value {value!r} rejected: {e}") from None
