"""Uncertain inputs: the [uncertain] section of a scenario or sweep file, and reproducible samples.

```toml
[uncertain]
samples = 16                      # members (sweep points); `report paper --ensemble N` sets its own N
seed = 1                          # the same seed, keys and order give the same samples
method = "lhs"                    # Latin hypercube (default) or "sobol" (scrambled; balanced for 2^m)
[uncertain."linkage.joint1.clearance"]    # a key as --set takes it
distribution = "relative"         # uniform in value * [1 - fraction, 1 + fraction] around the scenario's value
fraction = 0.013
[uncertain."ema.prsm.contact_damping"]
distribution = "lognormal"        # median (default: the scenario's value), sigma: the std of ln(value)
sigma = 0.3
# "uniform": low, high;  "normal": mean, std
```

Member k uses row k of one unit sample (n x keys, scipy.stats.qmc) for every scenario, so members
pair across scenarios (the report's cases) by their index.  "relative" and a lognormal without
median are taken around each scenario's own value (its parameter, else the FMU's start value).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..cosim.errors import InputError
from ..cosim.overrides import split_override_key
from ..cosim.scenario import close, key_path

DISTRIBUTIONS = {  # name -> (required fields, optional fields)
    "uniform": (("low", "high"), ()),
    "normal": (("mean", "std"), ()),
    "lognormal": (("sigma",), ("median",)),
    "relative": (("fraction",), ()),
}
SETTINGS = {"samples", "seed", "method"}
METHODS = ("lhs", "sobol")


@dataclass(frozen=True)
class Dist:
    key: str  # as --set takes it: "linkage.joint1.clearance"
    kind: str
    fields: dict

    def value(self, u: float, nominal) -> float:
        """The value for the unit sample u in (0, 1); `nominal()` gives the scenario's value."""
        from scipy.stats import norm

        f = self.fields
        if self.kind == "uniform":
            return f["low"] + u * (f["high"] - f["low"])
        if self.kind == "normal":
            return f["mean"] + f["std"] * float(norm.ppf(u))
        if self.kind == "lognormal":
            median = f["median"] if "median" in f else nominal()
            return median * math.exp(f["sigma"] * float(norm.ppf(u)))
        return nominal() * (1.0 + f["fraction"] * (2.0 * u - 1.0))


@dataclass(frozen=True)
class Uncertain:
    dists: tuple[Dist, ...]
    samples: int
    seed: int
    method: str

    @property
    def keys(self) -> list[str]:
        return [d.key for d in self.dists]

    def unit(self, n: int | None = None) -> np.ndarray:
        """n x len(keys) unit samples in (0, 1), reproducible from the seed."""
        from scipy.stats import qmc

        n = self.samples if n is None else n
        d = len(self.dists)
        if self.method == "sobol":
            with warnings.catch_warnings():  # any n is allowed; the balance properties need n = 2^m
                warnings.simplefilter("ignore", UserWarning)
                u = qmc.Sobol(d, scramble=True, rng=self.seed).random(n)
        else:
            u = qmc.LatinHypercube(d, rng=self.seed).random(n)
        return np.clip(u, 1e-12, 1.0 - 1e-12)  # the normal's inverse CDF is infinite at 0 and 1

    def values(self, row, data: dict, start_value, skip_missing: bool = False) -> dict:
        """key -> value of one member for the scenario `data`; start_value(instance, variable) gives an FMU
        parameter's default.  With skip_missing, keys of instances the scenario lacks are left out."""
        out = {}
        for dist, u in zip(self.dists, row):
            parts = split_override_key(dist.key, data.get("fmus") or ())
            if parts[0] == "fmus" and parts[1] not in (data.get("fmus") or {}) and skip_missing:
                continue
            try:
                out[dist.key] = float(dist.value(float(u), lambda: nominal(data, parts, start_value)))
            except InputError as e:
                raise InputError(f"{_path(dist.key)}: {e}") from None
        return out


def nominal(data: dict, parts: list[str], start_value) -> float:
    """The scenario's value at a split key (its parameter, else the FMU's start value)."""
    node = data
    for p in parts:
        if not isinstance(node, dict) or p not in node:
            if parts[0] != "fmus":
                raise InputError("not set in the scenario: there is no value to vary around")
            return float(start_value(parts[1], parts[3]))
        node = node[p]
    return float(node)


def _path(key: str) -> str:
    return f"uncertain.'{key}'" if '"' in key else key_path("uncertain", key)


def _where(file, key: str, field: str | None = None) -> str:
    return f"{file}: {_path(key)}" + (f".{field}" if field else "")


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _flatten(table: dict, prefix=()) -> dict:
    """Unquoted dotted keys arrive as nested tables; a table with a `distribution` is one entry."""
    out = {}
    for k, v in table.items():
        if isinstance(v, dict) and "distribution" not in v and v:
            out.update(_flatten(v, prefix + (k,)))
        else:
            out[".".join(prefix + (k,))] = v
    return out


