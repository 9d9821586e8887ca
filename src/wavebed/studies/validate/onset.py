"""Onset of motion, in the tunnel's scans and under the paper's case A: what each run shows (the share
of surface grains that left their pockets, the Shields numbers), the onset of a scan, the
report's sections."""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np

from wavebed.analysis.runs import (
    bed_shear_stress,
    bed_surface,
    surface_motion,
)
from wavebed.build.forcing import free_stream, swart_shields
from wavebed.config import Case
from wavebed.output.netcdf import open_fluid, open_particles
from wavebed.output.table import Column
from wavebed.physics import thresholds


ONSET_SHARE = 0.05
"""A run moves when at least this share of its surface grains leave their pockets in a period."""


CRITICAL_SHIELDS_SCATTER = (0.02, 0.08)
"""The spread of the measured thresholds around Soulsby & Whitehouse's curve, a factor 2 either
way (Soulsby 1997, *Dynamics of Marine Sands*, fig. 11), within which the onset is asked to lie."""


def _fraction(value: float) -> str:
    f = Fraction(value).limit_denominator(200)
    return f"{f.numerator}/{f.denominator}"


GRAINS_NOTE = (
    "Grains: `spheres`, smooth; `sand_like`, the same spheres with a rolling resistance that makes them stop flowing",
    "at about natural sand's dynamic angle of repose, 30° (`GRAIN_MODELS` in `wavebed.studies.validate`).",
)
"""The report's lines on the grain models, under each table that has both."""


GRAINS_COLUMN = Column(None, "grain model of the run (GRAIN_MODELS): spheres, or sand_like (rolling resistance)")


ROW_COLUMNS = {
    "kind": Column(None, "validation case: tunnel or case_a"),
    "grains": GRAINS_COLUMN,
    "fluid": Column(None, "fluid discretisation (coupling.fluid)"),
    "surface_share": Column("1", "share of the surface grains that left their pockets after the first period"),
    "surface_share_first_period": Column("1", "share of the surface grains that left their pockets in the first period"),
    "surface_grains": Column("1", "number of surface grains"),
    "moves": Column("1", "flag: the surface share reaches the onset share"),
    "period_s": Column("s", "period of the forcing"),
    "steepness": Column(None, "wave steepness H/L (empty for the tunnel)"),
    "velocity_amplitude_m_s": Column("m s-1", "free-stream velocity amplitude"),
    "shields_swart": Column("1", "Shields number with Swart's friction factor"),
    "shields_simulated": Column("1", "largest bed Shields number of the column over the last period"),
}


def measure(kind: str, folder: Path, case: Case, grains: str) -> dict:
    """The numbers the report shows for one run of grain model ``grains``."""
    row = {"run": folder.name, "kind": kind, "grains": grains, "fluid": case.coupling.fluid}
    stream = free_stream(case)  # built once: its period and its largest |U|
    period = stream.period
    with open_particles(folder) as ds:
        share, count = surface_motion(ds, period)
        first_period, _ = surface_motion(ds, 0.0, end_time=period)
        # the surface after a period, or at the end of a run cut shorter (WAVEBED_SHORT_RUN)
        surface = bed_surface(ds, min(int(np.searchsorted(ds.time.values, period - 1e-9)), ds.sizes["time"] - 1))
    row.update(surface_share=share, surface_share_first_period=first_period, surface_grains=count, moves=share >= ONSET_SHARE,
               period_s=period)
    g = case.fluid
    u1 = stream.peak_velocity
    row["steepness"] = "" if kind == "tunnel" else _fraction(case.waves.steepness)
    row["velocity_amplitude_m_s"] = u1
    row["shields_swart"] = swart_shields(case, u1, period)
    simulated = math.nan
    if case.coupling.fluid == "column":
        with open_fluid(folder) as fluid:
            last = fluid.time.values >= fluid.time.values[-1] - period + 1e-9
            tau = bed_shear_stress(fluid.isel(time=np.flatnonzero(last)), surface, g.density, g.kinematic_viscosity)
        simulated = float(np.abs(tau).max()) / ((case.grains.density - g.density) * g.gravity * case.grains.diameter)
    row["shields_simulated"] = simulated
    return row


def onset(rows: list[dict], key: str) -> tuple[float, float]:
    """(largest ``key`` of a run that does not move below the first that moves, smallest ``key``
    of a run that moves); NaN where there is none."""
    moving = [r[key] for r in rows if r["moves"]]
    first = min(moving, default=math.nan)
    below = max((r[key] for r in rows if not r["moves"] and r[key] < first), default=math.nan)
    return below, first


