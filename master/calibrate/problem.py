"""Calibration files: the free parameters, the targets and the optimiser, checked before anything runs.

```toml
name = "two_mass_fit"
scenario = "two_mass.toml"          # the targets' default scenario, relative to this file
[free."coupling.kc"]                # an FMU parameter, INSTANCE.VARIABLE as for --set
low = 5.0
high = 50.0
scale = "log"                       # or "linear" (default)
start = 10.0                        # optional: else the scenario's value (its FMU default)
tied = ["other.kc"]                 # optional: other FMU parameters that take the same value
[[targets]]
kind = "series"                     # "series", "metric" or "paper"
file = "measured.csv"               # first column time [s]
columns = { "mass.x" = "x1" }       # model variable = CSV column
window = [0.0, 2.0]                 # optional [s]
weight = 1.0                        # optional
tolerance = 0.05                    # optional: a relative RMS error that counts as met
set = "train"                       # or "held-out": reported, never fitted
[optimizer]
budget = 200                        # evaluations in all, the global and the local stage
seed = 1
```

`load_problem` returns a `Problem`; every bad input is an InputError naming the file and key
(exit 2).  The FMUs' model descriptions are read (no FMU is loaded) to check the variables.
"""

from __future__ import annotations

import copy
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..cosim.errors import InputError
from ..cosim.overrides import apply_override, split_override_key
from ..cosim.scenario import check, close, key_path
from ..cosim.scenario_files import load_raw

TOP_KEYS = {"name", "scenario", "free", "targets", "optimizer"}
FREE_KEYS = {"low", "high", "scale", "start", "tied"}
TARGET_KEYS = {
    "series": {"kind", "name", "scenario", "file", "columns", "window", "weight", "tolerance", "set"},
    "metric": {"kind", "name", "scenario", "metric", "value", "tolerance", "weight", "set"},
    "paper": {"kind", "name", "cell", "claim", "reference", "weight", "set"},
}
SETS = ("train", "held-out")
OPTIMIZER_KEYS = {"budget", "seed", "global", "local", "global_share", "step"}
GLOBAL_METHODS = ("sobol", "differential_evolution", "cma", "none")
LOCAL_METHODS = ("least_squares", "none")


