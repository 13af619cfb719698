"""Units the project's FMUs declare, as SI base-unit exponents.

FMI 2.0 `UnitDefinitions` describe a unit by the exponents of the SI base units
(kg, m, s, A, K, mol, cd) and of rad, plus a factor and an offset.  A master can
compare two connected variables by these exponents even when their unit names
differ ("N.m" and "J"): that is what `compatible` does.
"""

from __future__ import annotations

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# name -> ({base unit: exponent}, factor).  Append only: FMUs refer to these names.
UNITS: dict[str, tuple[dict[str, int], float]] = {
    "1": ({}, 1.0),
    "m": ({"m": 1}, 1.0),
    "mm": ({"m": 1}, 1e-3),
    "m/s": ({"m": 1, "s": -1}, 1.0),
    "m/s2": ({"m": 1, "s": -2}, 1.0),
    "s": ({"s": 1}, 1.0),
    "Hz": ({"s": -1}, 1.0),
    "kg": ({"kg": 1}, 1.0),
    "kg.m2": ({"kg": 1, "m": 2}, 1.0),
    "m3": ({"m": 3}, 1.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "N/m": ({"kg": 1, "s": -2}, 1.0),
    "N.s/m": ({"kg": 1, "s": -1}, 1.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    "N.m/A": ({"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0),
    "Pa": ({"kg": 1, "m": -1, "s": -2}, 1.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "rad": ({"rad": 1}, 1.0),
    "deg": ({"rad": 1}, 3.141592653589793 / 180.0),
    "rad/s": ({"rad": 1, "s": -1}, 1.0),
    "rad/s2": ({"rad": 1, "s": -2}, 1.0),
    "rad/m": ({"rad": 1, "m": -1}, 1.0),
    "m/rad": ({"m": 1, "rad": -1}, 1.0),
    "1/s": ({"s": -1}, 1.0),
    "A": ({"A": 1}, 1.0),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    "V/A": ({"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    "V/(A.s)": ({"kg": 1, "m": 2, "s": -4, "A": -2}, 1.0),
    "A.s/rad": ({"A": 1, "s": 1, "rad": -1}, 1.0),
    "A/rad": ({"A": 1, "rad": -1}, 1.0),
    "V.s/rad": ({"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1}, 1.0),
    "Ohm": ({"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    "H": ({"kg": 1, "m": 2, "s": -2, "A": -2}, 1.0),
    "Wb": ({"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0),
    "K": ({"K": 1}, 1.0),
    "1/s2": ({"s": -2}, 1.0),  # EMA position-loop integral gain
    # the EMA's losses and thermal network
    "1/K": ({"K": -1}, 1.0),
    "T": ({"kg": 1, "s": -2, "A": -1}, 1.0),
    "W/kg": ({"m": 2, "s": -3}, 1.0),
    "J/K": ({"kg": 1, "m": 2, "s": -2, "K": -1}, 1.0),
    "K/W": ({"kg": -1, "m": -2, "s": 3, "K": 1}, 1.0),
}


def exponents(unit: str) -> tuple[int, ...]:
    """The base-unit exponents of a unit of the table, in BASE_UNITS order."""
    exps, _ = UNITS[unit]
    return tuple(exps.get(b, 0) for b in BASE_UNITS)
