"""Cases from dicts and from the command line's options (``--set``, ``--end-time``), and keys read
and set by their dotted name."""

from __future__ import annotations


from typing import Any

from pydantic import ValidationError

from wavebed.errors import CaseFileError
from wavebed.config.case import Case
from wavebed.config.messages import format_validation_error
from wavebed.config.sections import Section


def case_from_dict(data: dict, origin: str = "case") -> Case:
    try:
        return Case.model_validate(data)
    except ValidationError as error:
        raise CaseFileError(format_validation_error(error, data, origin)) from None


def case_from_options(options: dict[str, tuple[str, Any]], origin: str, base: dict | None = None) -> Case:
    """A case from command-line options, each given as ``option: (dotted key, value)``, over the
    sections of ``base``, validated like a case file; an error names the option, not the key."""
    data = _option_data(options, base)
    try:
        return Case.model_validate(data)
    except ValidationError as error:
        raise _option_error(error, options, origin, ()) from None


def sections_from_options(options: dict[str, tuple[str, Any]], origin: str, sections: tuple[str, ...]) -> dict[str, Section]:
    """The named sections alone (e.g. ``("waves", "grains", "fluid")``) from command-line options,
    each validated on its own: for a command that reads only these, so that no check of a section
    it does not use (the contact of a grain size) can refuse it. An error names the option."""
    data = _option_data(options, None)
    result = {}
    for name in sections:
        model = Case.model_fields[name].annotation
        values = data.get(name, {})
        if name == "grains" and "count" not in values:
            values = {"layers": 1.0, **values}
        try:
            result[name] = model.model_validate(values)
        except ValidationError as error:
            raise _option_error(error, options, origin, (name,)) from None
    return result


def _option_data(options: dict[str, tuple[str, Any]], base: dict | None) -> dict:
    data: dict = {section: dict(values) for section, values in (base or {}).items()}
    for key, value in options.values():
        *sections, last = key.split(".")
        target = data
        for section in sections:
            target = target.setdefault(section, {})
        target[last] = value
    return data


def _option_error(error: ValidationError, options: dict[str, tuple[str, Any]], origin: str, prefix: tuple[str, ...]) -> CaseFileError:
    by_key = {tuple(key.split(".")): (option, value) for option, (key, value) in options.items()}
    lines = []
    for item in error.errors():
        loc = prefix + tuple(str(k) for k in item["loc"])
        message = item["msg"].removeprefix("Value error, ")
        if loc in by_key:
            option, value = by_key[loc]
            lines.append(f"{origin}: {option} {value!r}: {message}")
        else:
            lines.append(f"{origin}: {message}")
    return CaseFileError("\n".join(lines))


def key_value(case: Case, dotted_key: str) -> Any:
    """The validated (SI) value of a dotted case key."""
    value: Any = case
    for part in dotted_key.split("."):
        value = getattr(value, part)
    return value


def set_value(case: Case, dotted_key: str, value: Any, *, origin: str | None = None) -> Case:
    """A copy of ``case`` with one key changed (``waves.steepness``), validated like the file;
    ``origin`` names where the value came from in an error (default ``--set KEY``)."""
    data = case.model_dump(mode="json")
    *sections, last = dotted_key.split(".")
    target = data
    for section in sections:
        if not isinstance(target.get(section), dict):
            raise CaseFileError(f"unknown section '{section}' in key '{dotted_key}'")
        target = target[section]
    target[last] = value
    new = case_from_dict(data, origin or f"--set {dotted_key}")
    new.source = case.source
    return new
