"""The particle fields every writer writes: name, units, long name, and how to get them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParticleField:
    name: str
    units: str
    long_name: str
    components: tuple[str, ...]  # output variable name per component


PARTICLE_FIELDS = (
    ParticleField("position", "m", "grain centre", ("x", "y", "z")),
    ParticleField("velocity", "m s-1", "grain velocity", ("u", "v", "w")),
    ParticleField("angular_velocity", "rad s-1", "grain angular velocity", ("omega_x", "omega_y", "omega_z")),
)


def particle_snapshot(model) -> dict[str, np.ndarray]:
    """Host copies of the per-particle vector fields of a model, keyed by field name."""
    return {
        "position": model.positions(),
        "velocity": model.velocities(),
        "angular_velocity": model.angular_velocities(),
    }
