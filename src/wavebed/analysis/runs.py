"""Analysis of a run's particle output: trajectories, velocity profiles, transport, the moving
layer and an objective regime label (the quantities of the paper's Figs. 4–7).

Every function takes the particle Dataset of a run (``wavebed.output.netcdf.open_particles``).
Lengths are returned in metres unless the name says ``_d`` (in grain diameters).
"""

from __future__ import annotations

import tomllib
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from wavebed.output.table import Column

MOVING_SPEED = 0.01
"""A grain moves when its speed exceeds this [m/s] (1 cm/s, about 5 d per second)."""


def domain_length(ds: xr.Dataset) -> float:
    case = tomllib.loads(ds.attrs["case"]) if "case" in ds.attrs else {}
    return float(case.get("domain", {}).get("length", 0.2))


def mobile(ds: xr.Dataset) -> xr.Dataset:
    """The mobile grains only."""
    return ds.isel(particle=np.flatnonzero(ds.fixed.values == 0))


def unwrapped_x(ds: xr.Dataset) -> np.ndarray:
    """x (time, particle) with the periodic jumps removed, so displacements are continuous: from
    the output's image counts, or (older files) by assuming less than L/2 per snapshot."""
    length = domain_length(ds)
    if "image" in ds:
        return ds.x.values + length * ds.image.values
    return np.unwrap(ds.x.values, axis=0, period=length)


def bed_surface(ds: xr.Dataset, time_index: int = 0) -> float:
    """Mean over grain-wide x-bins of the highest grain top [m] at a snapshot (as the bed file)."""
    from wavebed.bed import bed_surface_height

    m = ds.fixed.values == 0
    position = np.stack([ds.x.values[time_index], ds.y.values[time_index], ds.z.values[time_index]], axis=1)
    return bed_surface_height(position, ds.diameter.values, m, domain_length(ds))


def surface_grain(ds: xr.Dataset) -> int:
    """Index (in ``ds``) of the default grain of Fig. 6: the highest mobile grain within 2 d of
    the middle of the domain at the first snapshot."""
    length, d = domain_length(ds), float(np.median(ds.diameter.values))
    m = np.flatnonzero((ds.fixed.values == 0) & (np.abs(ds.x.values[0] - 0.5 * length) < 2 * d))
    return int(m[np.argmax(ds.z.values[0, m])])


def trajectory(ds: xr.Dataset, index: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, η_x, η_z) [s, m, m]: a grain's displacement from its first position (Fig. 6)."""
    index = surface_grain(ds) if index is None else index
    x = unwrapped_x(ds)[:, index]
    z = ds.z.values[:, index]
    return ds.time.values, x - x[0], z - z[0]


def trajectory_roughness(ds: xr.Dataset, index: int | None = None, *, minimum_step_d: float = 0.05) -> float:
    """Mean absolute turning angle [rad] between successive displacements of a grain's trajectory
    (those longer than ``minimum_step_d`` d): 0 for a straight path, larger for a path broken by
    collisions (the smoothness the paper reads off its Fig. 6). NaN if the grain hardly moves."""
    t, ex, ez = trajectory(ds, index)
    d = float(np.median(ds.diameter.values))
    steps = np.stack([np.diff(ex), np.diff(ez)], axis=1)
    steps = steps[np.hypot(steps[:, 0], steps[:, 1]) > minimum_step_d * d]
    if len(steps) < 3:
        return float("nan")
    angles = np.arctan2(steps[:, 1], steps[:, 0])
    turning = np.angle(np.exp(1j * np.diff(angles)))
    return float(np.mean(np.abs(turning)))


