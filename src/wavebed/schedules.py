"""When callbacks and output writers act: one ``Schedule`` type for both (as Oceananigans).

A schedule answers two questions about a simulation: *should I act now?* (``__call__``) and
*how many steps until I might?* (``steps_until``), so the simulation can advance the model in
chunks between events instead of asking every step.
"""

from __future__ import annotations

import math
import time as _time
from typing import Protocol


class Clock(Protocol):
    iteration: int
    dt: float
    restarted: bool  # continuing from a checkpoint: what is due now was done before it

    @property
    def time(self) -> float: ...


class Schedule:
    def initialize(self, clock: Clock) -> None:
        """Called once when a run (or a restart) starts."""

    def __call__(self, clock: Clock) -> bool:
        raise NotImplementedError

    def steps_until(self, clock: Clock) -> int | None:
        """Steps until the next possible actuation, or None if that is not known in steps."""
        return None


class TimeInterval(Schedule):
    """Act at every multiple of ``interval`` seconds of simulated time, t = 0 included."""

    def __init__(self, interval: float):
        if interval <= 0:
            raise ValueError(f"TimeInterval needs a positive interval, got {interval}")
        self.interval = float(interval)
        self._last: int | None = None

    def _index(self, clock: Clock) -> int:
        # the tolerance absorbs t = n·dt not hitting k·interval exactly
        return math.floor(clock.time / self.interval + 1e-9)

    def initialize(self, clock: Clock) -> None:
        fresh = clock.iteration == 0 and not getattr(clock, "restarted", False)
        self._last = self._index(clock) - 1 if fresh else self._index(clock)

    def __call__(self, clock: Clock) -> bool:
        index = self._index(clock)
        if self._last is None or index > self._last:
            self._last = index
            return True
        return False

    def steps_until(self, clock: Clock) -> int:
        target = ((self._last if self._last is not None else -1) + 1) * self.interval
        return max(1, math.ceil((target - clock.time) / clock.dt - 1e-6))


class IterationInterval(Schedule):
    """Act every ``interval`` steps (iteration 0 included)."""

    def __init__(self, interval: int):
        if interval < 1:
            raise ValueError(f"IterationInterval needs a positive interval, got {interval}")
        self.interval = int(interval)
        self._last: int | None = None

    def initialize(self, clock: Clock) -> None:
        fresh = clock.iteration == 0 and not getattr(clock, "restarted", False)
        self._last = None if fresh else clock.iteration

    def __call__(self, clock: Clock) -> bool:
        if clock.iteration % self.interval == 0 and clock.iteration != self._last:
            self._last = clock.iteration
            return True
        return False

    def steps_until(self, clock: Clock) -> int:
        return self.interval - clock.iteration % self.interval or self.interval


class WallTimeInterval(Schedule):
    """Act every ``interval`` seconds of wall-clock time (checked between chunks of steps)."""

    def __init__(self, interval: float):
        if interval <= 0:
            raise ValueError(f"WallTimeInterval needs a positive interval, got {interval}")
        self.interval = float(interval)
        self._last = _time.monotonic()

    def initialize(self, clock: Clock) -> None:
        self._last = _time.monotonic()

    def __call__(self, clock: Clock) -> bool:
        now = _time.monotonic()
        if now - self._last >= self.interval:
            self._last = now
            return True
        return False


class AnyOf(Schedule):
    """Act when any of the given schedules does."""

    def __init__(self, *schedules: Schedule):
        self.schedules = schedules

    def initialize(self, clock: Clock) -> None:
        for schedule in self.schedules:
            schedule.initialize(clock)

    def __call__(self, clock: Clock) -> bool:
        results = [schedule(clock) for schedule in self.schedules]
        return any(results)

    def steps_until(self, clock: Clock) -> int | None:
        steps = [s.steps_until(clock) for s in self.schedules]
        known = [s for s in steps if s is not None]
        return min(known) if known else None
