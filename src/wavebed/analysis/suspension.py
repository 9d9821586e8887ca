"""A dilute suspension in a steady open-channel flow: grains of one size spread between a reflecting
plane and the surface of a current down a slope, carried by the water column's turbulence as a
fluctuation model lets them (``physics/fluctuations.py``), and their equilibrium profile beside
Rouse's (1937, Trans. ASCE 102, 463).

The current: a slope S under depth h, free slip at the column's top, so that the shear stress
falls linearly from ρ u*² at the floor, u*² = g S h. The grains fill a periodic square box so
dilutely (a solid fraction of order 1e-4) that they neither touch nor slow the flow. A frictionless
elastic plane (and a lid at the surface) reflects them. At equilibrium the settling flux balances
the turbulent one, w_s c + D dc/dz = 0; with D = ν_t, c(z)/c(z₀) = exp(−∫_z₀^z w_s/ν_t dz′), and
with Rouse's ν_t = κ u* z (1 − z/h), c/c_a = [((h − z)/z)(a/(h − a))]^P, P = w_s/(κ u*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.fluid.coupled import CoupledModel
from wavebed.physics.contact import ContactLaw
from wavebed.physics.forcing import steady, with_current

STEPS_PER_REFLECTION = 19
"""Grain steps over the reflecting plane's contact time π √(m/k)."""


@dataclass(frozen=True)
class OpenChannel:
    """The flow and the box: depth h [m], the floor's shear velocity u* [m/s], the box's side [m],
    the height of the grains' reflecting plane [m], and the fluid's density [kg/m³], kinematic
    viscosity [m²/s] and gravity [m/s²]."""

    depth: float = 0.05
    shear_velocity: float = 0.05
    side: float = 0.02
    floor: float = 0.0
    density: float = 1000.0
    viscosity: float = 1.0e-6
    gravity: float = 9.81

    @property
    def slope(self) -> float:
        """S = u*²/(g h)."""
        return self.shear_velocity**2 / (self.gravity * self.depth)


def open_channel_suspension(channel: OpenChannel, model_name: str, *, diameter: float, grain_density: float, grains: int,
                            dt: float, fluid_every: int = 10, seed: int = 3, device: str = "cpu") -> CoupledModel:
    """``grains`` grains of ``diameter`` [m] and ``grain_density`` [kg/m³] at random between the
    reflecting plane and the surface, none closer than 1.5 d to another, under the current; the
    column seen by fluctuation model ``model_name``, 100 cells over the depth, the mixing length
    over a smooth floor, Gidaspow's drag (Schiller–Naumann's sphere when dilute)."""
    rng = np.random.default_rng(seed)
    h, side = channel.depth, channel.side

    def draw(count):
        return np.column_stack([rng.uniform(0, side, count), rng.uniform(0, side, count), rng.uniform(channel.floor + diameter, h - diameter, count)])

    position = draw(grains)
    while len(close := cKDTree(position, boxsize=[side, side, 2 * h]).query_pairs(1.5 * diameter, output_type="ndarray")):
        position[close[:, 1]] = draw(len(close))
    particles = ParticleSet(position=position, diameter=np.full(grains, diameter), density=grain_density, fixed=np.zeros(grains, bool))
    mass = grain_density * math.pi * diameter**3 / 6.0
    stiffness = mass * (math.pi / (STEPS_PER_REFLECTION * dt)) ** 2
    reflecting = ContactLaw(stiffness, stiffness / 4.0, 0.0, 0.0, 0.0)  # elastic, frictionless
    walls = [Wall((0, 0, channel.floor), (0, 0, 1)), Wall((0, 0, h), (0, 0, -1))]
    buoyant = channel.gravity * (1.0 - channel.density / grain_density)
    # grains cross the box at the current's speed: a skin of 10 d keeps the rebuilds rare while
    # the grains stay far apart
    granular = GranularModel(particles, reflecting, Box(side, True, walls, length_y=side), gravity=(0, 0, -buoyant),
                             skin=10 * diameter, motion="space", device=device)
    settings = ColumnSettings(
        faces=tuple(stretched_faces(h, h / 100)), area=side * side, length_x=side, smoothing=1.25 * diameter,
        density=channel.density, kinematic_viscosity=channel.viscosity, closure="mixing_length", floor_roughness=0.0,
        drag="gidaspow", velocity_fluctuations=model_name,
    )
    forcing = with_current(steady(), bed_slope=channel.slope)
    return CoupledModel(granular, ColumnModel(settings, forcing, gravity=channel.gravity, device=device), fluid_every=fluid_every)


def concentration_counts(model: CoupledModel, *, dt: float, settle: float, sample: float, edges: np.ndarray,
                         interval: float = 0.05, spin_up: float = 60.0) -> np.ndarray:
    """Grains per bin of ``edges`` [m], averaged over ``sample`` seconds after ``settle``, a
    snapshot every ``interval``; the current is first spun up alone for ``spin_up`` seconds."""
    fluid = model.fluid
    for n in range(1, round(spin_up / 0.02) + 1):
        fluid.step(0.02, n * 0.02)
    fluid.set_time(0.0)
    model.compute_forces(dt)
    model.step(dt, round(settle / dt))
    snapshots = max(1, round(sample / interval))
    counts = np.zeros(len(edges) - 1)
    for _ in range(snapshots):
        model.step(dt, max(1, round(interval / dt)))
        counts += np.histogram(model.positions()[:, 2], bins=edges)[0]
    return counts / snapshots


def column_equilibrium(model: CoupledModel, heights: np.ndarray, settling_velocity: float) -> np.ndarray:
    """c(z)/c(z₀) = exp(−∫_z₀^z w_s/(ν + ν_t) dz′) at ``heights`` [m] (z₀ the first), ν_t the
    column's own eddy viscosity now."""
    nu = model.fluid.eddy_viscosity() + model.fluid.settings.kinematic_viscosity
    fine = np.linspace(heights[0], heights[-1], 2000)
    integrand = settling_velocity / np.interp(0.5 * (fine[1:] + fine[:-1]), model.fluid.faces, nu)
    exponent = np.concatenate([[0.0], np.cumsum(np.diff(fine) * integrand)])
    return np.exp(-np.interp(heights, fine, exponent))


def rouse_profile(heights: np.ndarray, depth: float, reference: float, exponent: float) -> np.ndarray:
    """c/c_a = [((h − z)/z)(a/(h − a))]^P (Rouse 1937)."""
    return (((depth - heights) / heights) * (reference / (depth - reference))) ** exponent


def fitted_rouse_exponent(heights: np.ndarray, counts: np.ndarray, depth: float) -> float:
    """P of the least-squares line of ln c against ln((h − z)/z)."""
    return float(np.polyfit(np.log((depth - heights) / heights), np.log(counts), 1)[0])
