"""What every fluid discretisation shares: a device clock that recorded launches read, a step
made of recorded launches replayed in a fixed order, and a checkpoint of its state arrays."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import warp as wp

from wavebed.fluid.exact_sums import ExactSum


class RecordedFluid:
    """A fluid whose step is the launches named in ``STEP_LAUNCHES``, recorded by ``_record(dt)``
    into ``self._launches``; the time the step advances to is read from ``self.clock`` on the
    device, so a recorded graph follows it."""

    STEP_LAUNCHES: tuple[str, ...] = ()

    reduce: Callable[[Sequence[wp.array]], None] | None = None
    """Where the grains are spread over ranks, what sums their deposits over all of them
    (``reduce(arrays)``, in place): the fluid is then the same on every rank, which solves it whole."""

    def _total(self, *sums: ExactSum) -> None:
        """Write each exact sum's total to its target and clear it, summed over the ranks first
        where the grains are spread over them."""
        if self.reduce is not None:
            self.reduce([exact.sums for exact in sums])
        for exact in sums:
            exact.resolve()

    def grain_arrays(self) -> dict[str, wp.array]:
        """The fluid's state of each attached grain, which moves with a grain to another rank:
        none unless a discretisation keeps some (what a grain sees is remade at each exchange)."""
        return {}

    def _make_clock(self, device) -> None:
        self.clock = wp.zeros(1, dtype=wp.float64, device=device)
        # on the CPU the host writes the device's memory directly; a GPU gets a copy
        self._clock_host = self.clock.numpy() if device.is_cpu else None
        self._launches: dict[str, object] = {}
        self._recorded_dt: float | None = None

    def set_time(self, time: float) -> None:
        if self._clock_host is not None:
            self._clock_host[0] = time
        else:
            self.clock.assign(np.array([time]))

    def _record(self, dt: float) -> None:
        raise NotImplementedError

    def prepare(self, dt: float) -> None:
        """Record the launches of a step of ``dt`` (once per dt; before a graph capture)."""
        if self._recorded_dt != dt:
            self._record(dt)
            self._recorded_dt = dt

    def advance(self, dt: float) -> None:
        """The launches of a step to the time the clock holds (what a recorded graph replays)."""
        self.prepare(dt)
        for name in self.STEP_LAUNCHES:
            self._launches[name].launch()

    def step(self, dt: float, time: float) -> None:
        """Advance the fluid to ``time`` over dt."""
        self.set_time(time)
        self.advance(dt)

    def _state_arrays(self) -> dict[str, object]:
        """The device arrays a checkpoint holds: what the next step needs and cannot remake."""
        raise NotImplementedError

    def state_dict(self) -> dict[str, np.ndarray]:
        return {name: array.numpy().copy() for name, array in self._state_arrays().items()}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for name, target in self._state_arrays().items():
            wp.copy(target, wp.array(state[name], dtype=target.dtype, device=self.device))
