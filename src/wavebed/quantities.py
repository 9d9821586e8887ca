"""The types of case-file values: a quantity in SI with its unit and a physically sane range, and
a name that must be registered. Sub-models that declare their own keys (``physics/contact.py``)
use them, as does the schema (``config/``), so they sit below both."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BeforeValidator, Field

from wavebed import units


class SIUnit(str):
    """Marks a field's SI unit (used by the annotated case writer and the reference docs)."""


def quantity(dimension: units.Dimension):
    def convert(value: Any) -> Any:
        try:
            return units.to_si(value, dimension)
        except units.UnitError as error:
            raise ValueError(str(error)) from None

    return BeforeValidator(convert)


# Each quantity has a physically sane range; a key narrows it where its meaning does.
Length = Annotated[float, quantity(units.LENGTH), Field(gt=0, le=1000), SIUnit("m")]
Time = Annotated[float, quantity(units.TIME), Field(gt=0, le=1.0e6), SIUnit("s")]
Density = Annotated[float, quantity(units.DENSITY), Field(ge=0.1, le=25000), SIUnit("kg/m^3")]
Stiffness = Annotated[float, quantity(units.STIFFNESS), Field(gt=0, le=1.0e12), SIUnit("N/m")]
Damping = Annotated[float, quantity(units.DAMPING), Field(ge=0, le=1.0e6), SIUnit("kg/s")]
Rate = Annotated[float, quantity(units.RATE), Field(ge=0, le=1.0e6), SIUnit("1/s")]
Acceleration = Annotated[float, quantity(units.ACCELERATION), Field(ge=0.01, le=1000), SIUnit("m/s^2")]
KinematicViscosity = Annotated[float, quantity(units.KINEMATIC_VISCOSITY), Field(ge=1.0e-8, le=1.0), SIUnit("m^2/s")]
Friction = Annotated[float, Field(ge=0, le=10)]
Ratio = Annotated[float, quantity(units.DIMENSIONLESS), SIUnit("1")]
Velocity = Annotated[float, quantity(units.VELOCITY), SIUnit("m/s")]
PressureGradient = Annotated[float, quantity(units.PRESSURE_GRADIENT), SIUnit("Pa/m")]


def registered(registry):
    def check(value: Any) -> Any:
        if not isinstance(value, str) or value not in registry:
            raise ValueError(f"unknown {registry.kind} {value!r}; known: {', '.join(registry.names())}")
        return value

    return BeforeValidator(check)
