"""Overrides of a scenario's data: `--set KEY=VALUE` on the command line, and sweep keys.

A key is `INSTANCE.VARIABLE` (an FMU parameter), `experiment.KEY` or
`inputs."INSTANCE.VARIABLE".FIELD` (a master signal); a value is TOML (`1e8`, `true`, `"text"`).
"""

from __future__ import annotations

import tomllib

from .errors import InputError
from .scenario import close, key_path, split_ref


def parse_value(text: str):
    """A --set value: TOML syntax when it parses (1e8, true, "x", [1, 2]), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_set(items: list[str] | None) -> list[tuple[str, object]]:
    """`--set KEY=VALUE ...` as (key, value) pairs."""
    out = []
    for item in items or []:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise InputError(f"--set {item!r}: expected INSTANCE.VARIABLE=VALUE")
        out.append((key.strip(), parse_value(value.strip())))
    return out


def split_override_key(key: str, instances=()) -> list[str]:
    """`ema.prsm.clearance` -> fmus.ema.parameters."prsm.clearance";
    `experiment.stop` -> experiment.stop; `inputs."ema.position_command".frequency`."""
    if key.startswith("experiment."):
        return ["experiment", key[len("experiment."):]]
    if key.startswith("inputs."):
        rest = key[len("inputs."):]
        if rest.startswith('"'):
            end = rest.find('"', 1)
            if end < 0 or not rest[end + 1:].startswith("."):
                raise InputError(f"override '{key}': expected inputs.\"INSTANCE.VARIABLE\".FIELD")
            return ["inputs", rest[1:end], rest[end + 2:]]
        raise InputError(f"override '{key}': quote the input name: inputs.\"INSTANCE.VARIABLE\".FIELD")
    inst, var = split_ref(key, instances)
    if not inst or not var:
        raise InputError(f"override '{key}': expected INSTANCE.VARIABLE=VALUE")
    return ["fmus", inst, "parameters", var]


def apply_override(data: dict, key: str, value) -> None:
    parts = split_override_key(key, data.get("fmus") or ())
    fmus, inputs = (v if isinstance(v, dict) else {} for v in (data.get("fmus"), data.get("inputs")))
    if parts[0] == "fmus" and parts[1] not in fmus:
        raise InputError(f"override '{key}': no instance '{parts[1]}'{close(parts[1], fmus)}")
    if parts[0] == "inputs" and parts[1] not in inputs:
        raise InputError(f"override '{key}': no master input '{parts[1]}'{close(parts[1], inputs)}")
    node = data
    for i, p in enumerate(parts[:-1]):
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise InputError(f"override '{key}': {key_path(*parts[:i + 1])} is not a table")
    node[parts[-1]] = value
