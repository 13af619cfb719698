"""Sweep files: a scenario plus a [sweep] table, expanded into points and checked before any runs.

```toml
extends = "../demo/two_mass.toml"
[sweep]
mode = "grid"                      # cartesian product; "zip" pairs lists of equal length
[sweep.parameters]                 # keys as for --set
"mass.k" = [20.0, 40.0]
'inputs."ema.position_command".frequency' = [1.0, 2.0]
[sweep.metrics]                    # NAME = "REDUCTION(INSTANCE.VARIABLE[, last=T][, start=T])"
x_amplitude = "amplitude(mass.x, last=1.0)"
```

`load_sweep` returns a `Sweep`: the points (id, parameter values, scenario data
with the values applied, and a hash of what the point runs) and the parsed
metrics.  Every point passes the scenario checks; the swept parameters and the
metrics' variables are checked against the FMUs' model descriptions (XML only,
no FMU is loaded), so bad input fails with exit 2 before anything runs.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..cosim.errors import InputError
from .metrics import REDUCTIONS
from .uncertain import parse as parse_uncertain
from ..cosim.overrides import apply_override, split_override_key
from ..cosim.scenario import EXPERIMENT_KEYS, check, close, key_path
from ..cosim.scenario_files import load_raw

SWEEP_KEYS = {"mode", "parameters", "metrics"}
MODES = ("grid", "zip")
METRIC_KEYWORDS = ("last", "start")
RESERVED_COLUMNS = ("id", "status", "message", "wall_time_s")  # summary.csv's own columns  # the window arguments of every reduction
# REDUCTION(INSTANCE.VARIABLE[, keyword=value ...]); a variable name may hold dots and brackets
_METRIC = re.compile(r"\s*([A-Za-z_]\w*)\s*\(\s*([^,()\s]+)\s*(?:,(.*))?\)\s*")


@dataclass(frozen=True)
class Metric:
    name: str  # the summary column
    expression: str  # as written: "amplitude(mass.x, last=1.0)"
    reduction: str
    variable: str  # "instance.variable", a recorded column
    kwargs: dict

    def __call__(self, columns: list[str], data) -> float:
        col = data[:, columns.index(self.variable)]
        return REDUCTIONS[self.reduction](data[:, 0], col, **self.kwargs)


@dataclass
class Point:
    id: str
    params: dict  # sweep key -> value, in the sweep file's order
    data: dict  # the scenario data with the values applied (no [sweep] table)
    hash: str = ""  # sha256 of the resolved scenario and the FMUs' contents


@dataclass
class Sweep:
    file: Path
    name: str
    mode: str
    keys: list[str]
    metrics: list[Metric]
    points: list[Point]
    fmu_files: dict  # instance -> (path of its .fmu, sha256): what a remote worker needs


def parse_metric(name: str, expression, where: str) -> Metric:
    """A metric expression; InputError naming `where` (file and key) if it does not parse."""
    if not isinstance(expression, str):
        raise InputError(f"{where}: expected a string like \"amplitude(INSTANCE.VARIABLE)\", got {expression!r}")
    m = _METRIC.fullmatch(expression)
    if not m:
        raise InputError(f"{where}: cannot parse {expression!r}: expected REDUCTION(INSTANCE.VARIABLE[, last=T])")
    reduction, variable, rest = m.group(1), m.group(2), m.group(3)
    if reduction not in REDUCTIONS:
        raise InputError(f"{where}: unknown reduction {reduction!r}{close(reduction, REDUCTIONS)}"
                         f" (known: {', '.join(REDUCTIONS)})")
    if "." not in variable:
        raise InputError(f"{where}: {variable!r}: expected INSTANCE.VARIABLE")
    kwargs = {}
    if rest is not None and rest.strip():
        try:  # keyword arguments in TOML's inline-table syntax: last = 1.0, start = 0.5
            kwargs = tomllib.loads(f"v = {{{rest}}}")["v"]
        except tomllib.TOMLDecodeError:
            raise InputError(f"{where}: cannot parse the arguments {rest.strip()!r}: expected KEY=NUMBER, ...") from None
        for k, v in kwargs.items():
            if k not in METRIC_KEYWORDS:
                raise InputError(f"{where}: unknown argument {k!r}{close(k, METRIC_KEYWORDS)}"
                                 f" (known: {', '.join(METRIC_KEYWORDS)})")
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InputError(f"{where}: {k}: expected a number, got {v!r}")
            kwargs[k] = float(v)
    return Metric(name, expression, reduction, variable, kwargs)


def _flatten(table: dict, prefix=()) -> dict:
    """Unquoted dotted keys (mass.k = [...]) arrive as nested tables: join them back."""
    out = {}
    for k, v in table.items():
        if isinstance(v, dict):
            out.update(_flatten(v, prefix + (k,)))
        else:
            out[key_path(*prefix, k) if prefix else k] = v
    return out


def param_path(key: str) -> str:
    """sweep.parameters."mass.k", or sweep.parameters.'inputs."a.b".frequency' for keys holding quotes."""
    return f"sweep.parameters.'{key}'" if '"' in key else key_path("sweep", "parameters", key)


def _expand(mode: str, params: dict, where: str) -> list[dict]:
    keys = list(params)
    if mode == "grid":
        return [dict(zip(keys, combo)) for combo in itertools.product(*params.values())]
    lengths = {k: len(v) for k, v in params.items()}
    if len(set(lengths.values())) > 1:
        raise InputError(f"{where}: mode \"zip\" needs arrays of equal length, got "
                         + ", ".join(f"{k!r}: {n}" for k, n in lengths.items()))
    return [dict(zip(keys, combo)) for combo in zip(*params.values())]


def point_hash(resolved: dict, fmu_sha256: dict) -> str:
    blob = json.dumps({"scenario": resolved, "fmus": fmu_sha256}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def load_sweep(path) -> Sweep:
    """Read, expand and check a sweep file; InputError (exit 2) before anything runs."""
    from ..cosim.system import describe, settable_before_init, type_problem

    path = Path(path)
    file = path.resolve()
    data = load_raw(path)
    spec = data.pop("sweep", None)
    unc_table = data.pop("uncertain", None)
    unc = None if unc_table is None else parse_uncertain(unc_table, file)
    if spec is None and unc is not None:  # an ensemble alone: its members are the points
        spec = {}
    if not isinstance(spec, dict):
        raise InputError(f"{file}: sweep: missing: a sweep file needs a [sweep] table with parameters"
                         " (or an [uncertain] table)")
    problems = [f"{file}: {key_path('sweep', k)}: unknown key{close(k, SWEEP_KEYS)}" for k in spec
                if k not in SWEEP_KEYS]
    if problems:
        raise InputError(*problems)
    mode = spec.get("mode", "grid")
    if mode not in MODES:
        raise InputError(f"{file}: sweep.mode: unknown mode {mode!r}: use \"grid\" or \"zip\"{close(str(mode), MODES)}")
    params = spec.get("parameters", {} if unc is not None else None)
    if not isinstance(params, dict) or (not params and unc is None):
        raise InputError(f"{file}: sweep.parameters: expected a table of KEY = [values, ...]")
    params = _flatten(params)
    metric_table = spec.get("metrics", {})
    if not isinstance(metric_table, dict):
        raise InputError(f"{file}: sweep.metrics: expected a table of NAME = \"REDUCTION(INSTANCE.VARIABLE)\"")

    # each key as --set takes it: the instance, experiment key or master input must exist
    for key, values in params.items():
        where = f"{file}: {param_path(key)}"
        if not isinstance(values, list) or not values:
            problems.append(f"{where}: expected a non-empty array of values, got {values!r}")
            continue
        try:
            parts = split_override_key(key, data.get("fmus") or ())
            if parts[0] == "experiment" and parts[1] not in EXPERIMENT_KEYS:
                raise InputError(f"unknown experiment key {parts[1]!r}{close(parts[1], EXPERIMENT_KEYS)}")
            apply_override(copy.deepcopy(data), key, values[0])
        except InputError as e:
            problems.append(f"{where}: {e}")
    metrics = []
    for name, expr in metric_table.items():
        if name in RESERVED_COLUMNS or name in params:
            problems.append(f"{file}: {key_path('sweep', 'metrics', name)}: the name of a summary column already")
            continue
        try:
            metrics.append(parse_metric(name, expr, f"{file}: {key_path('sweep', 'metrics', name)}"))
        except InputError as e:
            problems.extend(e.problems)
    if problems:
        raise InputError(*problems)

    if unc is not None:
        problems.extend(f"{file}: {key_path('uncertain', k)}: also a swept parameter" for k in unc.keys if k in params)
    if problems:
        raise InputError(*problems)
    combos = _expand(mode, params, f"{file}: sweep.parameters") if params else [{}]
    n_points = len(combos) * (unc.samples if unc is not None else 1)
    width = max(3, len(str(n_points - 1)))
    ids = [f"p{i:0{width}d}" for i in range(n_points)]
    # the FMUs' model descriptions (XML only: no FMU is loaded here), for the scenario with the
    # first point's values except the swept FMU parameters, which are checked below naming their sweep key
    first = copy.deepcopy(data)
    for key, value in combos[0].items():
        if split_override_key(key)[0] != "fmus":
            apply_override(first, key, value)
    system = describe(_checked(first, file, ids[0], combos[0]))
    sha = {inst: m.sha256 for inst, m in system.models.items()}
    recorded = {f"{inst}.{v.name}" for inst, v in system.recorded}
    if unc is not None:
        problems.extend(uncertain_problems(unc, file, data, system))
        if problems:
            raise InputError(*problems)

    points, name = [], None
    pids = iter(ids)
    for combo in combos:
        members = [combo] if unc is None else _members(unc, combo, data, system, file)
        for values in members:
            pid = next(pids)
            pdata = copy.deepcopy(data)
            for key, value in values.items():
                apply_override(pdata, key, value)
            sc = _checked(pdata, file, pid, values)
            name = name or sc.name
            points.append(Point(pid, values, pdata, point_hash(sc.resolved, sha)))

    # the swept FMU parameters: every value must suit its variable
    for key in params:
        parts = split_override_key(key, data.get("fmus") or ())
        if parts[0] != "fmus":
            continue
        inst, var = parts[1], parts[3]
        where = f"{file}: {param_path(key)}"
        v = system.models[inst].variables.get(var)
        if v is None:
            problems.append(f"{where}: instance '{inst}' has no variable {var!r}{close(var, system.models[inst].variables)}")
            continue
        if not settable_before_init(v):
            problems.append(f"{where}: cannot be set (causality {v.causality}, variability {v.variability})")
            continue
        for j, value in enumerate(params[key]):
            tp = type_problem(v, value)
            if tp:
                problems.append(f"{where}[{j}]: wrong type: {tp}")
    for m in metrics:
        if m.variable not in recorded:
            problems.append(f"{file}: {key_path('sweep', 'metrics', m.name)}: {m.variable!r} is not recorded"
                            f"{close(m.variable, recorded)} (record it in outputs.variables)")
    if problems:
        raise InputError(*problems)
    fmu_files = {inst: (m.path, m.sha256) for inst, m in system.models.items()}
    keys = list(params) + ([] if unc is None else unc.keys)
    return Sweep(file, name, mode, keys, metrics, points, fmu_files)


def uncertain_problems(unc, file: Path, data: dict, system) -> list[str]:
    """The uncertain keys must name settable Real parameters of instances the scenario has."""
    from .uncertain import check_against

    problems = []
    for key in unc.keys:
        try:
            apply_override(copy.deepcopy(data), key, 0.0)
        except InputError as e:
            problems.append(f"{file}: {key_path('uncertain', key)}: {e}")
    return problems or check_against(unc, file, system)


def _members(unc, combo: dict, data: dict, system, file: Path) -> list[dict]:
    """The grid point's parameters plus each member's sampled values (around the point's own values)."""
    from .uncertain import start_values

    base = copy.deepcopy(data)
    for key, value in combo.items():
        apply_override(base, key, value)
    try:
        return [{**combo, **unc.values(row, base, start_values(system))} for row in unc.unit()]
    except InputError as e:
        raise InputError(*(f"{file}: {p}" for p in e.problems)) from None


def _checked(data: dict, file: Path, pid: str, combo: dict):
    try:
        return check(data, file)
    except InputError as e:
        values = ", ".join(f"{k} = {v!r}" for k, v in combo.items())
        raise InputError(*(f"{p} (sweep point {pid}: {values})" for p in e.problems)) from None
