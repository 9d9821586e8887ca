"""The metadata every wavebed NetCDF file carries: CF-1.10 and ACDD-1.3 attributes in one place,
so particles.nc, fluid.nc, the bed file and a sweep's summary.nc say the same things the same way.

Simulated time is in seconds since a nominal epoch, as CF requires of a time axis; the epoch is
the start of the run and means no calendar date. wavebed's readers open files with
``decode_times=False``, so ``ds.time`` stays plain seconds of simulated time.
"""

from __future__ import annotations

import datetime
import sys

import wavebed

CONVENTIONS = "CF-1.10, ACDD-1.3"
TIME_UNITS = "seconds since 1970-01-01 00:00:00"
"""CF units of simulated time: t = 0 at the start of the run, placed at a nominal epoch."""

REFERENCES = (
    "Oda, Shigematsu & Wada: Numerical simulation of the movement of bottom sediment particles by waves "
    "(the model wavebed starts from; see docs/model.md for the models added since)"
)

TIME_ATTRIBUTES = {
    "units": TIME_UNITS,
    "calendar": "proleptic_gregorian",
    "standard_name": "time",
    "long_name": "simulated time since the start of the run",
    "axis": "T",
    "comment": "the epoch is nominal: t = 0 is the start of the run, not a date",
}


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def global_attributes(title: str, summary: str, *, keywords: str = "sediment transport, waves, DEM, CFD-DEM") -> dict[str, str]:
    """ACDD/CF global attributes of a new file; ``history`` records when and by which command."""
    created = _now()
    command = " ".join(["wavebed", *sys.argv[1:]]) if sys.argv and sys.argv[0].endswith("wavebed") else "wavebed (Python API)"
    return {
        "Conventions": CONVENTIONS,
        "title": title,
        "summary": summary,
        "keywords": keywords,
        "source": f"wavebed {wavebed.__version__}: grain-resolved DEM coupled to a volume-averaged fluid",
        "references": REFERENCES,
        "product_version": wavebed.__version__,
        "date_created": created,
        "history": f"{created} created by {command}",
    }


def vertical_attributes(long_name: str) -> dict[str, str]:
    """A height above the floor as a CF vertical coordinate."""
    return {"units": "m", "long_name": long_name, "axis": "Z", "positive": "up"}
