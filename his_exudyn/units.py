"""Units: parameters are SI numbers, or strings ``"<number> <unit>"`` converted here.

A unit of the wrong kind for a parameter (``diameter = "7 bar"``) is an error naming both,
never a silent conversion.  Dimensions are written as short strings (``"m"``, ``"Pa"``...).
"""

from __future__ import annotations

import math
import re

# dimension name -> {unit spelling: factor to SI}
_UNITS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3},
    "m^2": {"m^2": 1.0, "mm^2": 1e-6, "cm^2": 1e-4},
    "m^3": {"m^3": 1.0, "l": 1e-3, "L": 1e-3, "ml": 1e-6, "mL": 1e-6, "cm^3": 1e-6,
            "cc": 1e-6, "mm^3": 1e-9},
    "kg": {"kg": 1.0, "g": 1e-3, "t": 1e3},
    "kg m^2": {"kg m^2": 1.0, "kg*m^2": 1.0, "kgm^2": 1.0},
    "s": {"s": 1.0, "ms": 1e-3, "min": 60.0},
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "bar": 1e5, "mbar": 1e2,
           "psi": 6894.757293168},
    "N": {"N": 1.0, "kN": 1e3},
    "m/s": {"m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2, "km/h": 1.0 / 3.6},
    "N/m": {"N/m": 1.0, "kN/m": 1e3, "N/mm": 1e3, "MN/m": 1e6},
    "N s/m": {"N s/m": 1.0, "Ns/m": 1.0, "N.s/m": 1.0, "kN s/m": 1e3, "kNs/m": 1e3},
    "Pa s": {"Pa s": 1.0, "Pa.s": 1.0, "N s/m^2": 1.0, "N.s/m^2": 1.0, "mPa s": 1e-3,
             "cP": 1e-3},
    "kg/m^3": {"kg/m^3": 1.0, "g/cm^3": 1e3, "g/ml": 1e3},
    "Pa s/m^3": {"Pa s/m^3": 1.0, "kg/(s m^4)": 1.0, "kg/s.m^4": 1.0, "kg/s m^4": 1.0,
                 "bar s/l": 1e8, "MPa s/m^3": 1e6},
    "Pa s^2/m^6": {"Pa s^2/m^6": 1.0, "kg/m^7": 1.0},
    "m/s^2": {"m/s^2": 1.0, "g0": 9.80665},
    "rad": {"rad": 1.0, "deg": math.pi / 180.0},
    "m^3/s": {"m^3/s": 1.0, "l/s": 1e-3, "l/min": 1e-3 / 60.0},
    "Hz": {"Hz": 1.0},
    "1": {"": 1.0, "1": 1.0, "-": 1.0},
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


class UnitError(ValueError):
    """A quantity string with an unknown unit or a unit of the wrong dimension."""


#: how a TOML/Python value of the wrong type is named in messages ("got a table")
_TYPE_NAMES = {"str": "a string", "int": "an integer", "float": "a number", "bool": "a boolean",
               "dict": "a table", "list": "an array", "tuple": "an array", "NoneType": "nothing",
               "date": "a date", "datetime": "a date-time", "time": "a time of day"}


def type_name(value) -> str:
    """A user's word for the type of ``value`` (TOML vocabulary: table, array, date...)."""
    name = type(value).__name__
    return _TYPE_NAMES.get(name, f"a {name}")


def show(value, limit: int = 40) -> str:
    """``repr(value)`` shortened to ``limit`` characters, control characters escaped, so that a
    message about any value stays one readable line."""
    if isinstance(value, bool):  # TOML spelling: the user wrote true/false
        return "true" if value else "false"
    if isinstance(value, int) and abs(value) > 10 ** 15:
        return f"{float(value):.3g}" if abs(value) < 10 ** 308 else "a number beyond 1e308"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 5] + "...." + text[-1]


def to_si(value, dimension: str) -> float:
    """Return ``value`` in SI: a number is taken as SI, ``"7.07 mm"`` is converted.

    Raises :class:`UnitError` (message without the parameter name; the caller adds it).
    """
    if isinstance(value, bool):
        raise UnitError(f"expected a number in {dimension}, got {'true' if value else 'false'}")
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:  # a TOML integer beyond the float range
            raise UnitError(f"expected a number in {dimension}, got an integer beyond 1e308") from None
    if not isinstance(value, str):
        raise UnitError(f"expected a number in {dimension}, got {type_name(value)}")
    m = _QUANTITY.match(value)
    if not m:
        raise UnitError(f"expected a number in {dimension} or '<number> <unit>', got {show(value)}")
    number, unit = float(m.group(1)), m.group(2)
    table = _UNITS.get(dimension, {dimension: 1.0})
    if unit == "":
        return number
    if dimension == "1" and unit not in table:
        raise UnitError(f"expected a plain number without a unit, got unit {show(unit)}")
    if unit in table:
        return number * table[unit]
    for dim, units in _UNITS.items():
        if unit in units:
            raise UnitError(f"unit '{unit}' is a {dim} unit, expected {dimension}")
    close = [u for u in table if u.casefold() == unit.casefold()]
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise UnitError(f"unknown unit {show(unit)} (expected {dimension}: {', '.join(table)}{hint})")
