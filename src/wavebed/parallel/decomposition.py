"""How a run's box is cut into sub-boxes, one per rank: a process grid over x (and y in 3D), each
rank's bounds, which ranks neighbour it, and which grains it owns or must see as ghosts."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wavebed.errors import InitialStateError


FEW_GRAINS_PER_RANK = 5000
"""Below about this many grains a rank, a decomposed run gains little or loses: each step pays the
ranks' exchanges, and each redistribution of the grains its host work, whatever the rank holds
(``docs/parallel.md``: coupled to the column, 2 ranks ran at 1.05–1.33× of one at 400–1,000 grains
a rank and 1.71× at 10⁴)."""


def few_grains_note(grains: int, ranks: int) -> str | None:
    """What to tell a user who starts ``grains`` on ``ranks`` ranks, if that is too few a rank."""
    if ranks <= 1 or grains >= FEW_GRAINS_PER_RANK * ranks:
        return None
    return (f"note: about {grains / ranks:,.0f} grains a rank: below about {FEW_GRAINS_PER_RANK:,} a rank the ranks' "
            "exchanges cost about what splitting the grains saves, and one rank may be as fast "
            "(docs/parallel.md, \"How to pick the rank count\")")


@dataclass(frozen=True)
class ProcessGrid:
    """``ranks_x`` × ``ranks_y`` sub-boxes of equal size over [0, length_x) × [0, length_y); rank r
    sits at column r % ranks_x, row r // ranks_x. In a box without a y extent ranks_y is 1.

    ``halo``: how far outside its sub-box a rank sees grains (the neighbour cut-off plus the
    skin), which every sub-box must be at least as wide as, so that a rank's ghosts come from its
    eight neighbours alone."""

    ranks_x: int
    ranks_y: int
    length_x: float
    length_y: float
    periodic_x: bool
    periodic_y: bool
    halo: float

    @property
    def ranks(self) -> int:
        return self.ranks_x * self.ranks_y

    def position(self, rank: int) -> tuple[int, int]:
        return rank % self.ranks_x, rank // self.ranks_x

    def rank_at(self, column: int, row: int) -> int | None:
        """The rank at a grid position, wrapped where the box is periodic; None off a wall."""
        if not 0 <= column < self.ranks_x:
            if not self.periodic_x:
                return None
            column %= self.ranks_x
        if not 0 <= row < self.ranks_y:
            if not self.periodic_y:
                return None
            row %= self.ranks_y
        return column + self.ranks_x * row

    def neighbours(self, rank: int) -> list[int]:
        """The other ranks whose sub-boxes touch this one's (each once, in rank order)."""
        column, row = self.position(rank)
        found = {self.rank_at(column + dx, row + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
        return sorted(r for r in found if r is not None and r != rank)

    def bounds(self, rank: int) -> tuple[float, float, float, float]:
        """(x_low, x_high, y_low, y_high) of a rank's sub-box; open to ±∞ at a non-periodic edge,
        so that a grain beyond the box (above a wall's plane, say) still has an owner."""
        column, row = self.position(rank)
        width, depth = self.length_x / self.ranks_x, (self.length_y / self.ranks_y if self.length_y > 0 else math.inf)
        x_low = -math.inf if column == 0 and not self.periodic_x else column * width
        x_high = math.inf if column == self.ranks_x - 1 and not self.periodic_x else (column + 1) * width
        if self.length_y <= 0:
            return x_low, x_high, -math.inf, math.inf
        y_low = -math.inf if row == 0 and not self.periodic_y else row * depth
        y_high = math.inf if row == self.ranks_y - 1 and not self.periodic_y else (row + 1) * depth
        return x_low, x_high, y_low, y_high

    def owners(self, position: np.ndarray) -> np.ndarray:
        """The rank owning each position (wrapped positions in a periodic box)."""
        column = np.floor(position[:, 0] / (self.length_x / self.ranks_x)).astype(np.int64)
        column = np.clip(column, 0, self.ranks_x - 1)
        if self.length_y > 0 and self.ranks_y > 1:
            row = np.clip(np.floor(position[:, 1] / (self.length_y / self.ranks_y)).astype(np.int64), 0, self.ranks_y - 1)
        else:
            row = np.zeros(len(position), dtype=np.int64)
        return column + self.ranks_x * row

    def seen_by(self, rank: int, position: np.ndarray) -> np.ndarray:
        """Which positions lie within ``halo`` of a rank's sub-box (periodic distance; the box
        distance per axis, a slight superset of the Euclidean one)."""
        x_low, x_high, y_low, y_high = self.bounds(rank)
        near = _within(position[:, 0], x_low, x_high, self.halo, self.length_x if self.periodic_x else None)
        if self.length_y > 0:
            near &= _within(position[:, 1], y_low, y_high, self.halo, self.length_y if self.periodic_y else None)
        return near


def _within(coordinate: np.ndarray, low: float, high: float, halo: float, period: float | None) -> np.ndarray:
    shifts = (0.0,) if period is None else (-period, 0.0, period)
    near = np.zeros(len(coordinate), dtype=bool)
    for shift in shifts:
        c = coordinate + shift
        near |= (c >= low - halo) & (c < high + halo)
    return near


def choose_grid(ranks: int, length_x: float, length_y: float, *, periodic_x: bool, periodic_y: bool, halo: float,
                ranks_x: int | None = None) -> ProcessGrid:
    """The process grid of ``ranks`` over the box: the factorisation whose sub-boxes have the
    shortest boundary (the least ghost traffic), or ``ranks_x`` across x as asked. Refused, in one
    line naming the count and the box, where a sub-box would be narrower than ``halo``."""
    if ranks < 1:
        raise InitialStateError(f"{ranks} ranks: at least 1 is needed")
    if length_y <= 0:
        options = [(ranks, 1)]
    else:
        options = [(rx, ranks // rx) for rx in range(1, ranks + 1) if ranks % rx == 0]
    if ranks_x is not None:
        options = [(rx, ry) for rx, ry in options if rx == ranks_x]
        if not options:
            raise InitialStateError(f"{ranks} ranks cannot be laid out {ranks_x} across x"
                                    + ("" if length_y > 0 else " in a bed without a width (all ranks go along x)"))
    fitting = [(rx, ry) for rx, ry in options if _fits(rx, ry, length_x, length_y, halo)]
    if not fitting:
        widest = max(options, key=lambda o: min(length_x / o[0], length_y / o[1] if o[1] > 1 else math.inf))
        fewer = next((n for n in range(ranks - 1, 0, -1) if _layouts(n, length_x, length_y, halo)), 1)
        most = _most_ranks(length_x, length_y, halo)
        raise InitialStateError(
            f"{ranks} ranks cannot tile the box {length_x:g} m × {length_y:g} m: a sub-box "
            f"({length_x / widest[0]:.4g} m × {length_y / widest[1] if length_y > 0 else 0:.4g} m at best) would be narrower than the "
            f"neighbour cut-off plus skin ({halo:.4g} m); {fewer} ranks tile it"
            + (f", and at most {most[0]} ({most[1][0]} × {most[1][1]})" if most[0] > fewer else "")
        )
    # the boundary a rank shares with others, per unit depth: the least ghost traffic
    rx, ry = min(fitting, key=lambda o: (o[1] - 1) * length_x + (o[0] - 1) * (length_y if length_y > 0 else 1.0))
    return ProcessGrid(rx, ry, float(length_x), float(length_y), bool(periodic_x), bool(periodic_y), float(halo))


def _fits(rx: int, ry: int, length_x: float, length_y: float, halo: float) -> bool:
    return length_x / rx >= halo and (ry == 1 or length_y / ry >= halo)


def _layouts(ranks: int, length_x: float, length_y: float, halo: float) -> list[tuple[int, int]]:
    """The process grids of ``ranks`` whose sub-boxes are all at least ``halo`` wide."""
    if length_y <= 0:
        return [(ranks, 1)] if length_x / ranks >= halo else []
    return [(rx, ranks // rx) for rx in range(1, ranks + 1) if ranks % rx == 0 and _fits(rx, ranks // rx, length_x, length_y, halo)]


def _most_ranks(length_x: float, length_y: float, halo: float) -> tuple[int, tuple[int, int]]:
    """The most ranks that tile the box, and their grid."""
    across = max(1, int(length_x // halo))
    deep = max(1, int(length_y // halo)) if length_y > 0 else 1
    return across * deep, (across, deep)
