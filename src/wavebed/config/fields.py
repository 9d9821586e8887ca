"""What a key's annotation says, for the annotated case writer, the reference and the messages: its
field by dotted name, its unit, range and registry."""

from __future__ import annotations

import typing


from pydantic import BaseModel

import annotated_types as at

from wavebed.quantities import (
    SIUnit,
)
from wavebed.errors import CaseFileError
from wavebed.config.case import Case


def key_field(dotted_key: str):
    """The pydantic field of a dotted case key (``waves.steepness``)."""
    model: type[BaseModel] = Case
    *sections, last = dotted_key.split(".")
    for section in sections:
        field = model.model_fields.get(section)
        if field is None or not (isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel)):
            raise CaseFileError(f"unknown section '{section}' in key '{dotted_key}'")
        model = field.annotation
    if last not in model.model_fields:
        raise CaseFileError(f"unknown key '{dotted_key}'; allowed in [{'.'.join(sections) or 'top level'}]: {', '.join(sorted(model.model_fields))}")
    return model.model_fields[last]


def annotation_markers(annotation, kind: type) -> list:
    """Metadata objects of type ``kind`` anywhere inside an annotation (unions, lists)."""
    found = [m for m in getattr(annotation, "__metadata__", ()) if isinstance(m, kind)]
    for arg in typing.get_args(annotation) or ():
        found += annotation_markers(arg, kind)
    return found


def field_units(field) -> str | None:
    """The SI unit of a case key's field ("1" for pure numbers), None where it is not a quantity."""
    units = [m for m in field.metadata if isinstance(m, SIUnit)] + annotation_markers(field.annotation, SIUnit)
    return str(units[0]) if units else None


def field_range(field) -> str:
    """The allowed range of a numeric case key, as text ("> 0, <= 100"): the tightest bound of each
    kind, from the key's own constraints and those of its quantity type."""
    lower = upper = None
    for marker in list(field.metadata) + annotation_markers(field.annotation, at.BaseMetadata):
        for kind, symbol, side in ((at.Gt, ">", "low"), (at.Ge, ">=", "low"), (at.Lt, "<", "high"), (at.Le, "<=", "high")):
            if isinstance(marker, kind):
                value = getattr(marker, {"low": "gt" if kind is at.Gt else "ge", "high": "lt" if kind is at.Lt else "le"}[side])
                if side == "low" and (lower is None or value > lower[1]):
                    lower = (symbol, value)
                if side == "high" and (upper is None or value < upper[1]):
                    upper = (symbol, value)
    return ", ".join(f"{symbol} {value:g}" for symbol, value in filter(None, (lower, upper)))
