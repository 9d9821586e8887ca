"""Bed generation: random placement above the roughness, DEM settling to static equilibrium, and
the bed file (NetCDF) every wave run of a sweep starts from."""

from __future__ import annotations

import hashlib
import json
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from wavebed.build import granular_model
from wavebed.config import Case, buoyant_gravity, changed_since
from wavebed.dem.bodies import ParticleSet
from wavebed.dem.model import GranularModel
from wavebed.parallel.grains import DecomposedGranularModel
from wavebed.errors import InitialStateError, WavebedError
from wavebed.output import cf
from wavebed.resources import check_memory
from wavebed.short_run import ShortRunWarning, shortened
from wavebed.config import case_from_dict
from wavebed.errors import CaseFileError
from wavebed.physics.contact import rolling_models

BED_SECTIONS = ("domain", "grains", "bed", "contact", "fluid")


def bed_fingerprint(case: Case) -> str:
    """Hash of the case sections a bed depends on; a bed made for other values is refused."""
    data = case.model_dump(mode="json", include=set(BED_SECTIONS))
    data["bed"].pop("file", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def roughness_hemispheres(length: float, diameter: float, width: float | None = None) -> np.ndarray:
    """Centres of fixed hemispheres of diameter ``diameter`` densely along z = 0, periodic in x:
    n = ⌊L/d⌋ of them, evenly spaced (touching when L/d is whole); for a 3D bed of ``width`` a
    square array of them, ⌊L/d⌋ × ⌊W/d⌋, a glued layer."""
    n = int(math.floor(length / diameter + 1e-9))
    x = (np.arange(n) + 0.5) * (length / n)
    if not width:
        return np.stack([x, np.zeros(n), np.zeros(n)], axis=1)
    m = int(math.floor(width / diameter + 1e-9))
    y = (np.arange(m) + 0.5) * (width / m)
    gx, gy = np.meshgrid(x, y, indexing="ij")
    return np.stack([gx.ravel(), gy.ravel(), np.zeros(n * m)], axis=1)


def random_roughness(length: float, diameter: float, width: float | None, rng: np.random.Generator) -> np.ndarray:
    """Fixed grains at random over the floor: random sequential adsorption of their footprints
    (no two closer than one diameter across the floor, periodic), each centre at a random depth
    from 0 to d/2 below z = 0, until 20 candidates in a row find no room.

    A candidate is compared with the accepted grains of its own and the neighbouring cells of a
    grid at least one diameter wide (periodic), which hold every grain closer than a diameter: the
    same decisions as against all of them, in time linear in the floor's area."""
    area_cells = int(length / diameter) * (int(width / diameter) if width else 1)
    candidates = rng.uniform(0.0, 1.0, (200 * area_cells + 1000, 2)) * [length, width or 0.0]
    nx = max(1, int(length // diameter))
    ny = max(1, int(width // diameter)) if width else 1
    cell_x, cell_y = length / nx, (width / ny if width else 1.0)
    offsets_y = (-1, 0, 1) if width else (0,)
    cells: dict[tuple[int, int], list[int]] = {}
    accepted: list[np.ndarray] = []
    misses = 0
    for point in candidates:
        i, j = int(point[0] // cell_x) % nx, int(point[1] // cell_y) % ny
        near = [k for cell in {((i + di) % nx, (j + dj) % ny) for di in (-1, 0, 1) for dj in offsets_y} for k in cells.get(cell, ())]
        if near:
            gap = np.asarray([accepted[k] for k in near]) - point
            gap[:, 0] -= length * np.round(gap[:, 0] / length)
            if width:
                gap[:, 1] -= width * np.round(gap[:, 1] / width)
            if np.min(np.hypot(gap[:, 0], gap[:, 1])) < diameter:
                misses += 1
                if misses >= 20 * area_cells:
                    break
                continue
        cells.setdefault((i, j), []).append(len(accepted))
        accepted.append(point)
        misses = 0
    xy = np.asarray(accepted)
    depth = -0.5 * diameter * rng.uniform(0.0, 1.0, len(xy))
    return np.stack([xy[:, 0], xy[:, 1], depth], axis=1)


def stepped_roughness(length: float, diameter: float, width: float | None, rng: np.random.Generator) -> np.ndarray:
    """The ``roughness_hemispheres`` array of fixed grains, each raised or lowered by a random
    whole number of d/12 steps: centres uniform over −11d/24 … +11d/24 around z = 0, 12 levels.
    Frey's (2014) flume bottom, beads glued at random heights in 0.5 mm steps for 6 mm beads, as
    Maurin et al. (2015, Comput. Fluids 111, 48) rebuilt it; a floor this rough keeps monodisperse
    beads above it from crystallising."""
    centres = roughness_hemispheres(length, diameter, width)
    centres[:, 2] = diameter * (rng.integers(0, 12, len(centres)) / 12.0 - 11.0 / 24.0)
    return centres


FLOORS = {
    "hemispheres": lambda length, diameter, width, rng: roughness_hemispheres(length, diameter, width),
    "random": random_roughness,
    "stepped": stepped_roughness,
    "flat": lambda length, diameter, width, rng: np.zeros((0, 3)),
}
"""bed.roughness: the fixed grains' centres of a floor of length × width (None: a plane bed)."""


def _sub_sites(diameter: np.ndarray, pitch: np.ndarray, spacing_factor: float) -> np.ndarray:
    """How many sub-sites k a lattice site of ``pitch`` [m] (one per axis) holds along each axis
    for each grain: as many as leave each sub-site ``spacing_factor`` × d wide, at least one. An
    axis of pitch 0 (a 2D bed's y) is not divided."""
    return np.maximum(np.floor(pitch[None, :] / (spacing_factor * diameter[:, None])), 1.0).astype(np.int64)


def _lattice_slots(diameter: np.ndarray, sites: np.ndarray, pitch: np.ndarray, spacing_factor: float, ordered: bool):
    """Each grain's site and offset from the site's centre [m], packing grains that fit a site
    twice or more along an axis several to a site: grains of the same sub-site counts
    k = (k_x, k_y, k_z) fill the k_x k_y k_z sub-sites of their own sites, in turn.

    ``sites`` holds as many distinct sites as the groups need, in random order; a group takes the
    next ones. With ``ordered`` the slots are numbered in lattice order (site, then sub-site), so
    neighbours sit close in memory. Returns the grain order (which diameter goes to each slot),
    the slots' sites, offsets and sub-site counts."""
    counts = _sub_sites(diameter, pitch, spacing_factor)
    groups, group_of = np.unique(counts, axis=0, return_inverse=True)
    group_of = group_of.ravel()
    per_site = np.prod(groups, axis=1)
    slot_site, slot_sub, slot_group = [], [], []
    taken = 0
    for index, size in enumerate(per_site):
        members = int(np.count_nonzero(group_of == index))
        needed = -(-members // int(size))
        slot = np.arange(members)
        slot_site.append(sites[taken + slot // size])
        slot_sub.append(slot % size)
        slot_group.append(np.full(members, index))
        taken += needed
    slot_site, slot_sub, slot_group = (np.concatenate(a) for a in (slot_site, slot_sub, slot_group))
    order = np.lexsort((slot_sub, slot_site)) if ordered else np.arange(len(slot_site))
    slot_site, slot_sub, slot_group = slot_site[order], slot_sub[order], slot_group[order]
    # the grains of each group, in the order drawn, take that group's slots in slot order
    grain = np.empty(len(diameter), np.int64)
    for index in range(len(groups)):
        grain[slot_group == index] = np.flatnonzero(group_of == index)
    k = groups[slot_group]
    digits = np.stack([slot_sub % k[:, 0], (slot_sub // k[:, 0]) % k[:, 1], slot_sub // (k[:, 0] * k[:, 1])], axis=1)
    offset = ((digits + 0.5) / k - 0.5) * pitch
    return grain, slot_site, offset, k


def lattice_sites_needed(diameter: np.ndarray, pitch: np.ndarray, spacing_factor: float) -> int:
    """Lattice sites that ``diameter``'s grains fill when those that fit a site twice share it."""
    groups, members = np.unique(_sub_sites(diameter, pitch, spacing_factor), axis=0, return_counts=True)
    return int(np.sum(-(-members // np.prod(groups, axis=1))))


def initial_grains(case: Case) -> ParticleSet:
    """Mobile grains on a randomly filled, randomly jittered lattice above the roughness (no two
    overlap by construction), plus the fixed roughness grains first in the list. A 3D bed
    (``domain.width``) fills a lattice in x, y and z.

    A site is ``bed.placement_spacing`` × the largest diameter wide. Grains that fit a site twice
    or more along an axis share it, k along that axis (each sub-site still ``placement_spacing``
    × d wide), so the levels of a broad size distribution are packed rather than each small grain
    taking a site of the largest; grains of one size fill the plain lattice."""
    rng = np.random.default_rng(case.bed.seed)
    g, length, width = case.grains, case.domain.length, case.domain.width
    count = g.number(length, width)
    # clear water (grains.count = 0): the floor alone
    mobile, diameter = _lattice_placement(case, count, rng) if count else (np.zeros((0, 3)), np.zeros(0))
    fixed = FLOORS[case.bed.roughness](length, g.diameter, width, rng)
    position = np.concatenate([fixed, mobile])
    diameters = np.concatenate([np.full(len(fixed), g.diameter), diameter])
    is_fixed = np.concatenate([np.ones(len(fixed), bool), np.zeros(count, bool)])
    return ParticleSet(position=position, diameter=diameters, density=g.density, fixed=is_fixed)


def _lattice_placement(case: Case, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``count`` mobile grains' centres [m] and diameters [m] on the jittered lattice of
    :func:`initial_grains`."""
    g, length, width = case.grains, case.domain.length, case.domain.width
    diameter = g.sample(count, rng)
    d_max = g.largest()
    spacing = case.bed.placement_spacing * d_max
    columns = int(math.floor(length / spacing))
    rows_y = int(math.floor(width / spacing)) if width else 1
    if columns < 1 or rows_y < 1:
        raise InitialStateError(f"domain length {length} m or width {width} m is shorter than one placement spacing ({spacing} m)")
    # a 2D bed's grains all lie in y = 0: its pitch 0 keeps them from sharing a site along y
    pitch = np.array([length / columns, width / rows_y if width else 0.0, spacing])
    needed = lattice_sites_needed(diameter, pitch, case.bed.placement_spacing)
    fill = 0.8
    per_level = columns * rows_y
    rows = int(math.ceil(needed / (fill * per_level)))
    bottom = (g.diameter if case.bed.roughness != "flat" else 0.5 * d_max) + 0.5 * spacing
    top = bottom + (rows - 1) * spacing + 0.5 * d_max
    if top > case.domain.height:
        raise InitialStateError(
            f"{count} grains fill {needed} lattice sites, {per_level} per level: {rows} levels up to z = {top:.4g} m, above "
            f"domain.height = {case.domain.height} m: raise the height or lower bed.placement_spacing"
        )
    sites = rng.choice(per_level * rows, size=needed, replace=False)
    # grains numbered in lattice order in 3D, so neighbours sit close in memory: at 10^5 grains a
    # step costs a third less than in random order (the cache); the slice keeps its order
    grain, sites, offset, k = _lattice_slots(diameter, sites, pitch, case.bed.placement_spacing, ordered=bool(width))
    diameter = diameter[grain]
    alone = np.all(k == 1, axis=1)
    narrowest = np.min(np.where(pitch > 0, pitch, np.inf)[None, :] / k, axis=1)
    # a grain alone in its site keeps the gap of the largest grain; sharing ones the sub-site's
    jitter = np.where(alone, 0.45 * (spacing - d_max), 0.45 * narrowest * (1.0 - 1.0 / case.bed.placement_spacing))
    column, row = sites % columns, sites // per_level
    x = (column + 0.5) * (length / columns) + offset[:, 0] + rng.uniform(-jitter, jitter, count)
    z = bottom + row * spacing + offset[:, 2] + rng.uniform(-jitter, jitter, count)
    if width:
        lane = (sites // columns) % rows_y
        y = np.mod((lane + 0.5) * (width / rows_y) + offset[:, 1] + rng.uniform(-jitter, jitter, count), width)
    else:
        y = np.zeros(count)
    return np.stack([np.mod(x, length), y, z], axis=1), diameter


@dataclass
class SettlingResult:
    model: GranularModel
    time: float
    kinetic_energy_ratio: float


def settle(case: Case, particles: ParticleSet, *, progress: bool = False) -> SettlingResult:
    """Let the grains fall under their buoyant weight until the kinetic energy criterion holds.

    Equilibrium: E_k < tol · N m g' d, checked every ``bed.check_interval``, after the grains
    have first started to fall (E_k rose above the threshold).
    """
    gravity = buoyant_gravity(case) if case.bed.buoyancy else case.fluid.gravity
    settling = case
    if case.bed.settling_friction is not None:
        settling = case.model_copy(deep=True)
        settling.contact.friction = case.bed.settling_friction
    # in 3D the water's drag on the spin too: a grain spinning about the normal of its contacts meets no contact force
    spin = case.bed.settling_damping if case.domain.width else 0.0
    model = granular_model(settling, particles, gravity=gravity, background_damping=case.bed.settling_damping, spin_damping=spin)
    dt = case.time.dt
    mobile = ~particles.fixed
    if not mobile.any():
        return SettlingResult(model, 0.0, 0.0)  # clear water: the fixed floor is at rest as placed
    scale = float(np.sum(particles.mass[mobile]) * gravity * case.grains.diameter)
    threshold = case.bed.kinetic_energy_tolerance * scale
    chunk = max(1, int(round(case.bed.check_interval / dt)))
    model.compute_forces(dt)
    terminal = sys.stderr.isatty()
    time, moving, ratio = 0.0, False, math.inf
    steps = 0
    longest = shortened(case.bed.max_settling_time, "the bed's settling")
    while time < longest:
        for _ in range(max(1, chunk // case.time.check_interval)):
            model.step(dt, min(chunk, case.time.check_interval))
            steps += min(chunk, case.time.check_interval)
            model.check_health(dt, steps * dt, steps, case.time.max_overlap)
        time = steps * dt
        energy = model.kinetic_energy()
        ratio = energy / scale
        if progress and terminal:
            print(f"\rsettling: t = {time:.3f} s, E_k / (N m g' d) = {ratio:.3e}", end="", file=sys.stderr)
        if energy > threshold:
            moving = True
        elif moving:
            break
    if progress:
        # a terminal line rewrites itself; a log file gets the outcome once
        print("" if terminal else f"settling: t = {time:.3f} s, E_k / (N m g' d) = {ratio:.3e}", file=sys.stderr)
    if ratio >= case.bed.kinetic_energy_tolerance and longest < case.bed.max_settling_time:
        warnings.warn(f"the bed is kept unsettled, E_k / (N m g' d) = {ratio:.3e} at t = {time:.3g} s", ShortRunWarning, stacklevel=2)
    elif ratio >= case.bed.kinetic_energy_tolerance:
        raise WavebedError(
            f"the bed did not settle within bed.max_settling_time = {case.bed.max_settling_time} s: "
            f"E_k / (N m g' d) = {ratio:.3e} > bed.kinetic_energy_tolerance = {case.bed.kinetic_energy_tolerance:.1e}"
            + _creep_hint(case)
        )
    return SettlingResult(model, time, ratio)


def _creep_hint(case: Case) -> str:
    """Why a bed with a rolling resistance that keeps no spring may never settle, and what does."""
    contact = case.contact
    if contact.rolling_friction <= 0.0 or rolling_models[contact.rolling].history:
        return ""
    spring = next(name for name in rolling_models.names() if rolling_models[name].history)
    return (f"; contact.rolling = {contact.rolling!r} keeps no spring, so loaded grains creep and such a bed may never come to rest: "
            f"use contact.rolling = {spring!r}, whose spring holds them, or a larger bed.kinetic_energy_tolerance")


def bed_surface_height(position: np.ndarray, diameter: np.ndarray, mobile: np.ndarray, length: float, width: float | None = None,
                       *, detached_gap: float | None = None) -> float:
    """Mean over grain-wide bins (along x; x–y cells for a 3D bed of ``width``) of the highest
    grain top z + d/2 [m]: the bed surface. With ``detached_gap`` [m], a grain whose bottom lies
    more than that above the top of the grain below it in its bin, and every grain above it, is
    aloft, not bed (saltation, suspension). With no mobile grain (clear water) the floor's: its
    fixed grains' tops, or 0 over a plane floor."""
    if not mobile.any():
        if not len(diameter):
            return 0.0
        mobile = np.ones(len(diameter), bool)
    d = float(np.median(diameter[mobile]))
    bins = max(1, int(length // d))
    index = np.clip((position[mobile, 0] / length * bins).astype(int), 0, bins - 1)
    if width:
        bins_y = max(1, int(width // d))
        index = index * bins_y + np.clip((position[mobile, 1] / width * bins_y).astype(int), 0, bins_y - 1)
        bins *= bins_y
    z, size = position[mobile, 2], diameter[mobile]
    if detached_gap is not None:
        resting = resting_stack(index, z, size, detached_gap)
        index, z, size = index[resting], z[resting], size[resting]
    tops = np.full(bins, -np.inf)
    np.maximum.at(tops, index, z + 0.5 * size)
    return float(np.mean(tops[np.isfinite(tops)]))


def resting_stack(index: np.ndarray, z: np.ndarray, diameter: np.ndarray, gap: float) -> np.ndarray:
    """Whether each grain belongs to the stack rising from the bottom of its bin (``index``):
    none of the grains below it in the bin, itself included, has a clear gap over ``gap`` [m]
    between its bottom and the top of the grain beneath."""
    order = np.lexsort((z, index))
    sorted_bins, low, high = index[order], z[order] - 0.5 * diameter[order], z[order] + 0.5 * diameter[order]
    same_bin = sorted_bins[1:] == sorted_bins[:-1]
    detached = np.concatenate([[False], same_bin & (low[1:] - high[:-1] > gap)]).astype(int)
    count = np.cumsum(detached)
    starts = np.concatenate([[True], ~same_bin])
    before_bin = np.maximum.accumulate(np.where(starts, count - detached, 0))
    resting = np.empty(len(z), bool)
    resting[order] = count - before_bin == 0
    return resting


def solid_fraction(position: np.ndarray, diameter: np.ndarray, mobile: np.ndarray, length: float, z_low: float, z_high: float,
                   width: float | None = None) -> float:
    """Solid fraction in the slab z_low < z < z_high: the area fraction of discs (the grains' x–z
    sections) in the quasi-2D slice, the volume fraction of spheres (their exact slab volumes)
    in a 3D bed of ``width``."""
    r = 0.5 * diameter[mobile]
    z = position[mobile, 2]
    lo = np.clip(z_low - z, -r, r)
    hi = np.clip(z_high - z, -r, r)
    if width:
        volume = np.pi * (r * r * (hi - lo) - (hi**3 - lo**3) / 3.0)
        return float(np.sum(volume) / (length * width * (z_high - z_low)))

    def segment(a):  # area of a disc of radius r below height a from its centre
        return r * r * np.arcsin(a / r) + a * np.sqrt(r * r - a * a) + 0.5 * math.pi * r * r

    return float(np.sum(segment(hi) - segment(lo)) / (length * (z_high - z_low)))


def save_bed(path: Path, case: Case, result: SettlingResult) -> None:
    """Write a settled bed as NetCDF: grains, contact springs, and how it was made."""
    model = result.model
    i, j, history = model.contacts()
    position = model.positions()
    mobile = model.mobile
    walls = len(model.box.walls)
    surface = bed_surface_height(position, model.diameter, mobile, model.box.length_x, model.box.length_y)
    # the dimension "spatial" holds the components x, y, z in that order (CF wants no string coordinate)
    ds = xr.Dataset(
        {
            "position": (("particle", "spatial"), position, {"units": "m", "long_name": "grain centre"}),
            "velocity": (("particle", "spatial"), model.velocities(), {"units": "m s-1", "long_name": "grain velocity"}),
            "angular_velocity": (("particle", "spatial"), model.angular_velocities(), {"units": "rad s-1", "long_name": "grain angular velocity"}),
            "diameter": (("particle",), model.diameter, {"units": "m", "long_name": "grain diameter"}),
            "density": (("particle",), np.full(model.count, case.grains.density), {"units": "kg m-3", "long_name": "grain density"}),
            "fixed": (("particle",), (~mobile).astype("i1"), {"long_name": "fixed grain (bed roughness) flag", "flag_values": np.array([0, 1], "i1"), "flag_meanings": "mobile fixed"}),
            "contact_i": (("contact",), i, {"long_name": "first grain of a contact"}),
            "contact_j": (("contact",), j, {"long_name": "second grain of a contact"}),
            "contact_spring": (("contact", "spatial"), history, {"units": "m", "long_name": "tangential spring of a contact"}),
            "wall_spring": (("particle", "wall", "spatial"), model.wall_history.numpy().reshape(model.count, walls, 3), {"units": "m", "long_name": "tangential spring of a grain-wall contact"}),
        },
        attrs={
            **cf.global_attributes("wavebed settled bed", "Grains settled to static equilibrium, with their contact springs: the initial state of wavebed runs."),
            "fingerprint": bed_fingerprint(case),
            "case_name": case.name,
            "domain_length": model.box.length_x,
            "settling_time": result.time,
            "kinetic_energy_ratio": result.kinetic_energy_ratio,
            "bed_surface_height": surface,
            "bed_surface_height_units": "m",
            "case": json.dumps(case.model_dump(mode="json", include=set(BED_SECTIONS))),
        },
    )
    if model.rolling_springs:
        # the elastic–plastic rolling springs, so that a bed at rest stays at rest when loaded
        ri, rj, rolling = model.contacts(rolling=True)
        ds["rolling_contact_i"] = (("rolling_contact",), ri, {"long_name": "first grain of a contact with a rolling spring"})
        ds["rolling_contact_j"] = (("rolling_contact",), rj, {"long_name": "second grain of a contact with a rolling spring"})
        ds["rolling_contact_spring"] = (("rolling_contact", "spatial"), rolling, {"units": "N m", "long_name": "rolling spring torque of a contact"})
        ds["wall_rolling_spring"] = (("particle", "wall", "spatial"), model.wall_rolling_history.numpy().reshape(model.count, walls, 3),
                                     {"units": "N m", "long_name": "rolling spring torque of a grain-wall contact"})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    ds.to_netcdf(tmp)
    tmp.replace(path)


def _check_bed_matches(path: Path, ds: xr.Dataset, case: Case) -> None:
    """Refuse a bed made for another case: first its fingerprint, then its grains, which a copied
    or edited fingerprint cannot fake (count, sizes, density, roughness, domain)."""
    if ds.attrs.get("fingerprint") != bed_fingerprint(case):
        try:
            made_for = json.loads(ds.attrs.get("case", "{}"))
        except ValueError:
            made_for = {}
        now = case.model_dump(mode="json", include=set(BED_SECTIONS))
        changed = [key for key in changed_since(now, made_for, set(BED_SECTIONS)) if key != "bed.file"]
        if changed:
            raise WavebedError(f"bed file {path} was made for another case (differs in: {', '.join(changed)}); give this case its own "
                               f"bed.file, or make its bed there with `wavebed bed --overwrite`")
    g, length, width = case.grains, case.domain.length, case.domain.width
    fixed = ds.fixed.values.astype(bool)
    diameter, position = ds.diameter.values, ds.position.values
    # a tiled bed holds its tiles' grains, each tile placed as a case of its own size
    tile, tiles = tile_case(case), case.bed.tiles[0] * case.bed.tiles[1]
    expected_mobile = tiles * tile.grains.number(tile.domain.length, tile.domain.width)
    lattice = tiles * len(roughness_hemispheres(tile.domain.length, g.diameter, tile.domain.width))
    expected_fixed = {"hemispheres": lattice, "stepped": lattice, "flat": 0}.get(case.bed.roughness)
    curve = g.curve()
    low, high = (curve.smallest, curve.largest) if curve is not None else (g.diameter * (1.0 - g.polydispersity), g.largest())
    problems = []
    if int((~fixed).sum()) != expected_mobile:
        problems.append(f"{int((~fixed).sum())} mobile grains, the case {expected_mobile}")
    if expected_fixed is not None and int(fixed.sum()) != expected_fixed:
        problems.append(f"{int(fixed.sum())} fixed grains, the case's roughness {expected_fixed}")
    if len(diameter) and not np.all((diameter >= low * (1 - 1e-12)) & (diameter <= high * (1 + 1e-12))):
        problems.append(f"diameters {diameter.min():.4g}–{diameter.max():.4g} m, the case {low:.4g}–{high:.4g} m")
    if not np.allclose(ds.density.values, g.density):
        problems.append(f"grain density {float(ds.density.values.mean()):g} kg/m^3, the case {g.density:g}")
    if position.shape[1:] != (3,) or not (np.all(position[:, 0] >= 0) and np.all(position[:, 0] < length) and np.all(position[:, 2] < case.domain.height)):
        problems.append(f"grains outside the domain 0 <= x < {length:g} m, z < {case.domain.height:g} m")
    elif width and not (np.all(position[:, 1] >= 0) and np.all(position[:, 1] < width)):
        problems.append(f"grains outside the domain's width 0 <= y < {width:g} m")
    elif not width and np.any(position[:, 1] != 0):
        problems.append("grains off the plane y = 0 of a quasi-2D case")
    if problems:
        raise WavebedError(f"bed file {path} does not hold this case's grains ({'; '.join(problems)}); run `wavebed bed` again")


@dataclass
class Bed:
    particles: ParticleSet
    contact_i: np.ndarray
    contact_j: np.ndarray
    contact_spring: np.ndarray
    wall_spring: np.ndarray
    surface_height: float
    rolling_springs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    """(i, j, pair torque, wall torque) of the "epsd" rolling springs, if the bed was made with them."""


BED_VARIABLES = ("position", "velocity", "angular_velocity", "diameter", "density", "fixed", "contact_i", "contact_j", "contact_spring", "wall_spring")


def refuse_another_cases_bed(path: Path, case: Case) -> None:
    """Refuse to replace ``path`` when it is a bed made for another case (by its fingerprint): two
    cases that share a bed file would each overwrite the other's."""
    if not path.is_file():
        return
    try:
        with xr.open_dataset(path, decode_times=False) as ds:
            fingerprint, made_for = ds.attrs.get("fingerprint"), ds.attrs.get("case_name", "another case")
    except (OSError, ValueError, RuntimeError, KeyError):
        return  # not a readable bed: nothing of value is lost by writing one
    if fingerprint is not None and fingerprint != bed_fingerprint(case):
        raise WavebedError(f"bed file {path} holds the bed of another case ({made_for!r}); "
                           f"give this case its own bed.file, or replace that bed with `wavebed bed --overwrite`")


def load_bed(path: Path, case: Case | None = None) -> Bed:
    """Read a bed file; with ``case``, refuse a bed made for different grains, domain or contacts,
    judged by the fingerprint it carries and by the grains themselves."""
    path = Path(path)
    if not path.exists():
        raise WavebedError(f"bed file {path} does not exist: make it with `wavebed bed CASE.toml`")
    if not path.is_file():
        raise WavebedError(f"bed file {path} is not a file")
    try:
        with xr.open_dataset(path, decode_times=False) as ds:
            ds = ds.load()
    except (OSError, ValueError, RuntimeError, KeyError) as error:
        size = path.stat().st_size
        what = "empty" if size == 0 else f"not a readable NetCDF file ({size} bytes; truncated, damaged or of another format)"
        raise WavebedError(f"bed file {path}: {what}: {type(error).__name__}: {error}; make it again with `wavebed bed`") from None
    missing = [name for name in BED_VARIABLES if name not in ds] + [name for name in ("bed_surface_height",) if name not in ds.attrs]
    if missing:
        raise WavebedError(f"bed file {path}: lacks {', '.join(missing)}: not a wavebed bed file, or from an older version; make it again with `wavebed bed`")
    if case is not None:
        _check_bed_matches(path, ds, case)
    particles = ParticleSet(
        position=ds.position.values,
        diameter=ds.diameter.values,
        density=ds.density.values,
        fixed=ds.fixed.values.astype(bool),
        velocity=ds.velocity.values,
        angular_velocity=ds.angular_velocity.values,
    )
    return Bed(
        particles,
        ds.contact_i.values.astype(np.int32),
        ds.contact_j.values.astype(np.int32),
        ds.contact_spring.values.reshape(-1, 3),
        ds.wall_spring.values,
        float(ds.attrs["bed_surface_height"]),
        (ds.rolling_contact_i.values.astype(np.int32), ds.rolling_contact_j.values.astype(np.int32),
         ds.rolling_contact_spring.values.reshape(-1, 3), ds.wall_rolling_spring.values) if "rolling_contact_spring" in ds else None,
    )


def model_from_bed(case: Case, bed: Bed, *, gravity: float, communicator=None) -> GranularModel | DecomposedGranularModel:
    """A model starting from a saved bed, its contact springs included; spread over the ranks of
    an MPI ``communicator`` where one is given."""
    model = granular_model(case, bed.particles, gravity=gravity, settled=True, communicator=communicator)
    model.set_contacts(bed.contact_i, bed.contact_j, bed.contact_spring)
    if bed.wall_spring.shape == (model.count, len(model.box.walls), 3):
        model.set_wall_springs(bed.wall_spring)
    if bed.rolling_springs is not None and model.rolling_springs:
        i, j, spring, wall = bed.rolling_springs
        model.set_contacts(i, j, spring, rolling=True)
        if wall.shape == (model.count, len(model.box.walls), 3):
            model.set_wall_springs(wall, rolling=True)
    return model


def tile_case(case: Case) -> Case:
    """The case of one tile of ``bed.tiles``: the domain's length and width and the grain count
    divided among the tiles (the case itself when there is one)."""
    nx, ny = case.bed.tiles
    if nx * ny == 1:
        return case
    data = case.model_dump(mode="json")
    data["domain"]["length"] = case.domain.length / nx
    if case.domain.width is not None:
        data["domain"]["width"] = case.domain.width / ny
    if case.grains.count is not None:
        data["grains"]["count"] = case.grains.count // (nx * ny)
    data["bed"]["tiles"] = [1, 1]

    return case_from_dict(data, f"a tile of {case.name}")


CHECK_GRAINS = 20_000
"""Mobile grains ``wavebed check`` places at most: a larger bed is checked on a patch of it."""


def patch_case(case: Case, most: int = CHECK_GRAINS) -> tuple[Case, float] | None:
    """(the case over a patch of its floor holding about ``most`` mobile grains, the patch's share
    of the floor), so that ``check`` answers in seconds at any size; None for a case that small,
    or where no smaller valid case exists (a grid periodic over whole wavelengths)."""
    mobile = case.grains.number(case.domain.length, case.domain.width)
    if mobile <= most:
        return None
    share = most / mobile
    data = case.model_dump(mode="json")
    least = 4.0 * case.grains.largest()
    scale = share ** 0.5 if case.domain.width is not None else share
    length = max(least, case.domain.length * scale)
    data["domain"]["length"] = length
    width = case.domain.width
    if width is not None:
        width = max(least, width * scale)
        data["domain"]["width"] = width
    area = length * (width or 1.0) / (case.domain.length * (case.domain.width or 1.0))
    if case.grains.count is not None:
        data["grains"]["count"] = max(1, int(round(case.grains.count * area)))

    try:
        return case_from_dict(data, f"a patch of {case.name}"), area
    except CaseFileError:
        return None


def tile_bed(case: Case, tile: SettlingResult) -> SettlingResult:
    """The settled tile repeated over ``case``'s domain, ``bed.tiles`` times: each copy shifted by
    whole tiles, every contact spring copied to its pair, a pair across the tile's periodic edge to
    the copy of its partner in the neighbouring tile. All fixed grains come first, as in a placed
    bed. The result is as much at rest as the tile: the copies meet as the tile met its images."""
    nx, ny = case.bed.tiles
    small = tile.model
    n, tiles = small.count, nx * ny
    length, width = small.box.length_x, small.box.length_y
    fixed = ~small.mobile
    # big index of grain i of tile t: the fixed of all tiles, then the mobile of all tiles
    rank = np.where(fixed, np.cumsum(fixed) - 1, np.cumsum(~fixed) - 1)
    tile_index = np.arange(tiles)[:, None]
    index = np.where(fixed[None, :], tile_index * fixed.sum() + rank[None, :], tiles * fixed.sum() + tile_index * (~fixed).sum() + rank[None, :])
    a, b = np.arange(tiles) % nx, np.arange(tiles) // nx
    shift = np.stack([a * length, b * width, np.zeros(tiles)], axis=1)
    order = np.argsort(index.ravel())

    def spread(values: np.ndarray, offset: bool = False) -> np.ndarray:
        copies = np.repeat(values[None], tiles, axis=0) + (shift[:, None, :] if offset else 0.0)
        return copies.reshape(tiles * n, *values.shape[1:])[order]

    particles = ParticleSet(position=spread(small.positions(), offset=True), diameter=spread(small.diameter),
                            density=case.grains.density, fixed=spread(fixed), velocity=spread(small.velocities()),
                            angular_velocity=spread(small.angular_velocities()))
    model = granular_model(case, particles, gravity=buoyant_gravity(case) if case.bed.buoyancy else case.fluid.gravity, settled=True)
    x = small.positions()

    def copy_springs(rolling: bool) -> None:
        i, j, spring = small.contacts(rolling=rolling)
        if not len(i):
            return
        gap = x[j] - x[i]
        # the partner's image across the tile's periodic edges, in whole tiles
        across_x = -np.round(gap[:, 0] / length).astype(int)
        across_y = -np.round(gap[:, 1] / width).astype(int) if width else np.zeros(len(i), int)
        big_i = index[:, i]
        partner_tile = ((a[:, None] + across_x[None]) % nx) + nx * ((b[:, None] + across_y[None]) % ny)
        big_j = index[partner_tile, j[None, :]]
        # the list keeps a pair in the lower index's row, with the spring as that grain sees it
        swap = big_j < big_i
        first, second = np.where(swap, big_j, big_i), np.where(swap, big_i, big_j)
        springs = np.where(swap[..., None], -spring[None], spring[None])
        model.set_contacts(first.ravel(), second.ravel(), springs.reshape(-1, 3), rolling=rolling)

    copy_springs(False)
    walls = len(small.box.walls)
    if walls:
        model.wall_history.assign(spread(small.wall_history.numpy().reshape(n, walls, 3)).reshape(-1, 3))
    if model.rolling_springs:
        copy_springs(True)
        if walls:
            model.wall_rolling_history.assign(spread(small.wall_rolling_history.numpy().reshape(n, walls, 3)).reshape(-1, 3))
    return SettlingResult(model, tile.time, tile.kinetic_energy_ratio)


def make_bed(case: Case, path: Path | None = None, *, progress: bool = False, overwrite: bool = False) -> tuple[Path, SettlingResult]:
    """Place, settle and save the bed of ``case`` (to ``bed.file`` unless ``path`` is given); with
    ``bed.tiles``, one tile settled and repeated. A bed file there made for another case is
    replaced only with ``overwrite`` (before anything is settled)."""
    path = Path(path) if path is not None else case.bed_path()
    if not overwrite:
        refuse_another_cases_bed(path, case)
    check_memory(case)
    tile = tile_case(case)
    result = settle(tile, initial_grains(tile), progress=progress)
    if tile is not case:
        result = tile_bed(case, result)
    save_bed(path, case, result)
    return path, result
