"""Duty files (`flapcosim duty FILE.toml`): the EMA's heating over a duty, its energy per flap cycle.

    name = "continuous_2hz_1000nm"
    instance = "ema"              # the EMA FMU's instance in the scenarios (default)
    [heating]                     # optional: the temperatures over a long duty of repeated cycles
    scenario = "../paper/s56_load1000.toml"
    duration = 1800.0             # s of cycling
    period = 0.5                  # s, one cycle (default 1 / the position command's frequency)
    warmup = 1                    # cycles run before the one averaged (the start transient)
    max_step = 2.0                # K: the full cycle runs again once the winding or magnet moved this much
    [energy]                      # optional: the energy per cycle of each scenario
    scenarios = ["../paper/table4_1hz.toml", "../paper/s56_load500.toml"]
    warmup = 1
    [parameters]                  # optional scenario overrides of every run: INSTANCE.VARIABLE = value
    "ema.thermal.resistance.housing_ambient" = 0.1

Paths are relative to the duty file.  `--set heating.X=V`, `--set energy.X=V` override the file;
any other key is a scenario override added to [parameters].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..cosim.errors import InputError
from ..cosim.overrides import apply_override
from ..cosim.scenario_files import load_raw, read_toml


TOP_KEYS = {"name", "instance", "heating", "energy", "parameters"}
HEATING_KEYS = {"scenario", "duration", "period", "warmup", "max_step"}
ENERGY_KEYS = {"scenarios", "warmup"}


@dataclass
class Case:
    name: str
    scenario: Path
    period: float
    warmup: int
    data: dict  # the scenario, extends merged, the file's overrides applied


@dataclass
class Heating:
    case: Case
    duration: float
    max_step: float


@dataclass
class Duty:
    name: str
    file: Path
    instance: str
    overrides: list[tuple[str, object]]
    heating: Heating | None
    energy: list[Case]


def _number(table: dict, key: str, where: str, default=None, positive=True) -> float:
    v = table.get(key, default)
    if v is None:
        raise InputError(f"{where}: missing key '{key}'")
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
        raise InputError(f"{where}.{key}: expected a positive number, got {v!r}")
    return float(v)


def _period(data: dict, instance: str, where: str) -> float:
    spec = (data.get("inputs") or {}).get(f"{instance}.position_command") or {}
    f = spec.get("frequency")
    if not isinstance(f, (int, float)) or isinstance(f, bool) or not f > 0:
        raise InputError(f"{where}: no 'period' and the scenario's {instance}.position_command has no frequency")
    return 1.0 / float(f)


def _case(path_text, table: dict, file: Path, instance: str, overrides, where: str) -> Case:
    if not isinstance(path_text, str):
        raise InputError(f"{where}: expected a scenario file name, got {path_text!r}")
    path = (file.parent / path_text).resolve()
    if not path.is_file():
        raise InputError(f"{where}: no scenario file {path}")
    data = load_raw(path)
    if instance not in (data.get("fmus") or {}):
        raise InputError(f"{where}: scenario {path.name} has no instance '{instance}'")
    for key, value in overrides:
        apply_override(data, key, value)
    period = (_number(table, "period", where) if "period" in table else _period(data, instance, where))
    warmup = table.get("warmup", 1)
    if isinstance(warmup, bool) or not isinstance(warmup, int) or warmup < 0:
        raise InputError(f"{where}.warmup: expected a whole number >= 0, got {warmup!r}")
    return Case(path.stem, path, period, warmup, data)


def load_duty(path, sets: list[tuple[str, object]] = ()) -> Duty:
    file = Path(path)
    if not file.is_file():
        raise InputError(f"{file}: no such duty file")
    raw = read_toml(file)
    known = TOP_KEYS
    extra = sorted(set(raw) - known)
    if extra:
        raise InputError(f"{file}: unknown key(s) {', '.join(extra)} (expected {', '.join(sorted(known))})")
    for key, value in sets:
        head, _, rest = key.partition(".")
        if head in ("heating", "energy") and rest:
            raw.setdefault(head, {})[rest] = value
        elif key == "name":
            raw["name"] = value
        else:
            raw.setdefault("parameters", {})[key] = value
    params = raw.get("parameters") or {}
    if not isinstance(params, dict):
        raise InputError(f"{file}: [parameters] must be a table")
    overrides = list(params.items())
    instance = raw.get("instance", "ema")
    name = str(raw.get("name", file.stem))
    heating = None
    if "heating" in raw:
        h = raw["heating"]
        where = f"{file.name} [heating]"
        case = _case(h.get("scenario"), h, file, instance, overrides, where)
        unknown = sorted(set(h) - HEATING_KEYS)
        if unknown:
            raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}")
        heating = Heating(case, _number(h, "duration", where), _number(h, "max_step", where, 2.0))
    energy = []
    if "energy" in raw:
        e = raw["energy"]
        where = f"{file.name} [energy]"
        unknown = sorted(set(e) - ENERGY_KEYS)
        if unknown:
            raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}")
        scen = e.get("scenarios")
        if not isinstance(scen, list) or not scen:
            raise InputError(f"{where}.scenarios: expected a list of scenario files")
        energy = [_case(s, e, file, instance, overrides, f"{where}.scenarios[{i}]") for i, s in enumerate(scen)]
    if heating is None and not energy:
        raise InputError(f"{file}: nothing to do: give [heating] or [energy]")
    return Duty(name, file, instance, overrides, heating, energy)
