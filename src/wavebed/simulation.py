"""The simulation: clock, stop time, callbacks and output writers around a model.

The model owns the physics and ``step(dt, steps)``; the simulation decides how many steps to take
between events (writer and callback schedules, health checks, the stop time) and runs them in one
call, so Python does a little work per chunk of steps and none per grain.
"""

from __future__ import annotations

import math
import sys
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

from wavebed.errors import InstabilityError
from wavebed.schedules import Schedule


@dataclass
class Callback:
    function: Callable[["Simulation"], None]
    schedule: Schedule


@dataclass
class Simulation:
    """Advance ``model`` with time step ``dt`` until ``stop_time``.

    ``output_writers`` are objects with ``schedule``, ``open(model, restart_time)``,
    ``write(clock, model)`` and ``close()``. A writer named ``"checkpoint"`` is also written when
    the run ends, is interrupted (Ctrl-C) or goes unstable (its last *good* state: health is
    checked before anything is written).
    """

    model: object
    dt: float
    stop_time: float
    check_interval: int = 100
    max_overlap: float = 0.25
    progress: bool = False
    iteration: int = 0
    output_writers: dict[str, object] = field(default_factory=dict)
    callbacks: dict[str, Callback] = field(default_factory=dict)
    restarted: bool = False
    wall_time: float = 0.0

    @property
    def time(self) -> float:
        return self.iteration * self.dt

    # --- restart ------------------------------------------------------------------------------

    def restore(self, header: dict, state: dict) -> None:
        """Continue from a checkpoint (see :func:`wavebed.output.checkpoint.read_checkpoint`)."""
        if not math.isclose(header["dt"], self.dt, rel_tol=0, abs_tol=0):
            raise ValueError(f"checkpoint was written with dt = {header['dt']} s, the case has {self.dt} s")
        self.model.load_state_dict(state)
        self.iteration = int(header["iteration"])
        self.restarted = True

    # --- running ------------------------------------------------------------------------------

    def _steps_to_next_event(self) -> int:
        remaining = math.ceil((self.stop_time - self.time) / self.dt - 1e-6)
        candidates = [remaining, self.check_interval - self.iteration % self.check_interval]
        for schedule in [w.schedule for w in self.output_writers.values()] + [c.schedule for c in self.callbacks.values()]:
            steps = schedule.steps_until(self)
            if steps is not None:
                candidates.append(steps)
        return max(1, min(candidates))

    def _actuate(self) -> None:
        for writer in self.output_writers.values():
            if writer.schedule(self):
                writer.write(self, self.model)
        for callback in self.callbacks.values():
            if callback.schedule(self):
                callback.function(self)

    def _check(self) -> None:
        self.model.check_health(self.dt, self.time, self.iteration, self.max_overlap)

    def run(self) -> None:
        """Run to ``stop_time``. On Ctrl-C a checkpoint is written and KeyboardInterrupt re-raised;
        on instability the last good checkpoint stays and InstabilityError propagates."""
        restart_time = self.time if self.restarted else None
        for writer in self.output_writers.values():
            writer.open(self.model, restart_time)
            writer.schedule.initialize(self)
        for callback in self.callbacks.values():
            callback.schedule.initialize(self)
        if not self.restarted:
            self.model.compute_forces(self.dt)
        bar = _ProgressBar(self) if self.progress else None
        start = _time.monotonic()
        try:
            self._check()
            self._actuate()
            while self.time < self.stop_time - 1e-9 * self.dt:
                steps = self._steps_to_next_event()
                self.model.step(self.dt, steps)
                self.iteration += steps
                self._check()
                self._actuate()
                if bar:
                    bar.update()
            self._write_final_checkpoint()
        except KeyboardInterrupt:
            self._write_final_checkpoint()
            raise
        finally:
            self.wall_time += _time.monotonic() - start
            if bar:
                bar.close()
            for writer in self.output_writers.values():
                writer.close()

    def _write_final_checkpoint(self) -> None:
        checkpoint = self.output_writers.get("checkpoint")
        if checkpoint is not None:
            checkpoint.write(self, self.model)


class _ProgressBar:
    """Simulated time, speed and ETA on stderr (tqdm)."""

    def __init__(self, simulation: Simulation):
        from tqdm import tqdm

        self.simulation = simulation
        self.start_time = simulation.time
        self.start_wall = _time.monotonic()
        self.start_iteration = simulation.iteration
        self.bar = tqdm(
            total=simulation.stop_time,
            initial=simulation.time,
            unit="s",
            unit_scale=False,
            bar_format="{l_bar}{bar}| t = {n:.4f}/{total:.4f} s [{elapsed}<{remaining}{postfix}]",
            file=sys.stderr,
            dynamic_ncols=True,
            mininterval=0.5,
        )

    def update(self) -> None:
        sim = self.simulation
        elapsed = max(_time.monotonic() - self.start_wall, 1e-9)
        steps = sim.iteration - self.start_iteration
        self.bar.set_postfix_str(
            f"{steps / elapsed:,.0f} steps/s, {(sim.time - self.start_time) / elapsed:.3g} s sim per s", refresh=False
        )
        self.bar.update(sim.time - self.bar.n)

    def close(self) -> None:
        self.bar.close()


__all__ = ["Callback", "InstabilityError", "Simulation"]