def velocity_profile(ds: xr.Dataset, *, bin_d: float = 0.5, times=None) -> tuple[np.ndarray, np.ndarray]:
    """(z/d at bin centres, mean horizontal grain velocity [m/s]) of the mobile grains, binned in
    z/d and averaged over the snapshots ``times`` (a slice or indices; default all but the
    first, a time average; ``phase_snapshots`` gives a phase average): Fig. 7."""
    m = mobile(ds)
    d = float(np.median(m.diameter.values))
    sel = m.isel(time=times if times is not None else slice(1, None))
    z = sel.z.values.ravel() / d
    u = sel.u.values.ravel()
    edges = np.arange(0.0, z.max() + bin_d, bin_d)
    index = np.digitize(z, edges) - 1
    sums = np.bincount(index, weights=u, minlength=len(edges))[: len(edges) - 1]
    counts = np.bincount(index, minlength=len(edges))[: len(edges) - 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return 0.5 * (edges[:-1] + edges[1:]), mean


def phase_snapshots(ds: xr.Dataset, phase: float, period: float, width: float = 1 / 16) -> np.ndarray:
    """Indices of the snapshots whose phase t/T lies within ±width of ``phase`` (mod 1), the
    initial state excluded: for phase averages."""
    t = ds.time.values
    distance = np.abs(((t / period - phase) + 0.5) % 1.0 - 0.5)
    return np.flatnonzero((distance <= width + 1e-9) & (t > 0))


def transport(ds: xr.Dataset, section: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Volumetric transport through the vertical section x = ``section`` (default mid-domain):
    (interval mid-times [s], rate per unit width [m²/s] in each snapshot interval, net volume per
    unit width over the whole record [m²]). Unit width: the slice's thickness, one diameter."""
    m = mobile(ds)
    length = domain_length(ds)
    section = 0.5 * length if section is None else section
    x = unwrapped_x(m)
    laps = np.floor((x - section) / length)
    crossings = np.diff(laps, axis=0)  # +1 per forward crossing of the section, −1 backward
    volume = np.pi * m.diameter.values**3 / 6.0
    width = float(np.median(m.diameter.values))
    t = m.time.values
    per_interval = (crossings * volume[None, :]).sum(axis=1) / width
    return 0.5 * (t[1:] + t[:-1]), per_interval / np.diff(t), float(per_interval.sum())


def moving_layer_thickness(ds: xr.Dataset, *, speed: float = MOVING_SPEED, bin_d: float = 0.5) -> np.ndarray:
    """Per snapshot, the thickness [d] of the layer of z/d bins whose mean grain speed exceeds
    ``speed``: from the lowest to the highest such bin (0 where none moves)."""
    m = mobile(ds)
    d = float(np.median(m.diameter.values))
    thickness = np.zeros(m.sizes["time"])
    for t in range(m.sizes["time"]):
        z = m.z.values[t] / d
        moving = np.hypot(m.u.values[t], m.w.values[t]) > speed
        if moving.sum() < 2:
            continue
        edges = np.arange(np.floor(z.min()), z.max() + bin_d, bin_d)
        index = np.digitize(z, edges) - 1
        share = np.bincount(index, weights=moving, minlength=len(edges)) / np.maximum(np.bincount(index, minlength=len(edges)), 1)
        layers = np.flatnonzero(share > 0.5)
        if len(layers):
            thickness[t] = (layers.max() - layers.min() + 1) * bin_d
    return thickness


REGIMES = ("no motion", "initial motion", "bedload", "sheet flow", "suspension")
"""The labels :func:`summarize` gives, from the least to the most motion."""


@dataclass
class RunSummary:
    """The numbers a sweep table and the reproduction report show for one run."""

    moved_fraction: float  # mobile grains that moved more than 0.5 d from where they started, at any time
    surface_moved_fraction: float  # the same among the top-layer grains
    moving_layer_d: float  # largest moving-layer thickness over the run [d]
    highest_jump_d: float  # highest rise of any grain above the initial bed surface [d]
    net_transport: float  # net volume per unit width through mid-domain [m²]
    regime: str


def summarize(ds: xr.Dataset) -> RunSummary:
    """The run's summary and its regime label, by these stated criteria (d the grain diameter):

    * no motion — fewer than 1 % of the top-layer grains ever move 0.5 d;
    * initial motion — some do, but the moving layer never exceeds 1 d;
    * bedload — a moving layer up to 3 d, no grain more than 3 d above the initial surface;
    * sheet flow — a moving layer thicker than 3 d, grains staying within 3 d of the surface;
    * suspension — a grain rises more than 3 d above the initial surface while the layer moves.
    """
    m = mobile(ds)
    d = float(np.median(m.diameter.values))
    x, z = unwrapped_x(m), m.z.values
    displacement = np.hypot(x - x[0], z - z[0]).max(axis=0) / d
    surface = bed_surface(ds)
    top = z[0] > surface - 1.5 * d
    moved_surface = float((displacement[top] > 0.5).mean()) if top.any() else 0.0
    layer = float(moving_layer_thickness(ds).max())
    jump = float((z.max(axis=0) + 0.5 * d - surface).max() / d)
    if moved_surface < 0.01:
        regime = "no motion"
    elif layer <= 1.0:
        regime = "initial motion"
    elif jump > 3.0:
        regime = "suspension"
    elif layer <= 3.0:
        regime = "bedload"
    else:
        regime = "sheet flow"
    return RunSummary(
        moved_fraction=float((displacement > 0.5).mean()),
        surface_moved_fraction=moved_surface,
        moving_layer_d=layer,
        highest_jump_d=jump,
        net_transport=transport(ds)[2],
        regime=regime,
    )


RUN_COLUMNS = {
    "moved_fraction": Column("1", "fraction of mobile grains that moved more than 0.5 d from where they started"),
    "surface_moved_fraction": Column("1", "fraction of the top-layer grains that moved more than 0.5 d"),
    "moving_layer_d": Column("1", "largest moving-layer thickness over the run, in grain diameters"),
    "highest_jump_d": Column("1", "highest rise of a grain above the initial bed surface, in grain diameters"),
    "net_transport": Column("m2", "net grain volume per unit width through mid-domain over the run"),
    "regime": Column(None, "regime label (criteria: wavebed.analysis.runs.summarize)"),
    "wall_time_s": Column("s", "wall-clock time of the run"),
}
"""The table columns of :class:`RunSummary` (and the run's wall time), for summary.nc."""


def summary_dict(ds: xr.Dataset) -> dict:
    return asdict(summarize(ds))


def surface_motion(ds: xr.Dataset, start_time: float, *, end_time: float = np.inf, leave_d: float = 0.5, layer_d: float = 1.0) -> tuple[float, int]:
    """(share of the surface grains that leave their pockets between ``start_time`` and ``end_time``, how many
    surface grains there are). Surface grains: the mobile grains whose centre is within
    ``layer_d`` diameters of the highest one at ``start_time``; leaving the pocket: moving more
    than ``leave_d`` diameters from where they sat then: a counting criterion, like the visual
    'some grains move' thresholds behind the Shields curve (reviewed by Buffington 1999, J. Hydraul.
    Eng. 125, 376). Measuring from ``start_time``, after a period
    of forcing, leaves out the compaction of a freshly deposited bed under the first waves."""
    m = mobile(ds)
    d = float(np.median(m.diameter.values))
    start = int(np.searchsorted(ds.time.values, start_time - 1e-9))
    end = int(np.searchsorted(ds.time.values, end_time + 1e-9))
    x, z = unwrapped_x(m), m.z.values
    top = z[start] > z[start].max() - layer_d * d
    displacement = np.hypot(x[start:end] - x[start], z[start:end] - z[start]).max(axis=0) / d
    count = int(top.sum())
    return (float((displacement[top] > leave_d).mean()) if count else 0.0), count


def bed_shear_stress(fluid: xr.Dataset, bed_level: float, density: float, viscosity: float) -> np.ndarray:
    """The fluid shear stress τ = ρ ε (ν + ν_t) ∂u/∂z [Pa] at ``bed_level`` over time, from a
    water column's output (fluid.nc): the momentum flux that the flow above hands to the bed."""
    z = fluid.z.values
    u = fluid.u.values[:, :, 0]
    eps = fluid.porosity.values[:, :, 0]
    nu_t = fluid.eddy_viscosity.values[:, :, 0]
    k = int(np.clip(np.searchsorted(z, bed_level), 1, len(z) - 1))
    gradient = (u[:, k] - u[:, k - 1]) / (z[k] - z[k - 1])
    face = 0.5 * (eps[:, k] + eps[:, k - 1]) * (viscosity + 0.5 * (nu_t[:, k] + nu_t[:, k - 1]))
    return density * face * gradient


def grain_profiles(ds: xr.Dataset, width: float, *, bin_d: float = 0.1, start_time: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time-averaged depth profiles of the mobile grains after ``start_time``: (bin centres [m],
    solid fraction in a channel of ``width`` [m] over the domain's length, volume-weighted mean
    velocity along x [m/s]). Each grain counts with its exact sphere volume in each horizontal
    bin, as the experiments' image analysis counts bead area (Frey 2014)."""
    m = mobile(ds)
    d = float(np.median(m.diameter.values))
    length = domain_length(ds)
    keep = ds.time.values >= start_time - 1e-9
    z, u = m.z.values[keep], m.u.values[keep]
    r = 0.5 * m.diameter.values
    edges = np.arange(0.0, z.max() + r.max() + bin_d * d, bin_d * d)
    lower, upper = edges[:-1, None, None] - z[None], edges[1:, None, None] - z[None]
    lower, upper = np.clip(lower, -r, r), np.clip(upper, -r, r)
    volume = np.pi * (r * r * (upper - lower) - (upper**3 - lower**3) / 3.0)  # (bins, times, grains)
    solid = volume.sum(axis=2)
    fraction = solid.mean(axis=1) / (length * width * np.diff(edges))
    moment = (volume * u[None]).sum(axis=2).sum(axis=1)
    total = solid.sum(axis=1)
    velocity = np.divide(moment, total, out=np.full_like(moment, np.nan), where=total > 0)
    return 0.5 * (edges[1:] + edges[:-1]), fraction, velocity
