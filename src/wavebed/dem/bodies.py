"""What the grain model is made of, on the host: the grains, the walls, the box; and the pairs of
grains closer than a gap (for checks of an initial state)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import warp as wp


vec3 = wp.vec3d


INITIAL_OVERLAP_TOLERANCE = 0.01
"""Largest overlap, as a fraction of the smaller diameter, accepted in a user's initial state. A
settled bed carries contact overlaps of order m g' × layers / k_n (0.2 % of d in the paper's bed,
more in deep beds); beds made by settling are checked against the run's `time.max_overlap`."""


@dataclass
class ParticleSet:
    """Grains on the host, SI units. Fixed grains (bed roughness) never move."""

    position: np.ndarray  # (N, 3) m
    diameter: np.ndarray  # (N,) m
    density: np.ndarray  # (N,) kg/m³
    fixed: np.ndarray  # (N,) bool
    velocity: np.ndarray | None = None  # (N, 3) m/s
    angular_velocity: np.ndarray | None = None  # (N, 3) rad/s

    def __post_init__(self) -> None:
        n = len(self.diameter)
        self.position = np.asarray(self.position, dtype=np.float64).reshape(n, 3)
        self.diameter = np.asarray(self.diameter, dtype=np.float64)
        self.density = np.broadcast_to(np.asarray(self.density, dtype=np.float64), (n,)).copy()
        self.fixed = np.asarray(self.fixed, dtype=bool).reshape(n)
        zeros = np.zeros((n, 3))
        self.velocity = zeros.copy() if self.velocity is None else np.asarray(self.velocity, np.float64).reshape(n, 3)
        if self.angular_velocity is None:
            self.angular_velocity = zeros.copy()
        self.angular_velocity = np.asarray(self.angular_velocity, np.float64).reshape(n, 3)

    @property
    def count(self) -> int:
        return len(self.diameter)

    @property
    def mass(self) -> np.ndarray:
        return self.density * math.pi * self.diameter**3 / 6.0


@dataclass(frozen=True)
class Wall:
    """An infinite plane; ``normal`` points into the domain."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]


@dataclass
class Box:
    """The box the grains live in: periodic in x, and in y for a 3D bed of width ``length_y``."""

    length_x: float
    periodic_x: bool = True
    walls: list[Wall] = field(default_factory=list)
    height: float = math.inf  # a grain above it has left the domain
    length_y: float = 0.0  # width of a 3D bed; 0: the quasi-2D slice at y = 0
    walls_y: bool = False  # a 3D bed between side walls (given in ``walls``), not periodic in y

    @property
    def periodic_y(self) -> bool:
        return self.length_y > 0.0 and not self.walls_y


def pair_distance(position: np.ndarray, i: np.ndarray, j: np.ndarray, box: Box) -> np.ndarray:
    dx = position[j] - position[i]
    if box.periodic_x:
        dx[:, 0] -= box.length_x * np.round(dx[:, 0] / box.length_x)
    if box.periodic_y:
        dx[:, 1] -= box.length_y * np.round(dx[:, 1] / box.length_y)
    return np.linalg.norm(dx, axis=1)


def close_pairs(position: np.ndarray, radius: np.ndarray, box: Box, gap: float) -> np.ndarray:
    """Host-side pairs (i < j) whose surfaces are closer than ``gap``, by sorting into cells in x,
    y and z (one cell in y for the slice); used once at set-up, not in the time loop."""
    if not len(radius):
        return np.zeros((0, 2), np.int64)
    cell = 2.0 * radius.max() + gap
    keys = np.floor(position / cell).astype(np.int64)
    wrap = [max(1, int(box.length_x // cell)) if box.periodic_x else None, max(1, int(box.length_y // cell)) if box.periodic_y else None, None]
    for axis, period in enumerate(wrap):
        if period:
            keys[:, axis] %= period
        else:  # from 1, so that the neighbour cells −1 and +1 stay inside the span
            keys[:, axis] -= keys[:, axis].min() - 1
    span = keys.max(axis=0) + 3

    def flat(k):
        return (k[:, 2] * span[1] + k[:, 1]) * span[0] + k[:, 0]

    order = np.argsort(flat(keys), kind="stable")
    sorted_flat = flat(keys)[order]
    found = []
    for dz in (-1, 0, 1):
        for dy in (-1, 0, 1) if box.periodic_y or np.ptp(position[:, 1]) > 0 else (0,):
            for dxc in (-1, 0, 1):
                shifted = keys + np.array([dxc, dy, dz])
                for axis, period in enumerate(wrap):
                    if period:
                        shifted[:, axis] %= period
                target = flat(shifted)
                lo = np.searchsorted(sorted_flat, target, side="left")
                hi = np.searchsorted(sorted_flat, target, side="right")
                counts = hi - lo
                if counts.sum() == 0:
                    continue
                i = np.repeat(np.arange(len(position)), counts)
                starts = np.repeat(lo, counts)
                offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
                j = order[starts + offsets]
                found.append(np.stack([i, j], axis=1))
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.concatenate(found)
    pairs = pairs[pairs[:, 0] < pairs[:, 1]]
    pairs = np.unique(pairs, axis=0)
    close = pair_distance(position, pairs[:, 0], pairs[:, 1], box) < radius[pairs[:, 0]] + radius[pairs[:, 1]] + gap
    return pairs[close]