@dataclass
class Free:
    key: str  # INSTANCE.VARIABLE
    low: float
    high: float
    log: bool
    start: float
    tied: tuple[str, ...] = ()  # other parameters set to the same value: one quantity in two FMUs

    @property
    def keys(self) -> tuple[str, ...]:
        return (self.key, *self.tied)

    def to_unit(self, p: float) -> float:
        if self.log:
            return (math.log(p) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (p - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)

    def dp_du(self, p: float) -> float:
        return p * (math.log(self.high) - math.log(self.low)) if self.log else self.high - self.low


@dataclass
class Run:
    """One scenario an evaluation runs: its file, its raw data (extends merged) and what to record."""
    key: str  # a short unique name: the file's stem (with a number if two share it)
    file: Path
    data: dict
    metrics: list = field(default_factory=list)  # (name, expression) for sweeps.points.run_point
    train: bool = False  # some train target needs it


@dataclass
class Target:
    name: str
    kind: str
    set: str
    weight: float
    tolerance: float | None
    runs: list[str]  # Run keys: the scenario, and for a paper cell its ideal
    # series
    columns: dict = field(default_factory=dict)  # model variable -> CSV column
    time: object = None
    measured: dict = field(default_factory=dict)  # model variable -> array on `time`
    # metric / paper
    metric: str = ""  # the metric's name in its run's row
    value: float | None = None
    cell: object = None  # paper.data.Cell
    reference: str = "sim"
    claim: str = ""

    @property
    def train(self) -> bool:
        return self.set == "train"


@dataclass
class Optimizer:
    budget: int = 200
    seed: int = 1
    global_method: str = "sobol"
    local_method: str = "least_squares"
    global_share: float = 0.4
    step: float = 0.01  # the finite-difference step, in the unit box of each parameter


@dataclass
class Problem:
    file: Path
    name: str
    free: list[Free]
    targets: list[Target]
    runs: dict[str, Run]
    optimizer: Optimizer
    scenario: Path  # the default scenario: DIR/calibrated.toml extends it
    fmu_files: dict  # instance -> (path, sha256): what a Dask worker needs
    fingerprint: str = ""  # what the evaluations depend on: --resume refuses another problem's

    @property
    def train_runs(self) -> list[str]:
        return [k for k, r in self.runs.items() if r.train]


def _number(v, where: str, positive=False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{where}: expected a finite number, got {v!r}")
    if positive and v <= 0:
        raise InputError(f"{where}: expected a positive number, got {v!r}")
    return float(v)


def _unknown(table: dict, known: set, where: str) -> list[str]:
    return [f"{where}.{k}: unknown key{close(k, known)}" if where else f"{k}: unknown key{close(k, known)}"
            for k in table if k not in known]


def load_problem(path) -> Problem:
    from ..cosim.scenario_files import read_toml

    path = Path(path)
    file = path.resolve()
    data = read_toml(path)
    problems = [f"{file}: {p}" for p in _unknown(data, TOP_KEYS, "")]
    if problems:
        raise InputError(*problems)
    name = data.get("name", file.stem)
    if not isinstance(name, str) or not name:
        raise InputError(f"{file}: name: expected a non-empty string")
    free_table = data.get("free")
    if not isinstance(free_table, dict) or not free_table:
        raise InputError(f"{file}: free: missing: a table [free.\"INSTANCE.VARIABLE\"] per fitted parameter")
    targets_list = data.get("targets")
    if not isinstance(targets_list, list) or not targets_list or not all(isinstance(t, dict) for t in targets_list):
        raise InputError(f"{file}: targets: missing: an array of tables [[targets]]")
    opt = _optimizer(data.get("optimizer", {}), file)

    runs: dict[str, Run] = {}
    default = data.get("scenario")
    if default is not None and not isinstance(default, str):
        raise InputError(f"{file}: scenario: expected a file name (string)")

    def run_for(scenario, where: str) -> str:
        scen_path = (file.parent / scenario).resolve() if scenario is not None else None
        if scen_path is None:
            raise InputError(f"{where}.scenario: missing: give it here or at the top of the file")
        for k, r in runs.items():
            if r.file == scen_path:
                return k
        if not scen_path.is_file():
            raise InputError(f"{where}.scenario: no such file {scen_path}")
        raw = load_raw(scen_path)
        key = scen_path.stem if scen_path.stem not in runs else f"{scen_path.stem}_{len(runs)}"
        runs[key] = Run(key, scen_path, raw)
        return key

    targets = []
    for i, t in enumerate(targets_list):
        where = f"{file}: targets[{i}]"
        targets.append(_target(t, where, file, default, run_for))
    if not any(t.train for t in targets):
        raise InputError(f"{file}: targets: no target has set = \"train\": nothing to fit")
    names = [t.name for t in targets]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"{file}: targets: the name {dup[0]!r} is given twice (set name = \"...\")")
    for t in targets:
        if t.train:
            for k in t.runs:
                runs[k].train = True

    scenario = runs[targets[0].runs[0]].file if default is None else (file.parent / default).resolve()
    if default is not None and not scenario.is_file():
        raise InputError(f"{file}: scenario: no such file {scenario}")
    free, fmu_files = _free(free_table, file, runs)
    _check_runs(runs, targets, file)
    prob = Problem(file, name, free, targets, runs, opt, scenario, fmu_files)
    prob.fingerprint = fingerprint(prob)
    return prob


def _optimizer(table, file: Path) -> Optimizer:
    where = f"{file}: optimizer"
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a table")
    problems = _unknown(table, OPTIMIZER_KEYS, "optimizer")
    if problems:
        raise InputError(*(f"{file}: {p}" for p in problems))
    o = Optimizer()
    if "budget" in table:
        b = table["budget"]
        if isinstance(b, bool) or not isinstance(b, int) or b < 1:
            raise InputError(f"{where}.budget: expected a positive integer, got {b!r}")
        o.budget = b
    if "seed" in table:
        s = table["seed"]
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise InputError(f"{where}.seed: expected an integer >= 0, got {s!r}")
        o.seed = s
    for key, attr, known in (("global", "global_method", GLOBAL_METHODS), ("local", "local_method", LOCAL_METHODS)):
        if key in table:
            if table[key] not in known:
                raise InputError(f"{where}.{key}: unknown method {table[key]!r}{close(str(table[key]), known)}"
                                 f" (known: {', '.join(known)})")
            setattr(o, attr, table[key])
    if o.global_method == "cma":
        import importlib.util

        if importlib.util.find_spec("cma") is None:  # an alternative, not a dependency (docs/calibration.md)
            raise InputError(f"{where}.global: \"cma\" needs the cma package: pip install cma")
    if "global_share" in table:
        g = _number(table["global_share"], f"{where}.global_share")
        if not 0.0 <= g <= 1.0:
            raise InputError(f"{where}.global_share: expected a number in [0, 1], got {g!r}")
        o.global_share = g
    if "step" in table:
        s = _number(table["step"], f"{where}.step", positive=True)
        if s >= 0.5:
            raise InputError(f"{where}.step: expected a fraction of the bounds below 0.5, got {s!r}")
        o.step = s
    return o


def _target(t: dict, where: str, file: Path, default, run_for) -> Target:
    kind = t.get("kind")
    if kind not in TARGET_KEYS:
        raise InputError(f"{where}.kind: expected \"series\", \"metric\" or \"paper\", got {kind!r}")
    problems = _unknown(t, TARGET_KEYS[kind], "")
    if problems:
        raise InputError(*(f"{where}.{p}" for p in problems))
    tset = t.get("set", "train")
    if tset not in SETS:
        raise InputError(f"{where}.set: expected \"train\" or \"held-out\", got {tset!r}")
    weight = _number(t.get("weight", 1.0), f"{where}.weight", positive=True)
    tol = None if t.get("tolerance") is None else _number(t["tolerance"], f"{where}.tolerance", positive=True)
    if kind == "series":
        return _series(t, where, file, default, run_for, tset, weight, tol)
    if kind == "metric":
        from ..sweeps.file import parse_metric

        if "metric" not in t or "value" not in t:
            raise InputError(f"{where}: a metric target needs metric = \"REDUCTION(INSTANCE.VARIABLE)\" and value")
        name = t.get("name", f"{kind}{where.rpartition('[')[2].rstrip(']')}")
        m = parse_metric(name, t["metric"], f"{where}.metric")
        value = _number(t["value"], f"{where}.value")
        key = run_for(t.get("scenario", default), where)
        return Target(str(name), kind, tset, weight, tol, [key], metric=m.expression, value=value)
    return _paper(t, where, run_for, tset, weight)


def _series(t, where, file, default, run_for, tset, weight, tol) -> Target:
    import numpy as np

    if "file" not in t or not isinstance(t["file"], str):
        raise InputError(f"{where}.file: missing: the measured CSV (first column time)")
    columns = t.get("columns")
    if not isinstance(columns, dict) or not columns or not all(isinstance(v, str) for v in columns.values()):
        raise InputError(f"{where}.columns: expected a table {{ \"INSTANCE.VARIABLE\" = \"CSV column\" }}")
    csv_path = (file.parent / t["file"]).resolve()
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise InputError(f"{where}.file: cannot read {csv_path}: {e.strerror}") from None
    if len(rows) < 3:
        raise InputError(f"{where}.file: {csv_path}: expected a header and at least two rows")
    header = [h.strip() for h in rows[0]]
    if not header or not header[0].lower().split("[")[0].strip() in ("time", "t"):
        raise InputError(f"{where}.file: {csv_path}: the first column must be the time (header 'time' or 't'),"
                         f" got {header[0] if header else ''!r}")
    try:
        table = np.array([[float(c) for c in r] for r in rows[1:] if r], float)
    except ValueError as e:
        raise InputError(f"{where}.file: {csv_path}: not a table of numbers: {e}") from None
    if table.ndim != 2 or table.shape[1] != len(header):
        raise InputError(f"{where}.file: {csv_path}: every row needs {len(header)} values")
    time = table[:, 0]
    if not np.all(np.isfinite(table)):
        raise InputError(f"{where}.file: {csv_path}: holds a value that is not finite")
    if np.any(np.diff(time) <= 0):
        raise InputError(f"{where}.file: {csv_path}: the time column must increase strictly")
    keep = np.ones(len(time), bool)
    if "window" in t:
        w = t["window"]
        if (not isinstance(w, list) or len(w) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                          for x in w) or not w[0] < w[1]):
            raise InputError(f"{where}.window: expected [START, END] with START < END, got {w!r}")
        keep = (time >= w[0]) & (time <= w[1])
        if keep.sum() < 2:
            raise InputError(f"{where}.window: {w!r} holds fewer than two rows of {csv_path}")
    measured = {}
    for var, col in columns.items():
        if col not in header[1:]:
            raise InputError(f"{where}.columns.\"{var}\": {csv_path} has no column {col!r}{close(col, header[1:])}")
        measured[var] = table[keep, header.index(col)]
    name = t.get("name", f"series {Path(t['file']).name}")
    key = run_for(t.get("scenario", default), where)
    return Target(str(name), "series", tset, weight, tol, [key], columns=dict(columns), time=time[keep],
                  measured=measured)


