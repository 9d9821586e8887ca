"""Case files: TOML, validated on load into typed, SI-valued objects.

Every quantity may be written as a plain number (SI) or as ``"value unit"``; see
:mod:`wavebed.units`. An unknown key or a bad value is a :class:`~wavebed.errors.CaseFileError`
that names the key, the value given and what is allowed. ``docs/case-file.md`` documents every key.

* :mod:`~wavebed.config.sections`: one class per ``[section]``, its keys and checks;
* :mod:`~wavebed.config.case`: the whole case and the checks across sections;
* :mod:`~wavebed.config.loading`: reading a case file and the files it names;
* :mod:`~wavebed.config.options`: cases from dicts and command-line options, keys by dotted name;
* :mod:`~wavebed.config.messages`: how a validation error reads;
* :mod:`~wavebed.config.fields`: what a key's annotation says (unit, range, registry);
* :mod:`~wavebed.config.changes`: what changed since a bed or a checkpoint was made.
"""

from wavebed.config.case import Case, buoyant_gravity
from wavebed.config.changes import changed_keys, changed_since
from wavebed.config.fields import annotation_markers, field_range, field_units, key_field
from wavebed.config.loading import check_files, load_case
from wavebed.config.messages import format_validation_error
from wavebed.config.options import case_from_dict, case_from_options, key_value, sections_from_options, set_value
from wavebed.config.sections import (
    DEEP_WATER_KH,
    MAX_GRAINS,
    BedConfig,
    CheckpointConfig,
    ColumnConfig,
    ContactConfig,
    ContactLawKeys,
    CouplingConfig,
    DomainConfig,
    FluidConfig,
    ForcingConfig,
    GrainsConfig,
    GridConfig,
    OutputConfig,
    Section,
    TimeConfig,
    TracksConfig,
    WavesConfig,
)

__all__ = [
    "DEEP_WATER_KH", "MAX_GRAINS", "BedConfig", "Case", "CheckpointConfig", "ColumnConfig", "ContactConfig", "ContactLawKeys",
    "CouplingConfig", "DomainConfig", "FluidConfig", "ForcingConfig", "GrainsConfig", "GridConfig", "OutputConfig", "Section",
    "TimeConfig", "TracksConfig", "WavesConfig", "annotation_markers", "buoyant_gravity", "case_from_dict", "case_from_options",
    "changed_keys", "changed_since", "check_files", "field_range", "field_units", "format_validation_error", "key_field",
    "key_value", "load_case", "sections_from_options", "set_value",
]
