"""How a validation error reads: one line naming the key, the value given and what is allowed."""

from __future__ import annotations


from typing import Any

from pydantic import BaseModel, ValidationError

from wavebed.errors import CaseFileError
from wavebed.config.case import Case
from wavebed.config.fields import field_units, key_field


def _allowed(model: type[BaseModel], loc: tuple) -> list[str]:
    """Keys allowed in the section at ``loc`` (for error messages)."""
    for key in loc[:-1]:
        field = model.model_fields.get(str(key))
        annotation = getattr(field, "annotation", None)
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return sorted(model.model_fields)


def _lookup(data: Any, loc: tuple) -> Any:
    for key in loc:
        if isinstance(data, dict) and key in data:
            data = data[key]
        elif isinstance(data, list) and isinstance(key, int) and key < len(data):
            data = data[key]
        else:
            return None
    return data


def format_validation_error(error: ValidationError, data: dict, origin: str) -> str:
    """One line per bad key: where it came from, the key, the value given and what is allowed."""
    lines = []
    for item in error.errors():
        loc = tuple(k for k in item["loc"] if k not in ("function-after",))
        key = ".".join(str(k) for k in loc) or "(top level)"
        if item["type"] == "extra_forbidden":
            allowed = ", ".join(_allowed(Case, loc)) or "none"
            section = ".".join(str(k) for k in loc[:-1]) or "top level"
            if isinstance(item["input"], dict):  # a misspelled section: its table would bury the name
                lines.append(f"{origin}: unknown section [{key}]; allowed in [{section}]: {allowed}")
            else:
                lines.append(f"{origin}: unknown key '{key}' (value {item['input']!r}); allowed in [{section}]: {allowed}")
            continue
        message = item["msg"].removeprefix("Value error, ")
        if not loc:  # a check across sections names its keys itself
            lines.append(f"{origin}: {message}")
            continue
        value = _lookup(data, loc)
        # a check of a whole section names its keys itself: its table would bury them
        shown = f" = {value!r}" if value is not None and not isinstance(value, dict) else ""
        lines.append(f"{origin}: {key}{shown}: {message}{_bare_number_hint(loc, value, item['type'])}")
    return "\n".join(lines)


SMALLER_UNITS = {"m": "mm", "s": "ms"}
"""The unit a bare number too large for a length or a time was probably meant in."""


def _bare_number_hint(loc: tuple, value: Any, kind: str) -> str:
    """For a bare number above a length's or a time's range: that bare numbers are SI, and the
    quantity it was probably meant as (``grains.diameter = 2`` -> '2 mm')."""
    if kind not in ("less_than_equal", "less_than") or isinstance(value, bool) or not isinstance(value, (int, float)):
        return ""
    try:
        field = key_field(".".join(str(k) for k in loc))
    except CaseFileError:
        return ""
    unit = field_units(field)
    if unit not in SMALLER_UNITS:
        return ""
    return f" (a bare number is in {unit}: did you mean '{value:g} {SMALLER_UNITS[unit]}'?)"