def _paper(t, where, run_for, tset, weight) -> Target:
    from ..paper import cases, data
    from ..paper.claims import CLAIMS

    if ("cell" in t) == ("claim" in t):
        raise InputError(f"{where}: a paper target needs cell = \"ID\" or claim = \"ID\" (one of them)")
    if "cell" in t:
        ids = {data.cell_id(c): c for c in data.CELLS}
        cid = t["cell"]
        if cid not in ids:
            raise InputError(f"{where}.cell: unknown cell {cid!r}{close(str(cid), ids)} (the ids of paper_tables.json)")
        cell = ids[cid]
        ref = t.get("reference", "sim")
        if ref not in ("sim", "exp") or (ref == "exp" and cell.exp is None):
            allowed = '"sim" or "exp"' if cell.exp is not None else '"sim" (the paper has no experimental value)'
            raise InputError(f"{where}.reference: expected {allowed} for cell {cid!r}, got {ref!r}")
        value = cell.paper if ref == "sim" else cell.exp
        keys = [run_for(str(cases.case_path(cell.case)), where)]
        if cell.ideal:
            keys.append(run_for(str(cases.case_path(cell.ideal)), where))
        name = t.get("name", cid if ref == "sim" else f"{cid} (exp)")
        return Target(str(name), "paper", tset, weight, None, keys, value=value, cell=cell, reference=ref)
    ids = {data.claim_id(c.text): c for c in CLAIMS}
    cid = t["claim"]
    if cid not in ids:
        raise InputError(f"{where}.claim: unknown claim {cid!r}{close(str(cid), ids)} (the ids of paper_claims.json)")
    keys = [run_for(str(cases.case_path(c)), where) for c in ids[cid].cases]
    return Target(str(t.get("name", cid)), "paper", tset, weight, None, keys, claim=cid)


