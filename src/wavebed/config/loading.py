"""Reading a case file: TOML, the schema, and the files the case names."""

from __future__ import annotations

import tomllib

from pathlib import Path


from wavebed.errors import CaseFileError
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.physics.forcing import read_series
from wavebed.config.case import Case
from wavebed.config.options import case_from_dict


def load_case(path: str | Path) -> Case:
    """Read and validate a case file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise CaseFileError(f"{path}: cannot read the case file ({error.strerror})") from None
    except UnicodeDecodeError as error:
        raise CaseFileError(f"{path}: not a UTF-8 text file (byte {error.start}: {error.reason}); a case file is TOML in UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseFileError(f"{path}: not valid TOML: {error}") from None
    case = case_from_dict(data, str(path))
    case.source = path.resolve()
    check_files(case)
    return case


def check_files(case: Case) -> None:
    """Read the files a case names besides its bed (a free-stream CSV) and refuse a bad one,
    naming the key, the file and what is allowed: at load, before any output is made."""
    if fluid_discretisations[case.coupling.fluid].forced and case.forcing.file is not None:
        read_series(case.resolve(case.forcing.file))
