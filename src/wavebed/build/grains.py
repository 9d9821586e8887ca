"""The grains of a case: the box they live in, how they move, and the grain model with its contact law."""

from __future__ import annotations

import numpy as np

from typing import TYPE_CHECKING

from wavebed.dem.bodies import INITIAL_OVERLAP_TOLERANCE, Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.devices import check_device
from wavebed.parallel.grains import DecomposedGranularModel

if TYPE_CHECKING:  # the schema's types, for annotations only: the builders read sections, not the schema's code
    from wavebed.config import Case, DomainConfig


def box(domain: DomainConfig) -> Box:
    """The periodic box, with a bottom wall at z = 0 (under the hemispheres too, so that no grain
    can leave through gaps in the roughness), walls at x = 0 and L when x is not periodic, and at
    y = 0 and W for a 3D flume."""
    length = domain.length
    walls = [Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
    if not domain.periodic_x:
        walls += [Wall((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), Wall((length, 0.0, 0.0), (-1.0, 0.0, 0.0))]
    width = domain.width or 0.0
    side_walls = bool(width) and not domain.periodic_y
    if side_walls:
        walls += [Wall((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), Wall((0.0, width, 0.0), (0.0, -1.0, 0.0))]
    return Box(length_x=length, periodic_x=domain.periodic_x, walls=walls, height=domain.height,
               length_y=width, walls_y=side_walls)


def motion(domain: DomainConfig) -> str:
    """How the grains move: in space for a 3D bed (``domain.width``), else in the x–z plane."""
    return "space" if domain.width else "plane"


def granular_model(
    case: Case, particles: ParticleSet, *, gravity: float, background_damping: float = 0.0, spin_damping: float = 0.0, settled: bool = False,
    communicator=None,
) -> GranularModel | DecomposedGranularModel:
    """A grain model for ``case`` with body acceleration ``gravity`` [m/s²] downwards; a
    ``settled`` bed may carry contact overlaps up to ``time.max_overlap``. With an MPI
    ``communicator`` of several ranks, the grains are spread over them
    (:class:`~wavebed.parallel.grains.DecomposedGranularModel`)."""
    check_device(case.device)
    decomposed = communicator is not None and communicator.size > 1
    model = (DecomposedGranularModel if decomposed else GranularModel)(
        particles,
        case.contact_law(),
        box(case.domain),
        gravity=(0.0, 0.0, -gravity),
        background_damping=background_damping,
        spin_damping=spin_damping,
        # clear water over a plane floor holds no grain at all
        skin=case.time.neighbor_skin * float(np.max(particles.diameter, initial=case.grains.diameter)),
        motion=motion(case.domain),
        device=case.device,
        initial_overlap_tolerance=case.time.max_overlap if settled else INITIAL_OVERLAP_TOLERANCE,
        ordered_sums=case.time.ordered_sums,
        **({"communicator": communicator} if decomposed else {}),
    )
    model.check_time_step(case.time.dt, case.time.steps_per_contact)
    return model