def _not_parameter_key(key: str) -> bool:
    try:
        return split_override_key(key)[0] != "fmus"
    except InputError:
        return True


def _free(table: dict, file: Path, runs: dict[str, Run]) -> tuple[list[Free], dict]:
    """The free parameters, checked against each scenario's FMUs; the FMU files for Dask."""
    from ..cosim.system import settable_before_init

    problems, free = [], []
    for key, spec in table.items():
        where = f"{file}: {key_path('free', key)}"
        if not isinstance(spec, dict):
            problems.append(f"{where}: expected a table with low and high")
            continue
        problems += [f"{where}.{k}: unknown key{close(k, FREE_KEYS)}" for k in spec if k not in FREE_KEYS]
        try:
            parts = split_override_key(key)
        except InputError as e:
            problems.append(f"{where}: {e}")
            continue
        if parts[0] != "fmus":
            problems.append(f"{where}: expected an FMU parameter INSTANCE.VARIABLE")
            continue
        try:
            low = _number(spec.get("low"), f"{where}.low")
            high = _number(spec.get("high"), f"{where}.high")
        except InputError as e:
            problems.append(str(e))
            continue
        if not low < high:
            problems.append(f"{where}: the bounds are out of order: low = {low!r} is not below high = {high!r}")
            continue
        scale = spec.get("scale", "linear")
        if scale not in ("linear", "log"):
            problems.append(f"{where}.scale: expected \"linear\" or \"log\", got {scale!r}")
            continue
        if scale == "log" and low <= 0:
            problems.append(f"{where}.scale: \"log\" needs positive bounds, got low = {low!r}")
            continue
        start = None
        if "start" in spec:
            try:
                start = _number(spec["start"], f"{where}.start")
            except InputError as e:
                problems.append(str(e))
                continue
            if not low <= start <= high:
                problems.append(f"{where}.start: {start!r} is outside the bounds [{low!r}, {high!r}]")
                continue
        tied = spec.get("tied", [])
        if not isinstance(tied, list) or not all(isinstance(k, str) for k in tied):
            problems.append(f"{where}.tied: expected a list of \"INSTANCE.VARIABLE\" strings, got {tied!r}")
            continue
        bad = [k for k in tied if _not_parameter_key(k)]
        if bad:
            problems.append(f"{where}.tied: {bad[0]!r} is not an FMU parameter INSTANCE.VARIABLE")
            continue
        free.append(Free(key, low, high, scale == "log", start, tuple(tied)))
    seen: dict[str, str] = {}
    for f in free:
        for k in f.keys:
            if k in seen:
                problems.append(f"{file}: {key_path('free', f.key)}: {k!r} is already set by"
                                f" {key_path('free', seen[k])}: a parameter takes one value")
            seen.setdefault(k, f.key)
    if problems:
        raise InputError(*problems)

    fmu_files: dict = {}
    for f, key in ((f, key) for f in free for key in f.keys):
        inst, var = split_override_key(key)[1], split_override_key(key)[3]
        where = f"{file}: {key_path('free', f.key)}" + ("" if key == f.key else f".tied ({key})")
        users = [r for r in runs.values() if inst in (r.data.get("fmus") or {})]
        if not users:
            problems.append(f"{where}: no scenario of the targets has an instance '{inst}'"
                            f"{close(inst, {i for r in runs.values() for i in (r.data.get('fmus') or {})})}")
            continue
        for r in users:
            system = _system(r, file)
            v = system.models[inst].variables.get(var)
            if v is None:
                problems.append(f"{where}: instance '{inst}' of {r.file.name} has no variable {var!r}"
                                f"{close(var, system.models[inst].variables)}")
                break
            if v.causality != "parameter" or not settable_before_init(v) or v.type != "Real":
                problems.append(f"{where}: {inst}.{var} is not a Real parameter (causality {v.causality},"
                                f" variability {v.variability}, type {v.type}): only parameters can be fitted")
                break
            if f.start is None and key == f.key:
                current = (r.data["fmus"][inst].get("parameters") or {}).get(var, v.start)
                try:
                    current = float(current)
                except (TypeError, ValueError):
                    current = None
                f.start = current if current is not None and f.low <= current <= f.high else (
                    f.from_unit(0.5))
    if problems:
        raise InputError(*problems)
    for r in runs.values():
        for inst, m in _system(r, file).models.items():
            if inst in fmu_files and fmu_files[inst][1] != m.sha256:
                fmu_files[inst] = None  # two FMUs under one instance name: not for Dask
            elif inst not in fmu_files:
                fmu_files[inst] = (m.path, m.sha256)
    return free, fmu_files