def parse(table, file, samples_required: bool = False) -> Uncertain:
    """The [uncertain] table; InputError (exit 2) naming the file and key of every problem."""
    if not isinstance(table, dict):
        raise InputError(f"{file}: uncertain: expected a table of KEY = {{distribution = ...}}")
    problems = []
    settings = {k: table[k] for k in SETTINGS if k in table and not isinstance(table[k], dict)}
    entries = _flatten({k: v for k, v in table.items() if k not in settings})
    samples = settings.get("samples", 16)
    if samples_required and "samples" not in settings:
        problems.append(f"{file}: uncertain.samples: missing: how many members to run")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        problems.append(f"{file}: uncertain.samples: expected a positive integer, got {samples!r}")
    seed = settings.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        problems.append(f"{file}: uncertain.seed: expected a non-negative integer, got {seed!r}")
    method = settings.get("method", "lhs")
    if method not in METHODS:
        problems.append(f"{file}: uncertain.method: unknown method {method!r}: use \"lhs\" or \"sobol\""
                        f"{close(str(method), METHODS)}")
    dists = []
    for key, spec in entries.items():
        try:
            split_override_key(key)
        except InputError as e:
            problems.append(f"{_where(file, key)}: {e}")
            continue
        if not isinstance(spec, dict):
            problems.append(f"{_where(file, key)}: expected a table with distribution = \"uniform\" | \"normal\" | "
                            f"\"lognormal\" | \"relative\", got {spec!r}")
            continue
        kind = spec.get("distribution")
        if kind not in DISTRIBUTIONS:
            problems.append(f"{_where(file, key, 'distribution')}: unknown distribution {kind!r}"
                            f"{close(str(kind), DISTRIBUTIONS)} (known: {', '.join(DISTRIBUTIONS)})")
            continue
        required, optional = DISTRIBUTIONS[kind]
        fields, bad = {}, False
        for name, v in spec.items():
            if name == "distribution":
                continue
            if name not in required + optional:
                problems.append(f"{_where(file, key, name)}: unknown field for \"{kind}\""
                                f"{close(name, required + optional)} (fields: {', '.join(required + optional)})")
                bad = True
            elif not _number(v):
                problems.append(f"{_where(file, key, name)}: expected a finite number, got {v!r}")
                bad = True
            else:
                fields[name] = float(v)
        for name in required:
            if name not in spec:
                problems.append(f"{_where(file, key, name)}: missing: \"{kind}\" needs {', '.join(required)}")
                bad = True
        if bad:
            continue
        problem = _range_problem(kind, fields)
        if problem:
            problems.append(f"{_where(file, key)}: {problem}")
            continue
        dists.append(Dist(key, kind, fields))
    if not dists and not problems:
        problems.append(f"{file}: uncertain: no uncertain inputs (add [uncertain.\"INSTANCE.VARIABLE\"] tables)")
    if problems:
        raise InputError(*problems)
    return Uncertain(tuple(dists), samples, seed, method)


def _range_problem(kind: str, f: dict) -> str | None:
    if kind == "uniform" and not f["low"] < f["high"]:
        return f"low ({f['low']:g}) must be below high ({f['high']:g})"
    if kind == "normal" and not f["std"] > 0:
        return f"std must be positive, got {f['std']:g}"
    if kind == "lognormal" and not f["sigma"] > 0:
        return f"sigma must be positive, got {f['sigma']:g}"
    if kind == "lognormal" and "median" in f and not f["median"] > 0:
        return f"median must be positive, got {f['median']:g}"
    if kind == "relative" and not 0 < f["fraction"] < 1:
        return f"fraction must be in (0, 1), got {f['fraction']:g}"
    return None


def check_against(unc: Uncertain, file, system) -> list[str]:
    """Problems of FMU keys against the models of `system` (system.describe): the variable must exist,
    be settable and take a Real.  Keys of instances the system lacks are not checked here."""
    from ..cosim.system import settable_before_init, type_problem

    problems = []
    for d in unc.dists:
        parts = split_override_key(d.key, system.models)
        if parts[0] != "fmus" or parts[1] not in system.models:
            continue
        inst, var = parts[1], parts[3]
        v = system.models[inst].variables.get(var)
        if v is None:
            problems.append(f"{_where(file, d.key)}: instance '{inst}' has no variable {var!r}"
                            f"{close(var, system.models[inst].variables)}")
        elif not settable_before_init(v):
            problems.append(f"{_where(file, d.key)}: cannot be set (causality {v.causality}, variability {v.variability})")
        elif type_problem(v, 1.0):
            problems.append(f"{_where(file, d.key)}: not a Real parameter ({type_problem(v, 1.0)})")
    return problems


def start_values(system):
    """start_value(instance, variable) for Uncertain.values, from the FMUs' model descriptions."""
    def start_value(inst: str, var: str) -> float:
        return float(system.models[inst].variables[var].start)
    return start_value
