"""Units at the edges: quantities in case files and on the command line.

Inside wavebed every number is SI. A case-file value may be a plain number (taken as SI) or a
string with a unit, ``"2 mm"``, ``"1e-5 s"``, ``"2.65 g/cm^3"``; the unit is checked against the
dimension the key expects and converted to SI once, on load.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

# Dimensions are exponent triples over (metre, kilogram, second).
Dimension = tuple[int, int, int]

DIMENSIONLESS: Dimension = (0, 0, 0)
LENGTH: Dimension = (1, 0, 0)
MASS: Dimension = (0, 1, 0)
TIME: Dimension = (0, 0, 1)
VELOCITY: Dimension = (1, 0, -1)
ACCELERATION: Dimension = (1, 0, -2)
DENSITY: Dimension = (-3, 1, 0)
STIFFNESS: Dimension = (0, 1, -2)  # N/m
DAMPING: Dimension = (0, 1, -1)  # kg/s = N s/m
RATE: Dimension = (0, 0, -1)
KINEMATIC_VISCOSITY: Dimension = (2, 0, -1)
PRESSURE: Dimension = (-1, 1, -2)
PRESSURE_GRADIENT: Dimension = (-2, 1, -2)

DIMENSION_NAMES = {
    DIMENSIONLESS: "a pure number",
    LENGTH: "a length (m, cm, mm, um)",
    MASS: "a mass (kg, g, mg)",
    TIME: "a time (s, ms, us, min, h)",
    VELOCITY: "a velocity (m/s, cm/s)",
    ACCELERATION: "an acceleration (m/s^2, cm/s^2)",
    DENSITY: "a density (kg/m^3, g/cm^3)",
    STIFFNESS: "a stiffness (N/m, dyn/cm)",
    DAMPING: "a damping coefficient (kg/s, N s/m, g/s)",
    RATE: "a rate (1/s, Hz)",
    KINEMATIC_VISCOSITY: "a kinematic viscosity (m^2/s, cm^2/s, St)",
    PRESSURE: "a pressure (Pa, kPa)",
    PRESSURE_GRADIENT: "a pressure gradient (Pa/m)",
}

_PREFIXES = {"": 1.0, "k": 1e3, "c": 1e-2, "m": 1e-3, "u": 1e-6, "µ": 1e-6, "n": 1e-9}
# unit symbol -> (factor to SI, dimension); prefixes apply to the ones marked True
_UNITS: dict[str, tuple[float, Dimension, bool]] = {
    "m": (1.0, LENGTH, True),
    "g": (1e-3, MASS, True),
    "s": (1.0, TIME, True),
    "min": (60.0, TIME, False),
    "h": (3600.0, TIME, False),
    "N": (1.0, (1, 1, -2), True),
    "dyn": (1e-5, (1, 1, -2), False),
    "Pa": (1.0, (-1, 1, -2), True),
    "Hz": (1.0, RATE, True),
    "St": (1e-4, KINEMATIC_VISCOSITY, True),
    "1": (1.0, DIMENSIONLESS, False),
    "rad": (1.0, DIMENSIONLESS, False),
    "deg": (math.pi / 180.0, DIMENSIONLESS, False),
}

_TOKEN = re.compile(r"^([A-Za-zµ]+|1)(?:\^?(-?\d+))?$")


class UnitError(ValueError):
    """A quantity whose unit is unknown or of the wrong dimension."""


def _parse_symbol(symbol: str) -> tuple[float, Dimension]:
    match = _TOKEN.match(symbol)
    if not match:
        raise UnitError(f"cannot read unit {symbol!r}")
    name, power = match.group(1), int(match.group(2) or 1)
    if name in _UNITS:
        factor, dim, _ = _UNITS[name]
    else:
        for prefix, scale in _PREFIXES.items():
            base = name[len(prefix) :]
            if prefix and name.startswith(prefix) and base in _UNITS and _UNITS[base][2]:
                factor, dim = scale * _UNITS[base][0], _UNITS[base][1]
                break
        else:
            raise UnitError(f"unknown unit {name!r}")
    return factor**power, (dim[0] * power, dim[1] * power, dim[2] * power)


def parse_unit(unit: str) -> tuple[float, Dimension]:
    """Return (factor to SI, dimension) of a unit expression such as ``kg/m^3`` or ``N s/m``."""
    unit = unit.strip()
    if not unit:
        return 1.0, DIMENSIONLESS
    factor, dim = 1.0, [0, 0, 0]
    numerator, *denominators = unit.split("/")
    for sign, part in [(1, numerator)] + [(-1, d) for d in denominators]:
        for symbol in part.replace("*", " ").replace("·", " ").split():
            f, d = _parse_symbol(symbol)
            factor *= f**sign
            for axis in range(3):
                dim[axis] += sign * d[axis]
    return factor, (dim[0], dim[1], dim[2])


_RATIO = re.compile(r"^\s*(\d+(?:\.\d*)?)\s*:\s*(\d+(?:\.\d*)?)\s*$")

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:\s*/\s*\d+(?:\.\d*)?)?)\s*(.*)$")


def to_si(value: object, dimension: Dimension) -> float:
    """Convert a number (SI) or a ``"number unit"`` string to SI, checking its dimension.

    A ratio ``"1/20"`` is accepted for pure numbers.
    """
    if isinstance(value, bool):
        raise UnitError(f"expected {DIMENSION_NAMES[dimension]}, got a boolean")
    if isinstance(value, (int, float)):
        number = float(value)
        if not math.isfinite(number):
            raise UnitError(f"expected {DIMENSION_NAMES[dimension]}, got {value!r}: not a finite number")
        return number
    if not isinstance(value, str):
        raise UnitError(f"expected {DIMENSION_NAMES[dimension]}, got {type(value).__name__}")
    ratio = _RATIO.match(value)
    if ratio and dimension == DIMENSIONLESS:  # "1:20", as wave steepness is often written
        numerator, denominator = float(ratio.group(1)), float(ratio.group(2))
        if denominator == 0:
            raise UnitError(f"{value!r}: a ratio with a zero denominator")
        return numerator / denominator
    match = _NUMBER.match(value)
    if not match:
        raise UnitError(f"cannot read {value!r} as {DIMENSION_NAMES[dimension]}")
    number_text, unit_text = match.group(1), match.group(2)
    if "/" in number_text:
        numerator, denominator = (Fraction(part.strip()) for part in number_text.split("/"))
        if denominator == 0:
            raise UnitError(f"{value!r}: a fraction with a zero denominator")
        number = float(numerator / denominator)
    else:
        number = float(number_text)
    factor, dim = parse_unit(unit_text)
    if not unit_text.strip():
        dim = dimension  # a bare number is SI, in a string as in a TOML number or --set
    if dim != dimension:
        raise UnitError(
            f"{value!r} has unit {unit_text!r}, but {DIMENSION_NAMES[dimension]} is expected"
        )
    if not math.isfinite(number * factor):
        raise UnitError(f"{value!r} is not a finite number")
    return number * factor