_SYSTEMS: dict = {}


def _system(run: Run, file: Path):
    from ..cosim.system import describe

    if run.key not in _SYSTEMS or _SYSTEMS[run.key][0] is not run:
        try:
            sc = check(copy.deepcopy(run.data), run.file)
        except InputError as e:
            raise InputError(*(f"{p} (scenario of {file.name})" for p in e.problems)) from None
        _SYSTEMS[run.key] = (run, describe(sc))
    return _SYSTEMS[run.key][1]


def _check_runs(runs: dict[str, Run], targets: list[Target], file: Path) -> None:
    """Every target's variables exist in its scenario's FMUs; they are recorded (added to the outputs
    when the scenario does not record them: recording changes no value)."""
    problems = []
    for i, t in enumerate(targets):
        run = runs[t.runs[0]]
        system = _system(run, file)
        where = f"{file}: targets[{i}]"
        if t.kind == "series":
            variables = list(t.columns)
            t_end = float(run.data.get("experiment", {}).get("stop", math.inf))
            if t.time[-1] > t_end + 1e-12:
                problems.append(f"{where}.window: the measured rows reach t = {t.time[-1]:g} s, after the scenario's"
                                f" stop at {t_end:g} s (set a window)")
        elif t.kind == "metric":
            from ..sweeps.file import parse_metric

            variables = [parse_metric(t.name, t.metric, where).variable]
        else:
            continue
        for var in variables:
            inst, _, name = var.partition(".")
            where_v = f"{where}.columns.\"{var}\"" if t.kind == "series" else f"{where}.metric"
            if inst not in system.models:
                problems.append(f"{where_v}: no instance '{inst}' in {run.file.name}{close(inst, system.models)}")
                continue
            if name not in system.models[inst].variables:
                problems.append(f"{where_v}: instance '{inst}' has no variable {name!r}"
                                f"{close(name, system.models[inst].variables)}")
                continue
            outputs = run.data.setdefault("outputs", {}).setdefault("variables", [])
            if var not in outputs and "*" not in outputs:
                outputs.append(var)
        if t.kind == "metric":
            run.metrics.append((t.name, t.metric))
    if problems:
        raise InputError(*problems)


def apply_values(run: Run, free: list[Free], values: list[float]) -> dict:
    """The run's scenario data with the free values set (parameters of instances it does not have are
    skipped: an ideal drive has no EMA)."""
    data = copy.deepcopy(run.data)
    for f, v in zip(free, values):
        for key in f.keys:
            if split_override_key(key)[1] in (data.get("fmus") or {}):
                apply_override(data, key, v)
    return data


def fingerprint(prob: Problem) -> str:
    import hashlib
    import json

    # what an evaluation's row depends on (not the bounds, the start or the optimiser: a resumed
    # calibration may widen them and still reuse every point it has)
    blob = {"free": [f.key if not f.tied else [*f.keys] for f in prob.free],
            "runs": {k: [str(r.file), r.data, r.metrics] for k, r in prob.runs.items()},
            "targets": [(t.name, t.kind, t.set, t.weight, t.value, t.metric, t.reference, t.claim,
                         None if t.time is None else [t.time.tolist(), {k: v.tolist() for k, v in t.measured.items()}])
                        for t in prob.targets],
            "fmus": {k: (None if v is None else v[1]) for k, v in prob.fmu_files.items()}}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:20]
