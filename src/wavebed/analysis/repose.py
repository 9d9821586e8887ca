"""The angle of repose of a contact law, as the angle at which a thick flowing layer stops.

A heap's surface avalanches stop at the angle of repose; so does a layer many grains deep that
flows down a rough slope (the stopping angle θ_stop of Pouliquen's flows, the μ_s of the μ(I)
law: GDR MiDi 2004, Eur. Phys. J. E 14, 341; Jop, Forterre & Pouliquen 2006, Nature 441, 727,
where glass beads stop at 20.9°). The layer here is periodic in x and y over a floor of fixed
grains at random heights: no walls, no heap shape, one number. It is how a contact law's
friction and rolling resistance are calibrated against a sand's measured angle of repose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wavebed.bed import initial_grains
from wavebed.config import case_from_dict
from wavebed.dem.bodies import Box, Wall
from wavebed.dem.model import GranularModel
from wavebed.physics.contact import ContactLaw
from wavebed.physics.collisions import effective_mass

GLASS_BEADS_STOP_ANGLE = 20.9
"""[°] Below it a thick flowing layer of glass beads stops: μ_s = tan 20.9° of their μ(I) law
(Jop, Forterre & Pouliquen 2006, from the stopping heights of GDR MiDi 2004)."""

STOPPED = 0.7
"""A layer whose mean velocity falls below this fraction of its start within the hold is stopping."""


@dataclass
class InclinedLayer:
    """A settled layer of grains, ready to be tilted: the model, its settled state and which grains move."""

    model: GranularModel
    state: dict
    mobile: np.ndarray
    dt: float

    def flow(self, angle: float, *, flowing_angle: float = 28.0, spin_up: float = 0.2, hold: float = 0.5) -> tuple[float, float]:
        """(mean downslope velocity [m/s] after ``spin_up`` s flowing at ``flowing_angle`` [°], and
        after ``hold`` s more at ``angle``): from the settled state each time, so every angle
        starts from the same flowing layer (a resting one would not start below the steeper angle
        at which a slope fails)."""
        self.model.load_state_dict(self.state)
        self._tilt(flowing_angle)
        self.model.step(self.dt, int(round(spin_up / self.dt)))
        flowing = float(self.model.velocities()[self.mobile, 0].mean())
        self._tilt(angle)
        self.model.step(self.dt, int(round(hold / self.dt)))
        return flowing, float(self.model.velocities()[self.mobile, 0].mean())

    def stops_at(self, angle: float, **flow) -> bool:
        """Whether the flowing layer slows down (below ``STOPPED`` of its speed) at ``angle`` [°]."""
        flowing, after = self.flow(angle, **flow)
        return after < STOPPED * flowing

    def _tilt(self, degrees: float) -> None:
        a = math.radians(degrees)
        g = 9.81
        self.model.set_body_force((g * math.sin(a), 0.0, -g * math.cos(a)), 0.0)


def inclined_layer(law: ContactLaw, diameter: float, density: float, *, depth: float = 20.0, length: float = 10.0,
                   width: float = 6.0, seed: int = 1, dt: float | None = None, steps_per_contact: float = 20.0,
                   device: str = "cpu") -> InclinedLayer:
    """A layer about ``depth`` grains deep over ``length`` × ``width`` grains (periodic), placed as
    any 3D bed is (:func:`wavebed.bed.initial_grains`, over a random floor of fixed grains) and
    settled under vertical gravity for 0.3 s; the time step ``dt`` [s], by default a
    ``steps_per_contact``-th of the grains' contact time."""
    d = diameter
    # grains.layers counts a grain per d² of floor per layer; a random packing of ~0.6 holds 1.15
    case = case_from_dict({
        "domain": {"length": length * d, "width": width * d, "height": 3.0 * depth * d},
        "grains": {"diameter": d, "density": density, "layers": 1.15 * depth},
        "bed": {"roughness": "random", "placement_spacing": 1.1, "seed": seed},
        "coupling": {"mode": "none"},
    }, "an inclined layer")
    particles = initial_grains(case)
    model = GranularModel(particles, law, Box(case.domain.length, True, [Wall((0, 0, 0), (0, 0, 1.0))], height=1.0, length_y=case.domain.width),
                          gravity=(0, 0, -9.81), skin=0.2 * d, motion="space", device=device)
    mass = density * math.pi / 6.0 * d**3
    dt = dt or law.duration(effective_mass(mass, mass), 0.25 * d) / steps_per_contact
    model.compute_forces(dt)
    model.step(dt, int(round(0.3 / dt)))  # settle
    return InclinedLayer(model, model.state_dict(), model.mobile.copy(), dt)


def stopping_angle(layer: InclinedLayer, low: float = 10.0, high: float = 40.0, tolerance: float = 1.0, *,
                   report=None, **flow) -> tuple[float, float]:
    """(an angle where the layer stops, one where it keeps flowing) [°], at most ``tolerance``
    apart, by bisection between ``low`` (must stop) and ``high`` (must flow); ``report(angle,
    stops)`` hears of each angle tried (each is a run of its own, seconds to a minute)."""

    def stops(angle: float) -> bool:
        result = layer.stops_at(angle, **flow)
        if report is not None:
            report(angle, result)
        return result

    if not stops(low):
        raise ValueError(f"the layer still flows at {low}°: lower the low end")
    if stops(high):
        raise ValueError(f"the layer stops at {high}°: raise the high end")
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if stops(middle):
            low = middle
        else:
            high = middle
    return low, high