def monotonic(scan: list[dict], key: str) -> bool:
    """Whether the runs of a scan move from some ``key`` up and not below: only then is there an onset."""
    moves = [r["moves"] for r in sorted(scan, key=lambda r: r[key])]
    return moves == sorted(moves)


def not_monotonic(scan: list[dict], key: str, unit: str) -> str:
    """The runs that break a scan's order, for the report."""
    ordered = sorted(scan, key=lambda r: r[key])
    first = next(r[key] for r in ordered if r["moves"])
    still = [r[key] for r in ordered if not r["moves"] and r[key] > first]
    return (f"no onset: the scan is not monotonic (moves at {first:.3f} {unit} but not at {', '.join(f'{v:.3f}' for v in still)} {unit}); "
            "more runs, or more bed realisations, are needed to place one")


def onset_section(tunnel: list[dict], critical: float, *, verdicts: bool = True) -> list[str]:
    """The report's onset section: the tunnel scans' table, and the onset of each scan against the
    experimental scatter (without ``verdicts``, the onsets alone)."""
    d, s = 2.0e-3, 2.65
    lines = [
        "## Onset of motion in an oscillating water tunnel (2 mm quartz)",
        "",
        f"Soulsby & Whitehouse (1997): θ_cr = {critical:.3f}; measured thresholds scatter about a factor 2 around it",
        f"(the band {CRITICAL_SHIELDS_SCATTER[0]}–{CRITICAL_SHIELDS_SCATTER[1]} asked here).",
        "",
        *GRAINS_NOTE,
        "",
        "| grains | T [s] | U₁ [m/s] | θ (Swart) | θ_sim | surface grains | share that left | moves |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['grains']} | {r['period_s']:g} | {r['velocity_amplitude_m_s']:.3f} | {r['shields_swart']:.3f} | {r['shields_simulated']:.3f} | "
        f"{r['surface_grains']} | {r['surface_share']:.0%} | {'yes' if r['moves'] else 'no'} |"
        for r in tunnel
    ]
    lines.append("")
    for grains, period in dict.fromkeys((r["grains"], r["period_s"]) for r in tunnel):
        scan = [r for r in tunnel if r["grains"] == grains and r["period_s"] == period]
        if not monotonic(scan, "velocity_amplitude_m_s"):
            lines.append(f"- {grains}, T = {period:g} s: {not_monotonic(scan, 'velocity_amplitude_m_s', 'm/s')}.")
            continue
        below, first = onset(scan, "shields_swart")
        u_below, u_first = onset(scan, "velocity_amplitude_m_s")
        komar_miller = thresholds.komar_miller_threshold_velocity(d, period, s)
        inside = math.isfinite(first) and first >= CRITICAL_SHIELDS_SCATTER[0] and (
            not math.isfinite(below) or below <= CRITICAL_SHIELDS_SCATTER[1]
        )
        lines.append(
            f"- {grains}, T = {period:g} s: motion starts between U₁ = {u_below:.3f} and {u_first:.3f} m/s, θ = {below:.3f}–{first:.3f} "
            f"(Soulsby–Whitehouse {critical:.3f}; Komar–Miller's critical orbital velocity {komar_miller:.3f} m/s)"
            + (f": {'inside' if inside else 'outside'} the experimental scatter." if verdicts else ".")
        )
    return lines


def case_a_section(paper: list[dict]) -> list[str]:
    """The report's section on the paper's case A: the imposed wave against the water column."""
    lines = [
        "",
        "## The paper's case A (h = 5 cm, T = 2 s): imposed wave against the water column",
        "",
        "The first period includes the fresh bed's compaction under the first waves (what `wavebed reproduce` counts);",
        "the onset is judged on the second.",
        "",
        "| H/L | U₁ [m/s] | θ (Swart) | mode | share that left, first period | second period | moves |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['steepness']} | {r['velocity_amplitude_m_s']:.3f} | {r['shields_swart']:.3f} | {r['fluid']} | "
        f"{r['surface_share_first_period']:.0%} | {r['surface_share']:.0%} | {'yes' if r['moves'] else 'no'} |"
        for r in sorted(paper, key=lambda r: (r["velocity_amplitude_m_s"], r["fluid"]))
    ]
    lines.append("")
    for fluid in ("in_bed", "column"):
        scan = [r for r in paper if r["fluid"] == fluid]
        if not monotonic(scan, "shields_swart"):
            lines.append(f"- {fluid}: {not_monotonic(scan, 'shields_swart', '(θ)')}.")
            continue
        below, first = onset(scan, "shields_swart")
        lines.append(f"- {fluid}: motion starts between θ = {below:.3f} and {first:.3f}.")
    return lines
