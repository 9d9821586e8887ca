"""Contacts that follow the grain: the tunnel preset with only grains.diameter changed is a valid
case for any sand from 0.1 to 10 mm, whose contacts rebound with the requested restitution and
overlap by the stated fraction of the diameter, and whose settled bed is the same in grain
diameters.

Expected values: the preset's own statement of its contact (e = 0.7; 5 % of d at 0.35 m/s for
the heaviest contact, a grain against a fixed one), and for two equal mobile grains, whose
effective mass is half, the linear spring's δ_max ∝ √m*: 5 %/√2. The settled bed's band is the
spread between bed seeds at one size (5 seeds at 2 mm: surface 7.90–8.21 d, solid fraction
0.804–0.837)."""

import math

import numpy as np
import pytest

from wavebed.bed import bed_surface_height, initial_grains, settle, solid_fraction
from wavebed.config import set_value
from wavebed.dem.bodies import Box, ParticleSet
from wavebed.dem.model import GranularModel
from wavebed.presets import MATERIAL_CONTACT, preset_case

SIZES = (0.2e-3, 2.0e-3, 5.0e-3)


def sand(diameter: float, **keys):
    case = set_value(preset_case("tunnel"), "grains.diameter", diameter)
    for key, value in keys.items():
        case = set_value(case, key, value)
    return case


@pytest.mark.parametrize("diameter", [0.1e-3, 0.15e-3, 0.5e-3, 10e-3])
def test_changing_the_diameter_alone_gives_a_valid_case_with_its_own_time_step(diameter):
    """dt ∝ d: the linear spring k_n ∝ m/d² ∝ d, so the contact time √(m/k) ∝ d."""
    case = sand(diameter)
    reference = sand(2.0e-3)
    assert case.time.automatic_dt
    assert case.time.dt == pytest.approx(reference.time.dt * diameter / 2.0e-3, rel=0.01)


def collision(case, fixed_partner: bool):
    """Head-on collision at the preset's impact speed, in the case's time step: (restitution,
    largest overlap / d)."""
    d, v = case.grains.diameter, MATERIAL_CONTACT["impact_speed"]
    speeds = ([v, 0, 0], [0, 0, 0]) if fixed_partner else ([0.5 * v, 0, 0], [-0.5 * v, 0, 0])
    particles = ParticleSet(position=[[5 * d, 0.0, 5 * d], [6 * d * (1 + 1e-6), 0.0, 5 * d]], diameter=[d, d],
                            density=case.grains.density, fixed=[False, fixed_partner], velocity=list(speeds))
    model = GranularModel(particles, case.contact_law(), Box(40 * d, True, []), gravity=(0.0, 0.0, 0.0), skin=0.2 * d)
    dt = case.time.dt
    model.compute_forces(dt)
    deepest, touched = 0.0, False
    for _ in range(2000):
        model.step(dt)
        overlap = float(model.overlaps().max())
        deepest = max(deepest, overlap)
        touched |= overlap > 0.0
        if touched and overlap <= 0.0:
            break
    u = model.velocities()[:, 0]
    return (u[1] - u[0]) / v, deepest


@pytest.mark.parametrize("diameter", SIZES)
def test_every_size_rebounds_with_the_requested_restitution_and_overlaps_the_stated_fraction(diameter):
    """At the case's own dt (20 steps for the lightest pair, time.steps_per_contact; 28 against a
    fixed grain): the restitution within 4 % and the overlap within 1.5 %. The dashpot reads the
    half-step velocity, an error of first order in dt: for the pair e is +3.0 % at 20 steps,
    +1.5 % at 40, +0.3 % at 160, its overlap +1.0 %, +0.4 %, +0.1 %. The same numbers at every
    size: the case is the same in grain units."""
    case = sand(diameter)
    e, overlap = collision(case, fixed_partner=True)
    assert e == pytest.approx(MATERIAL_CONTACT["restitution"], rel=0.04)
    assert overlap == pytest.approx(MATERIAL_CONTACT["largest_overlap"], rel=0.01)
    e, overlap = collision(case, fixed_partner=False)
    assert e == pytest.approx(MATERIAL_CONTACT["restitution"], rel=0.04)  # the pair's own damping: the same e at half the mass
    assert overlap == pytest.approx(MATERIAL_CONTACT["largest_overlap"] / math.sqrt(2.0), rel=0.015)
    reference = collision(sand(2.0e-3), fixed_partner=False)
    assert (e, overlap) == pytest.approx(reference, rel=2e-3)


def test_the_restitution_converges_to_the_requested_one_as_the_step_shrinks():
    """The first-order error above vanishes with dt: within 0.5 % at 160 steps a contact."""
    e, _ = collision(sand(2.0e-3, **{"time.steps_per_contact": 160.0}), fixed_partner=False)
    assert e == pytest.approx(MATERIAL_CONTACT["restitution"], rel=0.005)


def test_the_settled_bed_is_the_same_in_grain_diameters_at_every_size():
    """The tunnel's 2D bed, 20 d long, settled at 0.2, 2 and 5 mm: the surface within 0.3 d and
    the solid fraction within 0.03 of each other, the spread between seeds at one size."""
    surfaces, fractions = [], []
    for d in SIZES:
        case = sand(d, **{"domain.length": 20 * d, "domain.height": 50 * d})
        particles = initial_grains(case)
        settled = settle(case, particles)
        position, mobile = settled.model.positions(), ~particles.fixed
        surface = bed_surface_height(position, particles.diameter, mobile, case.domain.length)
        surfaces.append(surface / d)
        fractions.append(solid_fraction(position, particles.diameter, mobile, case.domain.length, 2 * d, surface - 2 * d))
    assert np.ptp(surfaces) < 0.3, surfaces
    assert np.ptp(fractions) < 0.03, fractions
