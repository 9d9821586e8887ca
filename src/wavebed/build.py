"""From a validated case to the objects that run it."""

from __future__ import annotations

import math
import warnings

from wavebed.config import Case
from wavebed.config import buoyant_gravity as buoyant_gravity  # its home is the schema's layer; re-exported for the builders' callers
from wavebed.errors import WavebedError
from wavebed.dem.model import Box, GranularModel, ParticleSet, Wall
from wavebed.physics.contact import ContactLaw
from wavebed.physics import waves


class WaveBreakingWarning(UserWarning):
    """The imposed wave is higher than a real one could be at this depth."""


def box(case: Case) -> Box:
    """The periodic box, with a bottom wall at z = 0 (under the hemispheres too, so that no grain
    can leave through gaps in the roughness), walls at x = 0 and L when x is not periodic, and at
    y = 0 and W for a 3D flume."""
    length = case.domain.length
    walls = [Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
    if not case.domain.periodic_x:
        walls += [Wall((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), Wall((length, 0.0, 0.0), (-1.0, 0.0, 0.0))]
    width = case.domain.width or 0.0
    side_walls = bool(width) and not case.domain.periodic_y
    if side_walls:
        walls += [Wall((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), Wall((0.0, width, 0.0), (0.0, -1.0, 0.0))]
    return Box(length_x=length, periodic_x=case.domain.periodic_x, walls=walls, height=case.domain.height,
               length_y=width, walls_y=side_walls)


def motion(case: Case) -> str:
    """How the grains move: in space for a 3D bed (``domain.width``), else in the x–z plane."""
    return "space" if case.domain.width else "plane"


def check_device(device: str) -> None:
    """Refuse, in one line, a device this machine does not have."""
    import warp as wp

    if device == "cpu":
        return
    if not wp.is_cuda_available():
        raise WavebedError(f"device = {device!r}: no CUDA device here (Warp finds no NVIDIA driver); use device = 'cpu'")
    names = [str(d) for d in wp.get_cuda_devices()]
    if device != "cuda" and device not in names:
        raise WavebedError(f"device = {device!r}: not on this machine; allowed: 'cpu', 'cuda', {', '.join(repr(n) for n in names)}")


def granular_model(
    case: Case, particles: ParticleSet, *, gravity: float, background_damping: float = 0.0, spin_damping: float = 0.0, settled: bool = False
) -> GranularModel:
    """A grain model for ``case`` with body acceleration ``gravity`` [m/s²] downwards; a
    ``settled`` bed may carry contact overlaps up to ``time.max_overlap``."""
    check_device(case.device)
    extra = {"initial_overlap_tolerance": case.time.max_overlap} if settled else {}
    model = GranularModel(
        particles,
        ContactLaw.of(case.contact),
        box(case),
        gravity=(0.0, 0.0, -gravity),
        background_damping=background_damping,
        spin_damping=spin_damping,
        skin=case.time.neighbor_skin * float(particles.diameter.max()),
        motion=motion(case),
        device=case.device,
        **extra,
    )
    model.check_time_step(case.time.dt, case.time.steps_per_contact)
    return model


def linear_wave(case: Case, bed_level: float):
    """The case's wave, its bed (z′ = −h) at the bed surface; warns past McCowan's breaking limit."""
    from wavebed.fluid.in_bed import LinearWave

    w = case.waves
    height = waves.wave_height(w.steepness, w.depth, w.period, case.fluid.gravity)
    message = waves.breaking_warning(height, w.depth)
    if message:
        warnings.warn(message, WaveBreakingWarning, stacklevel=2)
    return LinearWave(height, w.period, w.depth, bed_level, case.fluid.gravity, case.fluid.density)


def fluid_model(case: Case, bed_surface: float):
    """The fluid of the in-bed region (MODEL.md §1): by default the whole cells below the initial
    bed surface, so that the surface layer of grains feels the imposed wave, as in the paper."""
    from wavebed.fluid.in_bed import FluidModel, FluidSettings

    c = case.coupling
    height = c.computed_height
    if height is None:
        height = max(1, math.floor(bed_surface / c.cell_size + 1e-9)) * c.cell_size
    settings = FluidSettings(
        length_x=case.domain.length,
        computed_height=height,
        cell_size=c.cell_size,
        density=case.fluid.density,
        kinematic_viscosity=case.fluid.kinematic_viscosity,
        grain_density=case.grains.density,
        top=c.top,
        bottom=c.bottom,
        inflow_velocity=c.inflow_velocity,
        sides=c.sides,
        porosity=c.porosity,
        smoothing_width=c.smoothing_width if c.smoothing_width is not None else c.cell_size,
        drag=c.drag,
        slab_thickness=case.grains.largest(),
        min_porosity=c.min_porosity,
        pressure_solver=c.pressure_solver,
        pressure_tolerance=c.pressure_tolerance,
        max_pressure_iterations=c.max_pressure_iterations,
        relaxation=c.relaxation,
    )
    wave = linear_wave(case, bed_surface) if c.top == "waves" else None
    return FluidModel(settings, wave, device=case.device)


def coupled_model(case: Case, granular: GranularModel, bed_surface: float):
    """Grains and fluid together when ``coupling.mode = "two_way"``, else the grains alone; the
    fluid of the case's discretisation (``coupling.fluid``)."""
    if case.coupling.mode == "none":
        return granular
    from wavebed.fluid.discretisations import fluid_discretisations
    from wavebed.fluid.coupled import CoupledModel

    fluid = fluid_discretisations[case.coupling.fluid].build(case, granular, bed_surface)
    return CoupledModel(granular, fluid, fluid_every=case.coupling.fluid_every)
