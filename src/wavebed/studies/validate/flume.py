"""Bedload in a quasi-2D flume, Frey's (2014) experiments 6, 14 and 20: the measured profiles, the
runs', the report's section."""

from __future__ import annotations

import math
from importlib.resources import files
from pathlib import Path

import numpy as np

from wavebed.analysis import figures
from wavebed.analysis.runs import block_standard_error, grain_profiles, transport_rate_series
from wavebed.config import Case
from wavebed.output.netcdf import open_particles
from wavebed.presets import FREY_EXPERIMENTS


FLUME_TRANSPORT_FACTOR = 1.5
"""The simulated transport rate is asked to be within this factor of the measured one (issue 22's
target for Frey's three experiments; bedload formulas are usually judged within 2)."""

FLUME_VELOCITY_ERROR = 0.25
"""The bead-velocity profile is asked for an RMS relative error at most this, over the heights where
the measured velocity exceeds ``FLUME_MOVING_VELOCITY`` (what Yade's HydroForceEngine reaches on
experiment 6: 0.24)."""

FLUME_MOVING_VELOCITY = 0.05
"""[m/s]: the heights whose measured bead velocity exceeds this count in the velocity error (below it
the beads creep, and a relative error of a velocity near zero says nothing)."""

FLUME_SURFACE_TOLERANCE = 0.5
"""The bed surface is asked within this many bead diameters of the measured one."""

FLUME_TRANSPORT_BLOCKS = 5
"""Blocks of the averaged half of a run whose means give the simulated transport rate's standard
error (8 s each over the validation's 80 s: longer than the bursts of the rate, whose 4 s means
range over 1.5–2.9× the measured one)."""


def flume_data(experiment: int = 6) -> dict[str, np.ndarray]:
    """Frey's (2014) measured profiles of one experiment: z/d, solid fraction, bead velocity [m/s]."""
    if experiment not in FREY_EXPERIMENTS:
        raise ValueError(f"Frey (2014) experiment {experiment}: the shipped ones are {', '.join(map(str, FREY_EXPERIMENTS))}")
    text = files("wavebed.data").joinpath(f"frey2014_exp{experiment}.csv").read_text()
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])  # below its header line
    return {"z_over_d": table[:, 0], "solid_fraction": table[:, 1], "particle_velocity": table[:, 2]}


def profile_surface(z_over_d: np.ndarray, solid_fraction: np.ndarray) -> float:
    """The bed surface of a solid-fraction profile [d]: the highest height where it is still 0.25 (the
    data have no grain positions for ``analysis.runs.bed_surface``)."""
    above = np.flatnonzero(solid_fraction >= 0.25)
    return float(z_over_d[above[-1]]) if above.size else math.nan


def profile_errors(z_over_d: np.ndarray, solid_fraction: np.ndarray, velocity: np.ndarray, data: dict) -> tuple[float, float]:
    """(RMS relative error of the bead velocity over the heights where the measured one exceeds
    ``FLUME_MOVING_VELOCITY``, RMS error of the solid fraction over all measured heights), the
    simulated profiles interpolated to the measured heights."""
    moving = data["particle_velocity"] > FLUME_MOVING_VELOCITY
    simulated = np.interp(data["z_over_d"][moving], z_over_d, np.nan_to_num(velocity))
    measured = data["particle_velocity"][moving]
    velocity_error = float(np.sqrt(np.mean(((simulated - measured) / measured) ** 2))) if moving.any() else math.nan
    fraction = np.interp(data["z_over_d"], z_over_d, solid_fraction)
    return velocity_error, float(np.sqrt(np.mean((fraction - data["solid_fraction"]) ** 2)))


