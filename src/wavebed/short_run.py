"""``WAVEBED_SHORT_RUN``: a tutorial's commands as written, without their wait. Set to a number of
seconds, it cuts every run the package starts (``wavebed run``, a sweep's or a study's runs) to
that much simulated time, and every bed's settling to that much, keeping the bed as it then is;
a study (``reproduce``, ``validate``) takes its ``--quick`` settings. Each cut is said in a
warning line; nothing else changes. The docs test runs the README and the
tutorials so (``tests/regression/test_docs_run.py``)."""

from __future__ import annotations

import math
import os
import warnings

from wavebed.errors import CaseFileError

VARIABLE = "WAVEBED_SHORT_RUN"


class ShortRunWarning(UserWarning):
    """A run or a settling cut short by ``WAVEBED_SHORT_RUN``."""


def short_run_time() -> float | None:
    """The simulated time [s] ``WAVEBED_SHORT_RUN`` allows, or None when it is not set."""
    text = os.environ.get(VARIABLE, "").strip()
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise CaseFileError(f"{VARIABLE} = {text!r}: allowed a positive number of seconds of simulated time, or unset")
    return value


def shortened(time: float, what: str) -> float:
    """``time`` [s], or the shorter time ``WAVEBED_SHORT_RUN`` allows, said in a warning."""
    limit = short_run_time()
    if limit is None or limit >= time:
        return time
    warnings.warn(f"{VARIABLE} = {limit:g} s: {what} stops at {limit:g} s of its {time:g} s", ShortRunWarning, stacklevel=2)
    return limit


def study_shortened(what: str, flag: str = "--quick") -> bool:
    """Whether a study (or an example script: ``flag="--short"``) takes its ``flag`` settings under
    ``WAVEBED_SHORT_RUN``, said in a warning."""
    limit = short_run_time()
    if limit is not None:
        warnings.warn(f"{VARIABLE} = {limit:g} s: {what} takes its {flag} settings", ShortRunWarning, stacklevel=2)
    return limit is not None
