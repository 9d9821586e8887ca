"""Bedload in a quasi-2D flume, Frey (2014) experiment 6: the measured profiles, the run's, the
report's section."""

from __future__ import annotations

import math
from importlib.resources import files
from pathlib import Path

import numpy as np

from wavebed.analysis import figures
from wavebed.analysis.runs import (
    grain_profiles,
)
from wavebed.config import Case
from wavebed.output.netcdf import open_particles


FLUME_DATA = "frey2014_exp6.csv"


FLUME_TRANSPORT_FACTOR = 2.0
"""The simulated transport rate is asked to be within this factor of the measured one (the band
within which bedload formulas are usually judged, e.g. Ribberink 1998)."""


def flume_data() -> dict[str, np.ndarray]:
    """Frey's (2014) measured profiles of experiment 6: z/d, solid fraction, bead velocity [m/s]."""
    lines = [line for line in files("wavebed.data").joinpath(FLUME_DATA).read_text().splitlines() if line and not line.startswith("#")]
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])  # below its header line
    return {"z_over_d": table[:, 0], "solid_fraction": table[:, 1], "particle_velocity": table[:, 2]}


def measure_flume(folder: Path, case: Case) -> dict:
    """The flume's time-averaged profiles over the second half, beside the data, and the
    transport rates q = ∫ φ u dz [m²/s] of both."""
    d = case.grains.diameter
    with open_particles(folder) as ds:
        # the second half of what the run holds (all of it, or less when cut short)
        z, fraction, velocity = grain_profiles(ds.load(), case.column.channel_width, start_time=0.5 * float(ds.time.values[-1]))
    data = flume_data()
    simulated = float(np.nansum(fraction * np.nan_to_num(velocity)) * (z[1] - z[0]))
    measured = float(np.trapezoid(data["solid_fraction"] * data["particle_velocity"], data["z_over_d"] * d))

    def surface(z_over_d, phi):
        """The bed surface: the highest height where the solid fraction is still 0.25."""
        above = np.flatnonzero(phi >= 0.25)
        return float(z_over_d[above[-1]]) if above.size else math.nan

    return {
        "z_over_d": z / d, "solid_fraction": fraction, "particle_velocity": velocity, "data": data,
        "transport_simulated": simulated, "transport_measured": measured,
        "surface_simulated": surface(z / d, fraction), "surface_measured": surface(data["z_over_d"], data["solid_fraction"]),
        "time": case.time.end_time,
    }


def flume_section(flume: dict, figures_dir: Path, *, verdicts: bool = True) -> list[str]:
    """The report's section on Frey's flume: transport and surface beside the data, the figure."""
    ratio = flume["transport_simulated"] / flume["transport_measured"]
    within = 1.0 / FLUME_TRANSPORT_FACTOR <= ratio <= FLUME_TRANSPORT_FACTOR
    lines = [
        "## Bedload in a quasi-2D flume: Frey (2014), experiment 6",
        "",
        "6 mm glass beads in a 6.5 mm wide channel, slope 10 %, flow depth 5.3 cm (the `frey2014` preset, as Maurin et al.",
        f"2015 set it up). {flume['time']:g} s simulated; profiles averaged over the second half.",
        "",
        "| | simulated | measured |",
        "| --- | --- | --- |",
        f"| transport rate q = ∫ φ u dz [m²/s] | {flume['transport_simulated']:.3g} | {flume['transport_measured']:.3g} |",
        f"| bed surface (highest φ ≥ 0.25) [d] | {flume['surface_simulated']:.2f} | {flume['surface_measured']:.2f} |",
        "",
        f"- Transport {ratio:.2f} × the measured rate" + (f": {'within' if within else 'outside'} a factor {FLUME_TRANSPORT_FACTOR:g}." if verdicts else "."),
        "",
        "![flume](figures/flume.png)",
        "",
    ]
    figures.flume_figure(figures_dir / "flume.png", flume)
    return lines