def measure_flume(folder: Path, case: Case, experiment: int = 6) -> dict:
    """A flume run's time-averaged profiles over the second half of what it holds, beside the data
    of its experiment, the transport rates q = ∫ φ u dz [m²/s] of both (the simulated one the mean
    of its per-snapshot series, which is that integral, with its standard error from
    ``FLUME_TRANSPORT_BLOCKS`` block means), the bed surfaces and the profiles' errors."""
    d = case.grains.diameter
    with open_particles(folder) as ds:
        ds = ds.load()
        start = 0.5 * float(ds.time.values[-1])
        z, fraction, velocity = grain_profiles(ds, case.column.channel_width, start_time=start)
        _, series = transport_rate_series(ds, case.column.channel_width, start_time=start)
    data = flume_data(experiment)
    simulated = float(series.mean())
    measured = float(np.trapezoid(data["solid_fraction"] * data["particle_velocity"], data["z_over_d"] * d))
    velocity_error, fraction_error = profile_errors(z / d, fraction, velocity, data)
    return {
        "experiment": experiment, "z_over_d": z / d, "solid_fraction": fraction, "particle_velocity": velocity, "data": data,
        "transport_simulated": simulated, "transport_measured": measured,
        "transport_standard_error": block_standard_error(series, FLUME_TRANSPORT_BLOCKS),
        "surface_simulated": profile_surface(z / d, fraction), "surface_measured": profile_surface(data["z_over_d"], data["solid_fraction"]),
        "velocity_error": velocity_error, "solid_fraction_error": fraction_error, "time": case.time.end_time,
    }


def flume_verdicts(flume: dict) -> dict[str, bool]:
    """Whether one experiment's run meets each target: transport, surface, velocity profile."""
    ratio = flume["transport_simulated"] / flume["transport_measured"]
    return {
        "transport": 1.0 / FLUME_TRANSPORT_FACTOR <= ratio <= FLUME_TRANSPORT_FACTOR,
        "surface": abs(flume["surface_simulated"] - flume["surface_measured"]) <= FLUME_SURFACE_TOLERANCE,
        "velocity": flume["velocity_error"] <= FLUME_VELOCITY_ERROR,
    }


def flume_section(flumes: list[dict], figures_dir: Path, *, verdicts: bool = True) -> list[str]:
    """The report's section on Frey's flume: for each experiment its transport, surface and profile
    errors beside the data, and the figure."""
    names = ", ".join(str(f["experiment"]) for f in flumes)
    lines = [
        f"## Bedload in a quasi-2D flume: Frey (2014), experiment{'s' if len(flumes) > 1 else ''} {names}",
        "",
        "6 mm glass beads in a 6.5 mm wide channel, slope 10 %, each experiment's flow depth and bead count (the `frey2014`",
        f"presets, as Maurin et al. 2015 set them up). {flumes[0]['time']:g} s simulated; profiles averaged over the second half.",
        f"Velocity error: RMS of (u_sim − u_meas)/u_meas where u_meas > {FLUME_MOVING_VELOCITY:g} m/s; φ error: RMS over the measured heights.",
        f"± is the simulated rate's standard error, from the means of {FLUME_TRANSPORT_BLOCKS} blocks of the averaged half (a second",
        "bed seed can move it further: the bed's own spread).",
        "",
        "| experiment | q simulated [m²/s] | q measured | ratio | surface simulated [d] | measured | velocity error | φ error |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for f in flumes:
        measured, error = f["transport_measured"], f["transport_standard_error"]
        lines.append(
            f"| {f['experiment']} | {f['transport_simulated']:.3g} ± {error:.2g} | {measured:.3g} | "
            f"{f['transport_simulated'] / measured:.2f} ± {error / measured:.2f} | {f['surface_simulated']:.2f} | {f['surface_measured']:.2f} | "
            f"{f['velocity_error']:.2f} | {f['solid_fraction_error']:.3f} |"
        )
    lines.append("")
    if verdicts:
        met = [flume_verdicts(f) for f in flumes]
        targets = (
            ("transport", f"transport within a factor {FLUME_TRANSPORT_FACTOR:g} of the measured rate"),
            ("surface", f"bed surface within {FLUME_SURFACE_TOLERANCE:g} d"),
            ("velocity", f"velocity error at most {FLUME_VELOCITY_ERROR:g}"),
        )
        for key, text in targets:
            hits = [str(f["experiment"]) for f, m in zip(flumes, met) if m[key]]
            lines.append(f"- {text.capitalize()}: met in {len(hits)} of {len(flumes)}" + (f" (experiment {', '.join(hits)})." if hits else "."))
        lines.append("")
    lines += ["![flume](figures/flume.png)", ""]
    figures.flume_figure(figures_dir / "flume.png", flumes)
    return lines
