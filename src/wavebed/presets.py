"""Built-in cases, and the annotated case-file writer behind ``wavebed init``."""

from __future__ import annotations

import typing
from fractions import Fraction

import tomli_w
from pydantic import BaseModel

from wavebed.config import Case, SIUnit, case_from_dict
from wavebed.physics import waves
from wavebed.registry import Registry

presets: Registry[dict] = Registry("preset")

_PAPER = (
    "Oda, Shigematsu & Wada, 'Numerical simulation of the movement of bottom sediment particles by "
    "waves' (Osaka City University, mid-1990s); constants of its table 2 in SI."
)

presets.register("oda1995-a")(
    {
        "name": "oda1995-a",
        "description": f"Case A of {_PAPER} h = 5 cm, T = 2 s.",
        "grains": {"layers": 6},
        "waves": {"depth": 0.05, "period": 2.0, "steepness": 1 / 20},
        "time": {"end_time": 2.0},
    }
)
presets.register("oda1995-b")(
    {
        "name": "oda1995-b",
        "description": f"Case B of {_PAPER} h = 50 cm, T = 4 s.",
        "grains": {"layers": 6},
        "waves": {"depth": 0.5, "period": 4.0, "steepness": 5 / 100},
        "time": {"end_time": 4.0},
    }
)


def preset_case(name: str, steepness: float | None = None) -> Case:
    data = {key: dict(value) if isinstance(value, dict) else value for key, value in presets[name].items()}
    if steepness is not None:
        data["waves"] = {**data["waves"], "steepness": steepness}
    return case_from_dict(data, f"preset {name}")


def _comment(text: str, indent: str = "") -> list[str]:
    return [f"{indent}# {line}".rstrip() for line in text.splitlines()]


def _allowed_values(annotation) -> str | None:
    for arg in typing.get_args(annotation) or ():
        found = _allowed_values(arg)
        if found:
            return found
    if typing.get_origin(annotation) is typing.Literal:
        return ", ".join(repr(v) for v in typing.get_args(annotation))
    return None


def _field_notes(field) -> str:
    notes = []
    units = [m for m in field.metadata if isinstance(m, SIUnit)] + _markers(field.annotation, SIUnit)
    if units and units[0] != "1":
        notes.append(f"[{units[0]}]")
    allowed = _allowed_values(field.annotation)
    if allowed:
        notes.append(f"one of {allowed}")
    for registry in _markers(field.annotation, Registry) + [m for m in field.metadata if isinstance(m, Registry)]:
        notes.append(f"one of {', '.join(repr(n) for n in registry.names())}")
    return " ".join(notes)


def _markers(annotation, kind: type) -> list:
    """Metadata objects of type ``kind`` anywhere inside an annotation (unions, lists)."""
    found = [m for m in getattr(annotation, "__metadata__", ()) if isinstance(m, kind)]
    for arg in typing.get_args(annotation) or ():
        found += _markers(arg, kind)
    return found


def _render_section(model: BaseModel, name: str, lines: list[str]) -> None:
    lines.append("")
    doc = (type(model).__doc__ or "").strip()
    if doc:
        lines += _comment(doc)
    lines.append(f"[{name}]")
    nested = []
    for key, field in type(model).model_fields.items():
        value = getattr(model, key)
        if isinstance(value, BaseModel):
            nested.append((key, value))
            continue
        description = (field.description or "").strip()
        notes = _field_notes(field)
        lines += _comment(f"{description} {notes}".strip())
        if value is None:
            lines.append(f"# {key} =")
        else:
            lines.append(tomli_w.dumps({key: value}).strip())
    for key, value in nested:
        _render_section(value, f"{name}.{key}", lines)


def render_case(case: Case, header: str = "") -> str:
    """The whole case as TOML, every key present and explained (units, allowed values)."""
    lines = _comment(header) if header else []
    lines += [
        "# Values are SI unless a unit is written: \"2 mm\", \"1e-5 s\", \"2.65 g/cm^3\".",
        "# Reference of every key: docs/case-file.md.",
        "",
    ]
    for key, field in Case.model_fields.items():
        value = getattr(case, key)
        if isinstance(value, BaseModel):
            continue
        lines += _comment((field.description or "").strip())
        lines.append(tomli_w.dumps({key: value}).strip())
    for key in Case.model_fields:
        value = getattr(case, key)
        if isinstance(value, BaseModel):
            _render_section(value, key, lines)
    return "\n".join(lines) + "\n"


def describe_waves(case: Case) -> str:
    w, g = case.waves, case.fluid.gravity
    length = waves.wavelength(w.depth, w.period, g)
    height = w.steepness * length
    fraction = Fraction(w.steepness).limit_denominator(1000)
    text = (
        f"waves: h = {w.depth:g} m, T = {w.period:g} s -> L = {length:.4f} m (linear dispersion); "
        f"H/L = {fraction} -> H = {height * 100:.3f} cm, u_b = "
        f"{waves.near_bed_velocity_amplitude(height, w.depth, w.period, g) * 100:.2f} cm/s at the bed"
    )
    warning = waves.breaking_warning(height, w.depth)
    return text + (f"\nwarning: {warning}" if warning else "")
