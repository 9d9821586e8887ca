"""What a fluid discretisation offers the grains, the coupled model and the output: one typed
interface that the in-bed grid (:mod:`wavebed.fluid.in_bed`), the water column
(:mod:`wavebed.fluid.column`) and the extended grid (:mod:`wavebed.fluid.grid`) implement, and
that a decomposed fluid implements once for all three.

The grain side of the coupling is the same for all of them: one exchange kernel
(:mod:`wavebed.fluid.exchange`), given what the discretisation samples at a grain and where it
puts the grain's drag back (its :class:`~wavebed.fluid.exchange.Sampling`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # the grain model is only named here; importing it would load Warp's DEM kernels
    import warp as wp

    from wavebed.dem.model import GranularModel


@runtime_checkable
class FluidDiscretisation(Protocol):
    """A volume-averaged fluid that steps on the device and exchanges momentum with grains.

    The coupled step (:class:`wavebed.fluid.coupled.CoupledModel`) calls, every ``fluid_every``
    grain steps: ``update_porosity`` (ε and the solid's velocity from the grains), ``advance``
    (one fluid step to the time ``clock`` holds, the grains' drag implicit), ``exchange`` (what
    every grain sees, and its drag back onto the fluid). All three are recorded launches, so that
    a recorded graph replays them."""

    @property
    def DESCRIPTION(self) -> str:
        """What the output's fluid fields are (a line for the file's attributes)."""

    @property
    def FIELDS(self) -> dict[str, tuple[str, str]]:
        """The fields the output writes: name → (units, long name)."""

    @property
    def FLOOR_FIELDS(self) -> dict[str, tuple[str, str]]:
        """The fields along x at the floor the output writes: name → (units, long name)."""

    @property
    def clock(self) -> object:
        """A one-element device array: the time the next step advances to (read by recorded launches)."""

    def attach(self, granular: GranularModel) -> None:
        """Record the porosity deposit and the exchange on a grain model's arrays."""

    def update_porosity(self, *, keep_old: bool = True) -> None:
        """ε (and the solid's velocity) from the attached grains."""

    def set_time(self, time: float) -> None:
        """Set the clock the next step advances to [s]."""

    def prepare(self, dt: float) -> None:
        """Record the launches of a step of ``dt`` [s] (before a graph capture)."""

    def advance(self, dt: float) -> None:
        """One step of ``dt`` [s] to the time the clock holds."""

    def exchange(self) -> None:
        """Sample the fluid at every grain and deposit the grains' drag for the next step."""

    def momentum_exchange(self, granular: GranularModel) -> tuple[np.ndarray, np.ndarray]:
        """(drag of the fluid on the grains, drag of the grains on the fluid) [N] at the last exchange."""

    def check_health(self, dt_fluid: float, time: float, iteration: int) -> None:
        """Raise :class:`wavebed.errors.InstabilityError` naming what and where, if the fluid went bad."""

    def state_dict(self) -> dict[str, np.ndarray]:
        """What a checkpoint holds of the fluid."""

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore a checkpoint's fluid state."""

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, z) of the output's cell centres [m]."""

    def cell_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, z) of the output's cell edges [m]."""

    def fields(self) -> dict[str, np.ndarray]:
        """The output's (nz, nx) fields, keyed as in ``FIELDS``."""

    def floor_fields(self) -> dict[str, np.ndarray]:
        """The output's (nx,) fields at the floor, keyed as in ``FLOOR_FIELDS``."""


@runtime_checkable
class DecomposedFluid(FluidDiscretisation, Protocol):
    """A fluid that couples to grains spread over MPI ranks (``wavebed.parallel``): every rank holds
    it whole, deposits its own grains into it and has the deposits summed over the ranks."""

    reduce: Callable[[Sequence[wp.array]], None] | None
    """What sums the deposits over the ranks, in place (None on one rank)."""

    def grain_arrays(self) -> dict[str, wp.array]:
        """The fluid's state of each attached grain, which moves with the grain to another rank."""
