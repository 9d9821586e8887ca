"""What a case will ask of the machine, estimated before anything is placed or allocated.

A case that cannot fit should be refused by ``wavebed check`` in a second, naming the key that
makes it big, not die minutes later in ``wavebed bed`` with a MemoryError. The estimate counts what
scales with the case: the grains (their state with its neighbour slots, times the peak measured
while a bed is made), the fluid's cells and the in-bed grid's banded pressure factor. Fixed costs
(Warp's kernels, Python, NumPy: ~0.25 GB) are left out.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from wavebed.build.fluid import column_faces
from wavebed.build.forcing import forcing_of
from wavebed.build.grains import motion
from wavebed.config import key_value
from wavebed.errors import CaseFileError
from wavebed.fluid.discretisations import fluid_discretisations

GRAIN_BYTES = 331
"""Bytes of the grain model's state per grain besides its neighbour list: positions, velocities,
spins, forces, the fluid's inputs, one wall's springs, the flags of the slots holding springs (the
sum of a built model's arrays over its grains, less its list; a test checks it)."""

NEIGHBOR_SLOT_BYTES = 28
"""Bytes of one slot of a grain's neighbour list: the partner (int32) and the tangential spring
(3 float64)."""

ROLLING_SLOT_BYTES = 24
"""What a rolling model that keeps springs adds to a slot: its spring (3 float64)."""

SETTLED_NEIGHBOR_SLOTS = {"plane": 8, "space": 16}
"""Slots a grain's row holds once the bed has settled (the rows widen to the most partners any
grain lists, plus 2): the 2D tunnel bed settles with at most 6 partners (7 slots), the 3D one
(tunnel-3d) with 13, and a settled 10,961-grain 3D bed went through 14 (16 slots). Those are the
full lists of the ordered sums (every rank of a decomposed run); the one-core default's half list
holds fewer (12 slots in that 3D bed), so the estimate stays on the safe side for both."""


def grain_state_bytes(motion: str = "space", rolling_springs: bool = False) -> int:
    """Bytes a grain of a settled bed holds in the grain model's state."""
    slot = NEIGHBOR_SLOT_BYTES + (ROLLING_SLOT_BYTES if rolling_springs else 0)
    return GRAIN_BYTES + SETTLED_NEIGHBOR_SLOTS[motion] * slot


GRAIN_PEAK_FACTOR = 3.6
"""Peak memory per grain over making the bed and running it, in units of the state: making a tiled
3D bed of 992,000 grains (tunnel-3d, 22 × 22 tiles) peaked at 2.27 GB resident, of which ~0.25 GB
is Python, NumPy and Warp themselves: 2,030 B a grain (the tile's copies, the bed file's arrays and
its analysis), 3.57 × the state of 568 B a grain the model then held, rounded up. The settled 3D
state (775 B) times this factor is 37 % above that peak: an estimate on the safe side."""

FLUID_CELL_BYTES = 400
"""Bytes per cell of the water column or the extended grid: about fifty float64 fields (velocities,
porosity, closure, the exchange's sums, the stencils' weights, the CG vectors)."""

IN_BED_CELL_BYTES = 200
"""Bytes per cell of the paper's in-bed grid besides its pressure factor (~25 float64 fields)."""

MEMORY_SHARE = 0.8
"""The share of the machine's memory a case may plan to use (the rest: the OS, Python, output)."""


@dataclass(frozen=True)
class Estimate:
    """Bytes by part, each with the case key that scales it."""

    parts: dict[str, tuple[float, str, str]]  # part -> (bytes, the key that scales it, what to do)

    @property
    def total(self) -> float:
        return sum(size for size, _, _ in self.parts.values())

    def largest(self) -> tuple[str, float, str, str]:
        name = max(self.parts, key=lambda part: self.parts[part][0])
        return name, *self.parts[name]

    def describe(self) -> str:
        shown = ", ".join(f"{name} {gigabytes(size)}" for name, (size, _, _) in self.parts.items() if size > 0)
        return f"memory: about {gigabytes(self.total)} ({shown}) of {gigabytes(machine_memory())} here"


def gigabytes(size: float) -> str:
    return f"{size / 1e9:.3g} GB" if size >= 1e8 else f"{size / 1e6:.3g} MB"


def machine_memory() -> float:
    """Bytes of memory this machine has (physical; a container's limit where one is set)."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    for limit in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            with open(limit) as handle:
                text = handle.read().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text))
    return float(total)


def grain_count(case) -> int:
    """Mobile grains over the whole bed (all tiles), plus a floor's fixed grains, estimated."""
    g, domain = case.grains, case.domain
    mobile = g.number(domain.length, domain.width)
    area = domain.length * (domain.width or g.diameter)
    fixed = 0 if case.bed.roughness == "flat" else int(area / g.diameter**2)  # one floor grain per d²
    return mobile + fixed


def bed_height(case) -> float:
    """The settled bed's surface, estimated from its grains at a solid fraction of 0.6 (0.8 by area in 2D)."""
    g, domain = case.grains, case.domain
    mobile = g.number(domain.length, domain.width)
    if domain.width:
        return mobile * math.pi * g.diameter**3 / 6.0 / (0.6 * domain.length * domain.width)
    return mobile * math.pi * g.diameter**2 / 4.0 / (0.8 * domain.length)


def column_cells(case) -> int:
    """Cells of the water column over the estimated bed; a cell size that makes more than the
    column's limit is refused naming column.cell_size."""
    try:
        return len(column_faces(case, forcing_of(case), bed_height(case))) - 1
    except ValueError as error:
        if "more than" not in str(error):
            raise
        cell = case.column.cell_size if case.column.cell_size is not None else case.grains.diameter / 10.0
        raise CaseFileError(f"column.cell_size = {cell:g} m makes a water column of more than 100000 cells; "
                            "allowed: a cell size that gives at most 100000 (the default d/10 gives a few hundred)") from None


def estimate(case) -> Estimate:
    """What ``case`` will hold in memory, by part."""
    per_grain = grain_state_bytes(motion(case.domain), case.contact_law().rolling_spring) * GRAIN_PEAK_FACTOR
    key = "grains.count" if case.grains.count else "grains.layers"
    parts = {"grains": (grain_count(case) * per_grain, key, f"fewer grains (a smaller {key} or domain)")}
    fluid = case.coupling.fluid
    coupled = case.coupling.mode == "two_way"
    if coupled and not fluid_discretisations[fluid].forced:  # the paper's in-bed grid
        size = case.coupling.cell_size
        nx = max(1, round(case.domain.length / size))
        nz = max(1, math.ceil(case.domain.height / size))
        band = min(nx, nz) * (2 if case.coupling.sides == "periodic" else 1)
        factor = nx * nz * band * 8.0 if case.coupling.pressure_solver == "direct" else 0.0
        parts["fluid cells"] = (nx * nz * float(IN_BED_CELL_BYTES) + factor, "coupling.cell_size", "a larger coupling.cell_size")
    elif coupled:  # the water column's cells, on every column of the extended grid
        cells = column_cells(case)
        key = "column.cell_size"
        if fluid == "grid":
            largest = case.grains.largest()
            cx = case.grid.cell_size_x or 4.0 * largest
            cy = case.grid.cell_size_y or cx
            columns = max(1, round(case.domain.length / cx)) * (max(1, round(case.domain.width / cy)) if case.domain.width else 1)
            cells *= columns
            key = "grid.cell_size_x"
        parts["fluid cells"] = (cells * float(FLUID_CELL_BYTES), key, f"a larger {key}")
    return Estimate(parts)


def check_memory(case) -> Estimate:
    """The estimate of ``case``; a case that needs more than :data:`MEMORY_SHARE` of the machine's
    memory is refused, naming the key behind its largest part and the estimate."""
    found = estimate(case)
    available = MEMORY_SHARE * machine_memory()
    if found.total > available:
        name, size, key, remedy = found.largest()
        raise CaseFileError(
            f"{key} = {key_value(case, key)!r}: the case needs about {gigabytes(found.total)} of memory ({name} {gigabytes(size)}), "
            f"more than {MEMORY_SHARE:.0%} of this machine's {gigabytes(machine_memory())}; allowed: {remedy}, or a machine with more memory"
        )
    return found
