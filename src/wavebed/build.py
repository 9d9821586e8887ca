"""From a validated case to the objects that run it."""

from __future__ import annotations

from wavebed.config import Case
from wavebed.dem.model import Box, ContactLaw, GranularModel, ParticleSet, Wall


def contact_law(case: Case) -> ContactLaw:
    c = case.contact
    return ContactLaw(
        normal_stiffness=c.normal_stiffness,
        tangential_stiffness=c.tangential_stiffness,
        normal_damping=c.normal_damping,
        tangential_damping=c.tangential_damping,
        friction=c.friction,
        normal=c.normal,
        damping=c.damping,
        tangential=c.tangential,
    )


def box(case: Case) -> Box:
    """The periodic box, with a bottom wall at z = 0 (under the hemispheres too, so that no grain
    can leave through gaps in the roughness) and side walls when x is not periodic."""
    length = case.domain.length
    walls = [Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
    if not case.domain.periodic_x:
        walls += [Wall((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), Wall((length, 0.0, 0.0), (-1.0, 0.0, 0.0))]
    return Box(length_x=length, periodic_x=case.domain.periodic_x, walls=walls, height=case.domain.height)


def buoyant_gravity(case: Case) -> float:
    """g (1 − ρ_f/ρ_s) [m/s²]: the weight of a grain in still water per unit mass."""
    return case.fluid.gravity * (1.0 - case.fluid.density / case.grains.density)


def granular_model(case: Case, particles: ParticleSet, *, gravity: float, background_damping: float = 0.0) -> GranularModel:
    """A grain model for ``case`` with body acceleration ``gravity`` [m/s²] downwards."""
    model = GranularModel(
        particles,
        contact_law(case),
        box(case),
        gravity=(0.0, 0.0, -gravity),
        background_damping=background_damping,
        skin=case.time.neighbor_skin * float(particles.diameter.max()),
        device=case.device,
    )
    model.check_time_step(case.time.dt, case.time.steps_per_contact)
    return model
